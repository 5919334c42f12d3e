"""Result dicts whose keys were renamed by docs/conventions.md."""

from __future__ import annotations

import warnings


class MapResult(dict):
    """The result of :func:`saltus.map` (and :func:`saltus.dask.map`): a plain ``dict``, whose
    keys before docs/conventions.md, ``x`` and ``y`` (the axes' values, now ``x_values`` and
    ``y_values``), still read with a ``DeprecationWarning`` for one release. They are not among
    its keys (iteration, ``len``, ``in`` and ``get`` see the new names only)."""

    _OLD = {"x": "x_values", "y": "y_values"}

    def __missing__(self, key):
        new = self._OLD.get(key)
        if new is None or new not in self:
            raise KeyError(key)
        warnings.warn(f"the map result's {key!r} is deprecated, use {new!r}",
                      DeprecationWarning, stacklevel=2)
        return self[new]
