"""The table of every tabular result of saltus: one 1-D numpy array per named column.

A :class:`Table` is what the native module returns for samples, events, per-period statistics,
Poincare points, sweep values, map cells, basin cells, continuation points, assessment time
histories, assessment sweeps and crowd Monte Carlo draws. It is a read-only ``dict`` from
column name to array (so ``t["tau"]``, ``"tau" in t``, ``pd.DataFrame(t)`` and
``pl.DataFrame(t)`` work), and as a pandas ``DataFrame``'s, ``len(t)`` is its number of rows. Column names and units follow docs/conventions.md; ``t.units[name]`` is
the column's unit in that page's notation (``tau``, ``y_s``, ``bw``, ``mm``, ``m/s^2``,
``count``, ``text``...).

pandas, polars and xarray are imported only by :meth:`Table.to_pandas`,
:meth:`Table.to_polars` and :meth:`Table.to_xarray` (``pip install "saltus[pandas]"``,
``"saltus[polars]"``, ``"saltus[xarray]"``).

Example
-------
>>> import saltus
>>> run = saltus.simulate(saltus.Params(eta=1.8), periods=4, samples_per_period=8)
>>> t = run["samples"]
>>> t.columns[:4], len(t), t.units["z"]
(['tau', 'cycles', 'z', 'zdot'], 32, 'y_s')
>>> t["f"].shape
(32,)
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping
from typing import Any, Dict, Iterator, List, Optional, Sequence

import numpy as np

__all__ = ["Table"]


def _need(module: str, extra: str, what: str):
    try:
        return importlib.import_module(module)
    except ImportError as e:  # pragma: no cover - depends on what is installed
        raise ImportError(
            f"{what} needs {module}, which is not installed: pip install \"saltus[{extra}]\" "
            f"(or pip install {module})"
        ) from e


class Table(dict):
    """Named 1-D columns of one length, with their units and the result's metadata.

    A ``dict`` of column name to array (so ``pandas.DataFrame(t)`` and ``polars.DataFrame(t)``
    take it as they take a dict of columns), read-only, whose ``len`` is its number of rows as
    a ``DataFrame``'s is. ``columns`` is the column names in order, ``units`` a dict of each
    column's unit, ``meta`` a dict of what identifies the table (the swept parameter, a map's
    axes...). A table of a grid (a regime map's or a basin grid's cells, in row-major order)
    also converts to an ``xarray.Dataset`` with :meth:`to_xarray`.
    """

    __slots__ = ("_units", "_meta")

    def __init__(
        self,
        columns: Mapping[str, Any],
        units: Optional[Mapping[str, str]] = None,
        meta: Optional[Mapping[str, Any]] = None,
    ) -> None:
        units = dict(units or {})
        cols: Dict[str, np.ndarray] = {}
        n = None
        for name, values in columns.items():
            # Text columns are numpy arrays of str (also when empty).
            a = np.asarray(values, dtype=str) if units.get(name) == "text" else np.asarray(values)
            if a.dtype.kind in "biufc":
                # numpy's own descriptor of the type: an array unpickled in another process has
                # a copy of it, and would make the table pickle to other bytes.
                a = a.view(np.dtype(a.dtype.str))
            if a.ndim != 1:
                raise ValueError(f"column {name!r} is not 1-D (shape {a.shape})")
            if n is not None and len(a) != n:
                raise ValueError(f"column {name!r} has {len(a)} rows, the others {n}")
            n = len(a)
            # Interned: a table pickles to the same bytes whichever process made it.
            cols[sys.intern(str(name))] = a
        missing = [c for c in cols if c not in units]
        if missing:
            raise ValueError(f"no unit for column(s) {missing}")
        dict.__init__(self, cols)
        self._units = {c: sys.intern(str(units[c])) for c in cols}
        self._meta = dict(meta or {})

    # -- a read-only dict of columns ----------------------------------------------------------

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return dict.__getitem__(self, name)
        except KeyError:
            raise KeyError(f"no column {name!r} (the columns are: {', '.join(self)})") from None

    def __len__(self) -> int:
        """The number of rows (as ``len`` of a pandas ``DataFrame``)."""
        for a in self.values():
            return len(a)
        return 0

    def _read_only(self, *args, **kwargs):
        raise TypeError("a saltus.Table is read-only: make a new one, or dict(table)")

    __setitem__ = __delitem__ = _read_only  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _read_only  # type: ignore[assignment]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Table):
            return NotImplemented
        return (
            self.columns == other.columns
            and self._units == other._units
            and all(np.array_equal(a, dict.__getitem__(other, k)) for k, a in self.items())
        )

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        cols = ", ".join(f"{c} [{self._units[c]}]" for c in self)
        return f"<saltus.Table of {len(self)} rows: {cols}>"

    def __reduce__(self):
        return (Table, (dict(self), self._units, self._meta))

    # -- what a table is ----------------------------------------------------------------------

    @property
    def columns(self) -> List[str]:
        """The column names, in order."""
        return list(self)

    @property
    def units(self) -> Dict[str, str]:
        """Each column's unit (docs/conventions.md's notation)."""
        return dict(self._units)

    @property
    def meta(self) -> Dict[str, Any]:
        """What identifies the table: the swept parameter, a map's axes, the state's names..."""
        return dict(self._meta)

    @property
    def shape(self):
        """``(rows, columns)``."""
        return (len(self), dict.__len__(self))

    def to_numpy(self, columns: Optional[Sequence[str]] = None) -> np.ndarray:
        """The columns (all, or those named) side by side as a ``(rows, len(columns))`` array:
        e.g. ``poincare.to_numpy(poincare.meta["state_names"])`` is the states' matrix."""
        names = list(self) if columns is None else list(columns)
        if not names:
            return np.empty((len(self), 0))
        return np.column_stack([self[c] for c in names])

    @classmethod
    def concat(cls, tables: Sequence["Table"]) -> "Table":
        """The rows of ``tables`` (of the same columns) one after the other; the first's
        metadata."""
        if not tables:
            raise ValueError("no tables to join")
        first = tables[0]
        for t in tables[1:]:
            if t.columns != first.columns:
                raise ValueError("tables of different columns cannot be joined")
        cols = {c: np.concatenate([t[c] for t in tables]) for c in first.columns}
        return cls(cols, first._units, first._meta)

    # -- conversions --------------------------------------------------------------------------

    def to_pandas(self):
        """A ``pandas.DataFrame`` of the columns; the units in ``df.attrs["units"]`` and the
        metadata in ``df.attrs``. Needs pandas (``pip install "saltus[pandas]"``)."""
        pd = _need("pandas", "pandas", "Table.to_pandas")
        df = pd.DataFrame({c: a for c, a in self.items()})
        df.attrs.update({k: v for k, v in self._meta.items() if _attr_ok(v)})
        df.attrs["units"] = dict(self._units)
        return df

    def to_polars(self):
        """A ``polars.DataFrame`` of the columns (polars keeps no units: see :attr:`units`).
        Needs polars (``pip install "saltus[polars]"``)."""
        pl = _need("polars", "polars", "Table.to_polars")
        return pl.DataFrame({c: a for c, a in self.items()})

    def to_xarray(self):
        """A grid's table (a regime map's or a basin grid's cells) as an ``xarray.Dataset``:
        the two axes as coordinates named by their parameters or state components (their
        units in ``attrs["units"]``), and one ``(y, x)`` variable per other column. Needs
        xarray (``pip install "saltus[xarray]"``)."""
        grid = self._meta.get("grid")
        if grid is None:
            raise TypeError("to_xarray is for a grid's table (a regime map's or basins' cells)")
        xr = _need("xarray", "xarray", "Table.to_xarray")
        x, y = grid["x"], grid["y"]
        xs, ys = np.asarray(grid["x_values"]), np.asarray(grid["y_values"])
        shape = (len(ys), len(xs))
        if len(self) != shape[0] * shape[1]:
            raise ValueError(f"{len(self)} cells do not fill a {shape[0]} x {shape[1]} grid")
        skip = {x, y, *grid.get("index", ())}
        data = {
            c: ((y, x), a.reshape(shape), {"units": self._units[c]})
            for c, a in self.items()
            if c not in skip
        }
        coords = {
            x: (x, xs, {"units": self._units.get(x, grid.get("x_unit", "1"))}),
            y: (y, ys, {"units": self._units.get(y, grid.get("y_unit", "1"))}),
        }
        attrs = {k: v for k, v in self._meta.items() if k != "grid" and _attr_ok(v)}
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _attr_ok(v: Any) -> bool:
    """A metadata value simple enough for ``DataFrame.attrs`` and netCDF attributes."""
    if isinstance(v, (list, tuple)):
        return all(isinstance(x, str) for x in v)
    return isinstance(v, (str, int, float, bool))
