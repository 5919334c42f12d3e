"""Type stubs of the native module ``saltus._saltus`` (written by hand; the implementation is
``crates/saltus-py/src/lib.rs``).

Conventions: ``model``/``base`` is a :class:`Params` (the paper's 2-D model) or a
:class:`Scenario` (a crowd on a structure). Non-dimensional quantities follow docs/model.md: time
``tau = omega_p t``, displacements in static deflections ``y_s = g / omega_p^2``, forces in body
weights. Every function raises :class:`saltus.ParameterError` (a ``ValueError``) for bad input
and :class:`saltus.SaltusError` for other failures, with the CLI's one-line message. Every
computing call releases the GIL and stops on Ctrl-C: the library's analysis checks its cancel
flag once per forcing period of a run, Newton or continuation step, cell, value or draw, so the
call raises ``KeyboardInterrupt`` within about a second (the signal is looked for every 100 ms)
and returns nothing partial.


Every tabular part of a result is a :class:`saltus.Table` (``saltus._table``): a read-only dict
of 1-D numpy columns with ``units``, ``to_pandas()``, ``to_polars()`` and, for a grid,
``to_xarray()``; names, units and signs are docs/conventions.md's. The full documentation of
each function (parameters, units, the returned keys, an example) is its docstring:
``help(saltus.simulate)``.
"""

from __future__ import annotations

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
C128 = npt.NDArray[np.complex128]
Axis = Tuple[str, float, float, int]
Range3 = Tuple[float, float, int]
#: ``progress(done, total)``: called from the calling thread, at most about 10 times a second.
Progress = Callable[[int, int], Any]

class Params:
    """The paper's model: damping ratio ``gamma``, frequency ratio ``omega`` (Omega) and floor
    amplitude ``eta`` (in static deflections).

    >>> p = Params(gamma=0.1, omega=0.9, eta=1.8)
    >>> p.with_("eta", 2.2).eta
    2.2
    """

    def __init__(self, gamma: float = 0.1, omega: float = 0.9, eta: float = 1.0) -> None: ...
    @property
    def gamma(self) -> float: ...
    @property
    def omega(self) -> float: ...
    @property
    def eta(self) -> float: ...
    @property
    def period(self) -> float:
        """The forcing period ``T = 2 pi / Omega``."""
    def with_(self, name: Literal["gamma", "omega", "eta"], value: float) -> Params: ...
    def to_dict(self) -> Dict[str, float]: ...

