"""saltus: exact simulation and analysis of a person jumping on a vibrating structure.

The model of Alexander, Macdonald & Champneys (2017): a mass-spring-damper person on a floor
moving as ``eta cos(Omega tau)``, with contact and flight phases, each solved in closed form,
and every take-off and touch-down located exactly; and the coupled model of a crowd on a
structural mode (a :class:`Scenario` file in SI units).

Two kinds of model are accepted wherever an analysis asks for ``model`` or ``base``:

* :class:`Params` -- the paper's 2-D model (``gamma``, ``omega`` = Omega, ``eta``);
* :class:`Scenario` -- a crowd on a structure, read from a TOML scenario file.

Every tabular result (samples, events, per-period statistics, Poincare points, sweep values,
map and basin cells, continuation points, assessment histories and sweeps, crowd draws) is a
:class:`Table`: one 1-D numpy array per named column (``float64``; counts ``uint64``, flags
``bool``, labels ``str``), with ``units``, ``to_pandas()``, ``to_polars()`` and, for a grid,
``to_xarray()``. Names, units and signs follow docs/conventions.md (the names of the
command-line program's CSV, Parquet and ``--json``). Summaries are dicts with the keys of the
command-line program's ``--json`` output.

Example
-------
>>> import saltus
>>> p = saltus.Params(gamma=0.1, omega=0.9, eta=1.0)
>>> run = saltus.simulate(p, periods=50)
>>> run["summary"]["regime"]
'P1'
>>> run["samples"].columns
['tau', 'cycles', 'z', 'zdot', 'u0', 'u1', 'f', 'mode']
>>> o = saltus.orbit(p, period=1)
>>> abs(o["log_det"] - o["log_det_expected"]) < 1e-12
True
>>> round(saltus.grazing_eta(0.9, 0.1), 5)
0.31801
"""

from __future__ import annotations

import functools as _functools
import warnings as _warnings

from ._errors import ParameterError, SaltusError, UnsolvableModeError
from ._result import MapResult as _MapResult
from ._saltus import map as _map
from ._table import Table
from ._saltus import (
    Params,
    Scenario,
    assess,
    assess_sweep,
    basins,
    calibrate,
    continuation,
    grazing_eta,
    lyapunov,
    merge,
    orbit,
    simulate,
    sweep,
    version,
)


def _alias(new, old):
    """``old``, the name before docs/conventions.md, of ``new``: it calls ``new`` with a
    ``DeprecationWarning`` (kept for one release, so that no script breaks)."""

    def alias(*args, **kwargs):
        _warnings.warn(f"saltus.{old} is deprecated, use saltus.{new.__name__}",
                       DeprecationWarning, stacklevel=2)
        return new(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old
    alias.__doc__ = (f"Alias of :func:`{new.__name__}` (its name before docs/conventions.md; "
                     f"deprecated, kept for one release).\n\n" + (new.__doc__ or ""))
    alias.__wrapped__ = new
    return alias


@_functools.wraps(_map)
def map(*args, **kwargs):  # noqa: A001 (saltus.map is the CLI's `saltus map`, docs/conventions.md)
    return _MapResult(_map(*args, **kwargs))


#: Alias of :func:`continuation` (deprecated).
continue_orbit = _alias(continuation, "continue_orbit")
#: Alias of :func:`map` (deprecated).
regime_map = _alias(map, "regime_map")
#: Alias of :func:`merge` (deprecated).
merge_maps = _alias(merge, "merge_maps")

from . import crowd  # noqa: E402 (so that `saltus.crowd` needs no import of its own)

__version__ = version()

__all__ = [
    "Params",
    "ParameterError",
    "UnsolvableModeError",
    "SaltusError",
    "Scenario",
    "Table",
    "assess",
    "assess_sweep",
    "basins",
    "calibrate",
    "continuation",
    "continue_orbit",
    "grazing_eta",
    "lyapunov",
    "map",
    "merge",
    "merge_maps",
    "orbit",
    "regime_map",
    "simulate",
    "sweep",
    "version",
]
