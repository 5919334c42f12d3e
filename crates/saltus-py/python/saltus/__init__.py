"""saltus: exact simulation and analysis of a person jumping on a vibrating structure.

The model of Alexander, Macdonald & Champneys (2017): a mass-spring-damper person on a floor
moving as ``eta cos(Omega tau)``, with contact and flight phases, each solved in closed form,
and every take-off and touch-down located exactly; and the coupled model of a crowd on a
structural mode (a :class:`Scenario` file in SI units).

Two kinds of model are accepted wherever an analysis asks for ``model`` or ``base``:

* :class:`Params` -- the paper's 2-D model (``gamma``, ``omega`` = Omega, ``eta``);
* :class:`Scenario` -- a crowd on a structure, read from a TOML scenario file.

Arrays (samples, Poincare points, map cells) are numpy arrays of ``float64`` (counts and ids of
integers, flags of ``bool``); summaries are dicts with the keys of the command-line program's
``--json`` output.

Example
-------
>>> import saltus
>>> p = saltus.Params(gamma=0.1, omega=0.9, eta=1.0)
>>> run = saltus.simulate(p, periods=50)
>>> run["summary"]["regime"]
'P1'
>>> o = saltus.orbit(p, period=1)
>>> abs(o["det"] - o["det_expected"]) < 1e-12
True
>>> round(saltus.grazing_eta(0.9, 0.1), 5)
0.31801
"""

from __future__ import annotations

from ._errors import ParameterError, SaltusError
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
