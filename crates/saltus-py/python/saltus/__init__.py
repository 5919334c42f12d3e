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

from ._errors import ParameterError, SaltusError
from ._table import Table
from ._saltus import (
    Params,
    Scenario,
    assess,
    assess_sweep,
    basins,
    calibrate,
    continue_orbit,
    grazing_eta,
    lyapunov,
    merge_maps,
    orbit,
    regime_map,
    simulate,
    sweep,
    version,
)

from . import crowd  # noqa: E402 (so that `saltus.crowd` needs no import of its own)

__version__ = version()

__all__ = [
    "Params",
    "ParameterError",
    "SaltusError",
    "Scenario",
    "Table",
    "assess",
    "assess_sweep",
    "basins",
    "calibrate",
    "continue_orbit",
    "grazing_eta",
    "lyapunov",
    "merge_maps",
    "orbit",
    "regime_map",
    "simulate",
    "sweep",
    "version",
]