class Scenario:
    """A crowd on a structural mode, read from a TOML scenario file in SI units
    (``docs/scenario.md``). Picklable (it is sent to Dask workers as its text).

    >>> s = Scenario.load("examples/scenarios/grandstand.toml")
    >>> s.state_names
    ['z1', 'z1dot', 'z2', 'z2dot', 'w', 'wdot']
    """

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Scenario: ...
    @staticmethod
    def parse(text: str, name: str = "<string>") -> Scenario: ...
    @staticmethod
    def one_group(
        person_hz: float = 3.0,
        person_damping: float = 0.1,
        mass_kg: float = 80.0,
        people: int = 100,
        structure_hz: float = 4.0,
        structure_damping: float = 0.02,
        modal_mass_kg: float = 20000.0,
        rate_hz: float = 2.0,
        actuator_bw: float = 1.0,
        shaker_n: float = 0.0,
    ) -> Scenario:
        """One group on a structural mode, as the CLI's one-group flags (``--people``,
        ``--structure-hz``...) build it; the defaults are theirs.

        >>> Scenario.one_group(people=150).dimension
        4
        """
    @property
    def text(self) -> Optional[str]:
        """The file's text (``None`` for :meth:`one_group`)."""
    @property
    def name(self) -> str: ...
    @property
    def title(self) -> Optional[str]: ...
    @property
    def dimension(self) -> int: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def param_names(self) -> List[str]: ...
    @property
    def initial(self) -> F64: ...
    def get(self, name: str) -> float: ...
    def model_parameter(self, name: str, value: float) -> Tuple[str, float]:
        """The model's name and value for ``name`` at ``value`` (SI names such as
        ``jump_hz`` or ``structure_hz`` converted)."""
    def describe(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...

Model = Union[Params, Scenario]

def grazing_eta(omega: float, gamma: float) -> float:
    """The closed-form grazing amplitude ``eta_g(Omega, gamma)``.

    >>> round(grazing_eta(0.9, 0.1), 5)
    0.31801
    """

def calibrate(
    rate_hz: float,
    *,
    person_hz: float = 3.0,
    person_damping: float = 0.1,
    gravity_m_s2: float = 9.80665,
    contact_ratio: Optional[float] = None,
    jump_height_mm: Optional[float] = None,
    dlfs: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """The actuator amplitude (body weights) that gives the target jump on a rigid floor; the
    keys of ``saltus calibrate --json``, with ``dlfs`` an array.

    >>> c = calibrate(2.0, contact_ratio=1/3)
    >>> round(c["contact_ratio"], 6)
    0.333333
    """

def simulate(
    model: Model,
    *,
    periods: int = 100,
    transient: int = 200,
    samples_per_period: int = 64,
    initial: Optional[Sequence[float]] = None,
    f_limit: float = -5.0,
    z_limit: float = -12.8,
    tolerance: float = 1e-6,
    si: bool = False,
    person_hz: float = 3.0,
    mass_kg: float = 80.0,
    g: float = 9.80665,
) -> Dict[str, Any]:
    """One run from ``initial`` (default: at rest, or the scenario's initial state).

    The same keys for both models (``model``, ``params``, ``state_names``, ``extra_names``,
    ``forcing_period``: ``T`` in ``tau``, ``periodic``, ``initial``, ``jacobians``); ``samples``,
    ``events``, ``periods`` and ``poincare`` are tables, built by the library's one builder
    (the state one column per component: ``z``, ``zdot`` or ``z1``, ``z1dot``, ..., ``w``,
    ``wdot``; a scenario's samples and events with ``t_s`` after ``tau``; the periods' per-group
    columns ``group<k>_...`` with several groups); ``summary`` is the report of ``saltus
    simulate --json`` (``regime``, ``period``: the Poincare points' periodicity, ``lambda1``,
    the extremes over every group, ``groups``, ``structure``, ``si``, ...). ``si=True`` adds the
    SI columns of ``saltus simulate --si`` after the model's (``z_mm``, ``zdot_m_s``, ``f_n``...
    for a person of ``person_hz``, ``mass_kg`` under ``g``; a scenario's in its own scale).

    >>> r = simulate(Params(eta=1.8), periods=20)
    >>> r["summary"]["regime"], len(r["poincare"])
    ('P2', 20)
    """

def sweep(
    param: str,
    start: float,
    stop: float,
    steps: int,
    *,
    base: Model,
    direction: Literal["up", "down", "both"] = "up",
    transient: Union[int, Literal["auto"]] = 200,
    transient_cap: Optional[int] = None,
    periods: int = 100,
    f_limit: float = -5.0,
    z_limit: float = -12.8,
    tolerance: float = 1e-6,
    progress: Optional[Progress] = None,
) -> Dict[str, Any]:
    """A bifurcation diagram: ``param`` from ``start`` to ``stop``, continuing initial
    conditions. ``up``/``down`` are tables of one row per value (the parameter's column named
    by it, ``period``, ``regime``, ``lambda1``...), ``poincare`` one row per kept Poincare
    point (``direction``, ``value_index``, ``k``, the parameter, the state).
    ``transient="auto"`` runs each value on until it has settled (as ``--transient auto``).
    ``periods`` are kept at each value (``keep``, its old name, is accepted with a
    ``DeprecationWarning``).

    >>> s = sweep("eta", 0.0, 3.0, 301, base=Params())
    >>> s["poincare"].columns
    ['direction', 'value_index', 'k', 'eta', 'z', 'zdot']
    >>> a = sweep("eta", 1.0, 2.0, 3, base=Params(), transient="auto")
    >>> a["up"]["transient_end"].tolist()
    ['periodic', 'periodic', 'periodic']
    """

def orbit(
    model: Model, period: int = 1, *, guess: Optional[Sequence[float]] = None, max_iter: int = 50
) -> Dict[str, Any]:
    """A period-``period`` orbit by Newton shooting: ``x`` at ``tau = 0``, ``multipliers``
    (complex128), ``jacobian`` of ``P^period``, ``stable``, the contact/flight ``sequence``,
    each group's ``contact_time``, ``f_min``, ``z_max`` (exact), ``log_det`` against
    Liouville's ``log_det_expected`` (``-2 gamma t_contact`` for the paper's model), and
    ``period_s``, ``x_si`` for a scenario; the same keys for both models.

    >>> o = orbit(Params(eta=1.0))
    >>> abs(o["log_det"] - o["log_det_expected"]) < 1e-12
    True
    """

def continuation(
    param: str,
    start: float,
    stop: float,
    *,
    base: Model,
    period: int = 1,
    guess: Optional[Sequence[float]] = None,
    max_step: float = 0.05,
    switch_depth: int = 3,
    max_points: int = 5000,
) -> Dict[str, Any]:
    """Continues a periodic orbit in ``param``: ``points`` (a table of every branch's points),
    ``branches``, ``bifurcations`` (folds, period doublings, Neimark-Sacker, grazings; their
    ``multipliers`` complex128) and the period-doubling ``cascade`` (``doublings``, ``ratios``,
    ``accumulation``), for every model as ``saltus continuation --json``.
    :func:`continue_orbit` is its old name (an alias, deprecated).

    >>> c = continuation("eta", 0.1, 2.1, base=Params())
    >>> sorted({b["kind"] for b in c["bifurcations"]})
    ['fold', 'grazing', 'period-doubling']
    >>> round(float(c["cascade"]["doublings"][0]), 10)  # the paper reads 1.58 off its sweep
    1.5826698052
    """

def lyapunov(
    model: Model,
    *,
    periods: int = 10000,
    transient: int = 1000,
    initial: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """All Lyapunov exponents (``exponents_per_period``, ``exponents_per_tau``, and
    ``exponents_per_s`` for a scenario) with the sum rule checked against Liouville's
    ``sum_rule_expected``, and the regime; the same keys for both models. A scenario of
    several structural modes runs on the crowd engine (as do ``orbit``, ``sweep``,
    ``continue_orbit``, ``regime_map`` and ``basins``, which take each mode's
    ``modes[j].natural_hz`` and ``modes[j].damping_ratio`` by name).

    >>> lyapunov(Params(eta=2.2), periods=2000, transient=500)["regime"]
    'chaotic'
    """

def map(
    x_axis: Axis,
    y_axis: Axis,
    *,
    base: Model,
    transient: int = 200,
    periods: int = 100,
    fresh: bool = False,
    shard: Optional[Tuple[int, int]] = None,
    progress: Optional[Progress] = None,
) -> Dict[str, Any]:
    """A regime map over axes ``(param, start, stop, n)``, the same keys and columns for both
    models: ``text`` is the CSV ``saltus map`` writes (byte for byte, after its identity line);
    ``cells`` a table of one row per cell with the CSV's columns (``ix``, ``iy``, the two
    parameters, ``regime``, ``code``, ``period``, ``lambda1``, ``events_per_period``,
    ``f_min``, ``z_max``, ``admissible``, the contact ratios, and with dense samples, a
    scenario's, the sampled ``<q>_absmax``), whose
    ``to_xarray()`` is the grid; ``x_values``, ``y_values`` the axes' values (``x``, ``y``: their
    old names, read with a ``DeprecationWarning``). ``shard=(k, n)``
    computes the ``k``-th of ``n`` blocks of rows (join with :func:`merge`). The old argument
    names ``x``, ``y``, ``keep`` are accepted with a ``DeprecationWarning``;
    :func:`regime_map` is its old name (an alias, deprecated).

    >>> m = map(("omega", 0.5, 1.5, 20), ("eta", 0, 3, 20), base=Params())
    >>> len(m["cells"]), m["cells"].columns[:4]
    (400, ['ix', 'iy', 'omega', 'eta'])
    """

def merge(texts: Sequence[str], names: Optional[Sequence[str]] = None) -> str:
    """Joins shards' texts into the whole map's text, checking that they cover every cell once
    (``saltus merge``); shards of earlier versions' formats are refused, saying so.
    :func:`merge_maps` is its old name (an alias, deprecated)."""

def basins(
    model: Model,
    i_range: Range3,
    j_range: Range3,
    *,
    transient: int = 300,
    periods: int = 200,
    slice: Optional[Tuple[str, str]] = None,
    progress: Optional[Progress] = None,
) -> Dict[str, Any]:
    """Basins of attraction on a grid of initial conditions on the state's ``slice`` (``("z",
    "zdot")`` by default for the paper's model; two components of a scenario's, needed), the
    same keys for both models: ``cells`` (a table of one row per initial condition: ``i``,
    ``j``, the two components, ``attractor`` from 1, ``regime``, ``run_regime``, ``period``),
    ``attractors`` (each ``bounds`` one ``[min, max]`` row per component), ``slice``,
    ``i_range``, ``j_range``. The old argument names ``z``, ``zdot``, ``keep`` are accepted
    with a ``DeprecationWarning``.

    >>> b = basins(Params(eta=2.41), (-6, 6, 7), (-6, 6, 5))
    >>> len(b["cells"]), sorted(set(b["cells"]["attractor"].tolist())) == list(range(1, len(b["attractors"]) + 1))
    (35, True)
    """

def assess(
    scenario: Scenario,
    *,
    duration_s: float = 60.0,
    lead_s: float = 10.0,
    sample_rate_hz: float = 1000.0,
    limits: Optional[Mapping[str, float]] = None,
) -> Dict[str, Any]:
    """``saltus assess``: the keys of ``assessment.json`` (modes, vibration in m/s^2 with the
    Wb/Wk weightings, DLFs per group, regime, checks against the limits), plus ``histories``
    (a table: ``t_s``, ``w_dyn_mm``, ``wddot_m_s2``, ``wddot_wb_rms1s_m_s2``,
    ``crowd_force_n``) and ``report`` (Markdown). ``limits`` overrides limit values by key, the
    name of the value each bounds (``wddot_wb_rms1s_max_m_s2``, ``wddot_absmax_pct_g``,
    ``structure_hz``, ``f_min`` = -5 body weights); the old keys ``rms_1s_wb``,
    ``peak_accel_pct_g``, ``empty_hz``, ``peak_force_bw`` (= ``-f_min``) are accepted with a
    ``DeprecationWarning``. Several modes, or a one-mode scenario whose contact sets the
    one-mode engine cannot decompose (then with a ``UserWarning``), are assessed on the crowd
    engine: the keys of assessment.json of several modes (``points``, each check's ``point``)."""

def assess_sweep(
    scenario: Scenario,
    param: str,
    values: Sequence[float],
    *,
    duration_s: float = 60.0,
    lead_s: float = 10.0,
    sample_rate_hz: float = 1000.0,
    limits: Optional[Mapping[str, float]] = None,
    progress: Optional[Progress] = None,
) -> Dict[str, Any]:
    """The assessment at each value of ``param`` (``jump_hz``, ``structure_hz``...), in
    parallel: ``sweep.json`` of ``saltus assess --sweep`` with its rows as the table
    ``points``. Each value outside the typical range of its input gives a ``UserWarning``
    (once per distinct warning, naming the value), also in ``row_warnings`` (one list per value) and the
    sweep's ``warnings``. A scenario of several modes (or a crowd on the crowd engine) takes the
    rate (``jump_hz``, ``rate_hz``, ``omega``), the groups' ``r``, ``gamma``,
    ``actuator_<n>`` or a mode's ``modes[j].natural_hz`` (Hz) or ``modes[j].damping_ratio``;
    its ``points`` has each response point's columns
    (``acc<i>_wb_rms1s_max_m_s2``..., ``pass<i>_<key>``) and the dict ``point_names``,
    ``group_names`` and ``checks``."""

def version() -> str: ...
def _basin_rows(
    model: Model, i_range: Range3, j_range: Range3, rows: Tuple[int, int], *,
    transient: int = 300, periods: int = 200, slice: Optional[Tuple[str, str]] = None
) -> str: ...
def _basins_from_rows(
    model: Model, i_range: Range3, j_range: Range3, parts: Sequence[str], *,
    transient: int = 300, periods: int = 200, slice: Optional[Tuple[str, str]] = None
) -> Dict[str, Any]: ...
def _assess_vibration(
    texts: Sequence[str], *, duration_s: float = 60.0, lead_s: float = 10.0,
    sample_rate_hz: float = 1000.0, progress: Optional[Progress] = None
) -> Any: ...
