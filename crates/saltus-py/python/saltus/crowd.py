"""Crowd Monte Carlo: the spread of a structure's response over many drawn crowds.

A crowd is ``groups`` individuals standing for ``people_per_group`` people each. Draw ``i`` of a
study is one scenario file whose crowd is a ``[[crowd]]`` table (docs/scenario.md): the
distributions of a :class:`CrowdModel` (each person's natural frequency ``person_hz``, mass,
leg damping ``person_damping``, jumping rate, actuator amplitude and phase) and the draw's own
seed. The library expands the table into individuals (``saltus::engineering::crowd``: PCG64,
the same expansion as a scenario file's), so a draw is exactly the crowd the file describes:
one description of a crowd serves the scenario file, ``saltus assess`` and this module.
Each draw is assessed (:func:`saltus.assess`, the same 1-s running RMS acceleration with the
Wb weighting that ``saltus assess`` reports). :func:`monte_carlo` returns the draws as a
:class:`saltus.Table` (one row per draw: each individual's values as the expansion drew them
and the structure's vibration, named by docs/conventions.md) and the distribution of the peak
1-s RMS acceleration.

Draw ``i`` of a study with seed ``s`` has the crowd seed :func:`draw_seed` ``(s, i)`` (from
``numpy.random.SeedSequence(s, spawn_key=(i,))``, the ``i``-th child of
``SeedSequence(s).spawn``), so a draw does not depend on how many draws there are or how the
study is split into tasks: :func:`saltus.dask.crowd_monte_carlo` gives the same bytes as
:func:`monte_carlo`.

Example
-------
>>> from saltus.crowd import CrowdModel, Normal, monte_carlo
>>> m = CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
...                groups=2, people_per_group=20, rate_hz=Normal(2.0, 0.05))
>>> r = monte_carlo(m, draws=4, seed=1, duration_s=10.0, lead_s=2.0)
>>> r["draws"]["wddot_wb_rms1s_max_m_s2"].shape
(4,)
>>> r["draws"].columns[:3]
['index', 'group1_person_hz', 'group1_mass_kg']
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Union

import numpy as np

from . import _saltus
from ._table import Table

__all__ = [
    "Normal",
    "Uniform",
    "Fixed",
    "CrowdModel",
    "draw",
    "draw_seed",
    "crowd_table",
    "scenario_text",
    "monte_carlo",
    "summarise",
    "draws_table",
    "GROUP_KEYS",
    "GROUP_COLUMNS",
    "VIBRATION_KEYS",
]


def _toml_num(x: float) -> str:
    # repr of a float is its shortest round-trip form, which TOML reads back exactly.
    return repr(float(x))


@dataclass(frozen=True)
class Normal:
    """A normal distribution truncated to ``[low, high]`` (by drawing again): the scenario
    file's ``{ mean = .., sd = .., low = .., high = .. }``."""

    mean: float
    sd: float
    low: float = -math.inf
    high: float = math.inf

    def toml(self) -> str:
        """The distribution as a scenario file writes it."""
        parts = [f"mean = {_toml_num(self.mean)}", f"sd = {_toml_num(self.sd)}"]
        if math.isfinite(self.low):
            parts.append(f"low = {_toml_num(self.low)}")
        if math.isfinite(self.high):
            parts.append(f"high = {_toml_num(self.high)}")
        return "{ " + ", ".join(parts) + " }"

    def centre(self) -> float:
        """The mean, or the middle of ``[low, high]`` where the mean lies outside it."""
        if self.low <= self.mean <= self.high:
            return float(self.mean)
        return 0.5 * (self.low + self.high)

    def check(self, key: str) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.sd) and self.sd >= 0
                and self.low < self.high):
            raise ValueError(f"invalid {key} = {self}: need a finite mean, sd >= 0 and low < high")


@dataclass(frozen=True)
class Uniform:
    """A uniform distribution on ``[low, high)``: the scenario file's
    ``{ low = .., high = .. }`` (``low == high`` is that one value)."""

    low: float
    high: float

    def toml(self) -> str:
        if self.low == self.high:
            return _toml_num(self.low)
        return f"{{ low = {_toml_num(self.low)}, high = {_toml_num(self.high)} }}"

    def centre(self) -> float:
        return 0.5 * (self.low + self.high)

    def check(self, key: str) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"invalid {key} = {self}: need finite low <= high")


@dataclass(frozen=True)
class Fixed:
    """One value for everyone."""

    value: float

    def toml(self) -> str:
        return _toml_num(self.value)

    def centre(self) -> float:
        return float(self.value)

    def check(self, key: str) -> None:
        if not math.isfinite(self.value):
            raise ValueError(f"invalid {key} = {self.value}: must be a finite number")


Dist = Union[Normal, Uniform, Fixed, float]


def _dist(d: Dist, key: str) -> Union[Normal, Uniform, Fixed]:
    if isinstance(d, (Normal, Uniform, Fixed)):
        return d
    if isinstance(d, (int, float)) and not isinstance(d, bool):
        return Fixed(float(d))
    raise ValueError(f"invalid {key} = {d!r}: must be a number, Normal, Uniform or Fixed")


#: The drawn quantities of each individual, in docs/conventions.md's names: the keys of
#: :func:`draw`'s arrays.
GROUP_KEYS = ("person_hz", "mass_kg", "person_damping", "rate_hz", "actuator_bw", "phase_deg")

#: Each drawn quantity's column name in the draws' table (``group<k>_person_hz``...) and unit.
GROUP_COLUMNS = {
    "person_hz": ("person_hz", "Hz"),
    "mass_kg": ("mass_kg", "kg"),
    "person_damping": ("person_damping", "1"),
    "rate_hz": ("rate_hz", "Hz"),
    "actuator_bw": ("actuator_bw", "bw"),
    "phase_deg": ("phase_deg", "deg"),
}

#: The old names of the person's values, and their names now (docs/conventions.md).
_OLD_NAMES = {"natural_hz": "person_hz", "damping_ratio": "person_damping"}

#: Each :class:`CrowdModel` distribution and the ``[[crowd]]`` key it is written as.
_CROWD_KEYS = {
    "mass_kg": "mass_kg",
    "person_hz": "natural_hz",
    "person_damping": "damping_ratio",
    "rate_hz": "rate_hz",
    "actuator_bw": "amplitude_bw",
    "phase_deg": "phase_deg",
}

#: The vibration quantities of each draw (``saltus.assess``'s ``vibration``, named by
#: docs/conventions.md: ``wddot_wb_rms1s_max_m_s2`` is the largest 1-s running RMS of the
#: Wb-weighted acceleration, the library's ``max_rms_wb``).
VIBRATION_KEYS = (
    "w_dyn_absmax_mm",
    "wddot_absmax_m_s2",
    "wddot_absmax_pct_g",
    "wddot_rms_m_s2",
    "wddot_rms1s_max_m_s2",
    "wddot_rms1s_max_t_s",
    "wddot_wb_rms1s_max_m_s2",
    "wddot_wk_rms1s_max_m_s2",
    "wddot_vdv_m_s1_75",
    "wddot_wb_vdv_m_s1_75",
    "wddot_wk_vdv_m_s1_75",
)


def _deprecated(old: str) -> None:
    warnings.warn(
        f"CrowdModel's {old!r} is now {_OLD_NAMES[old]!r} (docs/conventions.md); "
        f"{old!r} will go",
        DeprecationWarning,
        stacklevel=3,
    )


_DEFAULTS = dict(
    groups=4,
    people_per_group=25,
    person_hz=Normal(3.0, 0.3, 1.5, 6.0),
    mass_kg=Normal(75.0, 12.0, 40.0, 130.0),
    person_damping=0.1,
    rate_hz=Normal(2.0, 0.05, 1.0, 4.0),
    actuator_bw=1.3,
    phase_deg=Uniform(0.0, 360.0),
    base_rate_hz=None,
    title="crowd Monte Carlo draw",
    extra_groups=(),
)


@dataclass(frozen=True, init=False)
class CrowdModel:
    """A structure and the distributions of the crowd jumping on it (SI units).

    ``groups`` individuals, each standing for ``people_per_group`` people (the ``[[crowd]]``
    table's ``individuals`` and ``people = groups x people_per_group``), all jumping. Each
    distribution is a number, :class:`Normal`, :class:`Uniform` or :class:`Fixed`, written into
    the table as the scenario file writes it: ``person_hz`` (the ``[[crowd]]``'s
    ``natural_hz``), ``mass_kg``, ``person_damping`` (``damping_ratio``), ``rate_hz``,
    ``actuator_bw`` (``amplitude_bw``, the first harmonic of each individual's rate) and
    ``phase_deg``. ``base_rate_hz`` is the scenario's ``rate_hz`` (default: the centre of
    ``rate_hz``'s distribution); ``extra_groups`` are ``[[groups]]`` tables (dicts of their keys)
    written before the crowd.

    Defaults: people of 3 Hz +- 0.3 Hz (legs with bent knees) and 75 +- 12 kg, leg damping 0.1,
    jumping to a 2 Hz beat with a spread of 0.05 Hz, an actuator of 1.3 body weights (normal
    jumping), and phases uniform over the cycle.

    The person's values were called ``natural_hz`` and ``damping_ratio``: those names are still
    accepted (and read) with a ``DeprecationWarning``.
    """

    structure_hz: float
    structure_damping: float
    modal_mass_kg: float
    groups: int
    people_per_group: int
    person_hz: Dist
    mass_kg: Dist
    person_damping: Dist
    rate_hz: Dist
    actuator_bw: Dist
    phase_deg: Dist
    base_rate_hz: Optional[float]
    title: str
    extra_groups: Sequence[Dict[str, float]] = field(default_factory=tuple)

    def __init__(
        self,
        structure_hz: float,
        structure_damping: float,
        modal_mass_kg: float,
        groups: int = 4,
        people_per_group: int = 25,
        person_hz: Dist = _DEFAULTS["person_hz"],
        mass_kg: Dist = _DEFAULTS["mass_kg"],
        person_damping: Dist = 0.1,
        rate_hz: Dist = _DEFAULTS["rate_hz"],
        actuator_bw: Dist = 1.3,
        phase_deg: Dist = _DEFAULTS["phase_deg"],
        base_rate_hz: Optional[float] = None,
        title: str = "crowd Monte Carlo draw",
        extra_groups: Sequence[Dict[str, float]] = (),
        **old,
    ):
        for name, value in old.items():
            if name not in _OLD_NAMES:
                raise TypeError(f"CrowdModel() got an unexpected keyword argument {name!r}")
            _deprecated(name)
            new = _OLD_NAMES[name]
            given = person_hz if new == "person_hz" else person_damping
            if given is not _DEFAULTS[new] and given != _DEFAULTS[new]:
                raise TypeError(f"CrowdModel() got both {name!r} and {new!r}")
            if new == "person_hz":
                person_hz = value
            else:
                person_damping = value
        values = dict(
            structure_hz=structure_hz,
            structure_damping=structure_damping,
            modal_mass_kg=modal_mass_kg,
            groups=groups,
            people_per_group=people_per_group,
            person_hz=person_hz,
            mass_kg=mass_kg,
            person_damping=person_damping,
            rate_hz=rate_hz,
            actuator_bw=actuator_bw,
            phase_deg=phase_deg,
            base_rate_hz=base_rate_hz,
            title=title,
            extra_groups=tuple(extra_groups),
        )
        for k, v in values.items():
            object.__setattr__(self, k, v)

    @property
    def natural_hz(self) -> Dist:
        """Deprecated: :attr:`person_hz`."""
        _deprecated("natural_hz")
        return self.person_hz

    @property
    def damping_ratio(self) -> Dist:
        """Deprecated: :attr:`person_damping`."""
        _deprecated("damping_ratio")
        return self.person_damping

    def validate(self) -> None:
        for name in ("structure_hz", "modal_mass_kg"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"invalid {name} = {v}: must be a positive number")
        if not (isinstance(self.groups, int) and self.groups >= 1):
            raise ValueError(f"invalid groups = {self.groups}: must be at least 1")
        if not (isinstance(self.people_per_group, int) and self.people_per_group >= 1):
            raise ValueError(
                f"invalid people_per_group = {self.people_per_group}: must be at least 1"
            )
        for key in _CROWD_KEYS:
            _dist(getattr(self, key), key).check(key)


def draw_seed(seed: int, i: int) -> int:
    """The ``[[crowd]]`` seed of draw ``i`` of a study with seed ``seed``: 63 bits of
    ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` (the ``i``-th child of
    ``SeedSequence(seed).spawn``), a function of ``(seed, i)`` alone."""
    ss = np.random.SeedSequence(seed, spawn_key=(int(i),))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def crowd_table(model: CrowdModel, seed: int) -> str:
    """The ``[[crowd]]`` table (TOML) of ``model``'s crowd with the crowd seed ``seed``."""
    lines = [
        "[[crowd]]",
        'name = "draw"',
        f"people = {model.groups * model.people_per_group}",
        f"individuals = {model.groups}",
        f"seed = {int(seed)}",
    ]
    for attr, key in _CROWD_KEYS.items():
        lines.append(f"{key} = {_dist(getattr(model, attr), attr).toml()}")
    return "\n".join(lines) + "\n"


def _base_rate(model: CrowdModel) -> float:
    if model.base_rate_hz is not None:
        return float(model.base_rate_hz)
    return _dist(model.rate_hz, "rate_hz").centre()


def scenario_text(model: CrowdModel, i: int, seed: int = 0) -> str:
    """The scenario file (TOML) of draw ``i`` of a study with seed ``seed``: the structure,
    ``extra_groups`` and the crowd as a ``[[crowd]]`` table seeded with :func:`draw_seed`."""
    if isinstance(i, dict):
        raise TypeError(
            "scenario_text(model, i, seed) takes the draw's number and the study's seed (a "
            "draw is its [[crowd]] table's expansion, not values drawn beforehand)"
        )
    model.validate()
    lines = [
        f'title = "{model.title} {int(i) + 1}"',
        f"rate_hz = {_toml_num(_base_rate(model))}",
        "",
        "[structure]",
        f"natural_hz = {_toml_num(model.structure_hz)}",
        f"damping_ratio = {_toml_num(model.structure_damping)}",
        f"modal_mass_kg = {_toml_num(model.modal_mass_kg)}",
    ]
    for extra in model.extra_groups:
        lines += ["", "[[groups]]"] + [
            f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}" for k, v in extra.items()
        ]
    lines += ["", crowd_table(model, draw_seed(seed, i))]
    return "\n".join(lines)


def _texts(model: CrowdModel, draws: int, seed: int) -> List[str]:
    model.validate()
    if not (isinstance(draws, int) and draws >= 1):
        raise ValueError(f"invalid draws = {draws}: must be at least 1")
    return [scenario_text(model, i, seed) for i in range(draws)]


class _Drawn(dict):
    """:func:`draw`'s arrays by :data:`GROUP_KEYS`; the old keys ``natural_hz`` and
    ``damping_ratio`` still read ``person_hz`` and ``person_damping``, with a
    ``DeprecationWarning``."""

    def __missing__(self, key):
        if key in _OLD_NAMES:
            warnings.warn(
                f"the drawn values' {key!r} is now {_OLD_NAMES[key]!r} (docs/conventions.md)",
                DeprecationWarning,
                stacklevel=2,
            )
            return self[_OLD_NAMES[key]]
        raise KeyError(key)


def _individuals(model: CrowdModel, texts: List[str]) -> Dict[str, np.ndarray]:
    """Each draw's individuals as the library expanded them: ``(draws, groups)`` arrays."""
    out = _Drawn((k, np.empty((len(texts), model.groups))) for k in GROUP_KEYS)
    first = len(model.extra_groups)
    for i, text in enumerate(texts):
        with warnings.catch_warnings():
            # The typical-range warnings of a drawn crowd are the model's, not the draw's.
            warnings.simplefilter("ignore", UserWarning)
            d = _saltus.Scenario.parse(text, f"draw {i}").to_dict()
        si_groups = d["input"]["groups"][first:]
        nd_groups = d["params"]["groups"][first:]
        for g, (si, nd) in enumerate(zip(si_groups, nd_groups)):
            out["person_hz"][i, g] = si["natural_hz"]
            out["mass_kg"][i, g] = si["mass_kg"]
            out["person_damping"][i, g] = si["damping_ratio"]
            out["rate_hz"][i, g] = si["rate_hz"]
            if nd["actuator"]:
                # The amplitude in body weights as the file gave it (A = amplitude_bw), the
                # phase in degrees as the file gave it.
                out["actuator_bw"][i, g] = nd["actuator"][0]["amplitude"]
                out["phase_deg"][i, g] = si["actuator"][0][2]
            else:  # a drawn amplitude of 0: no actuator
                out["actuator_bw"][i, g] = 0.0
                out["phase_deg"][i, g] = math.nan
    return out


def draw(model: CrowdModel, draws: int, seed: int) -> Dict[str, np.ndarray]:
    """The drawn individuals: for each key of :data:`GROUP_KEYS` a ``(draws, groups)`` array,
    as the library's expansion of each draw's ``[[crowd]]`` table drew them. Draw ``i`` has the
    crowd seed :func:`draw_seed` ``(seed, i)``."""
    return _individuals(model, _texts(model, draws, seed))


def _vibration(
    texts: List[str], duration_s: float, lead_s: float, sample_rate_hz: float, progress=None
) -> Table:
    return _saltus._assess_vibration(
        texts, duration_s=duration_s, lead_s=lead_s, sample_rate_hz=sample_rate_hz,
        progress=progress,
    )


def summarise(values: np.ndarray, limit: Optional[float] = None) -> Dict[str, float]:
    """Mean, standard deviation, 5/50/95 % quantiles and maximum of ``values``, and the
    fraction above ``limit`` (if given)."""
    v = np.asarray(values, dtype=float)
    out = {
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else float("nan"),
        "p05": float(np.quantile(v, 0.05)),
        "p50": float(np.quantile(v, 0.50)),
        "p95": float(np.quantile(v, 0.95)),
        "max": float(v.max()),
    }
    if limit is not None:
        out["fraction_above_limit"] = float(np.mean(v > limit))
        out["limit"] = float(limit)
    return out


def draws_table(
    model: CrowdModel, drawn: Dict[str, np.ndarray], vibration: Table, seed: int = 0
) -> Table:
    """One row per draw: ``index`` (from 0), each individual's drawn values
    (``group<k>_person_hz``, ``group<k>_mass_kg``, ``group<k>_person_damping``,
    ``group<k>_rate_hz``, ``group<k>_actuator_bw``, ``group<k>_phase_deg``; the phase is NaN
    where the drawn amplitude is 0) and the vibration columns of :data:`VIBRATION_KEYS`. The
    table's ``meta`` holds ``groups`` and each draw's crowd seed (``crowd_seeds``)."""
    n = len(vibration)
    cols: Dict[str, np.ndarray] = {"index": np.arange(n, dtype=np.uint64)}
    units = {"index": "count"}
    for g in range(model.groups):
        for key in GROUP_KEYS:
            name, unit = GROUP_COLUMNS[key]
            c = f"group{g + 1}_{name}"
            cols[c] = np.ascontiguousarray(drawn[key][:, g])
            units[c] = unit
    for k in VIBRATION_KEYS:
        cols[k] = vibration[k]
        units[k] = vibration.units[k]
    meta = {"groups": model.groups, "crowd_seeds": [draw_seed(seed, i) for i in range(n)]}
    return Table(cols, units, meta)


def _result(model, texts, parts, limit, seed):
    drawn = _individuals(model, texts)
    vib = Table.concat(parts)
    table = draws_table(model, drawn, vib, seed)
    return {
        "drawn": drawn,
        "draws": table,
        "summary": summarise(table["wddot_wb_rms1s_max_m_s2"], limit),
    }


def monte_carlo(
    model: CrowdModel,
    draws: int,
    seed: int = 0,
    *,
    duration_s: float = 60.0,
    lead_s: float = 10.0,
    sample_rate_hz: float = 1000.0,
    limit: Optional[float] = 1.27,
    progress=None,
) -> Dict[str, object]:
    """Assesses ``draws`` crowds drawn from ``model`` (in parallel on this machine).

    ``progress(done, total)``, if given, is called from this thread (in draws) at most about
    10 times a second and once at the end.

    Returns ``drawn`` (the individuals as drawn, :func:`draw`), ``draws`` (a
    :class:`saltus.Table`, one row per draw: :func:`draws_table`) and ``summary``: the
    distribution of the peak 1-s RMS acceleration (Wb weighted, ``wddot_wb_rms1s_max_m_s2``)
    against ``limit`` (default 1.27 m/s^2, the top of level C of IStructE/DCLG/DCMS 2008; see
    ``saltus assess``'s caveat on the limits). Draw ``i`` is the assessment of
    :func:`scenario_text` ``(model, i, seed)``.
    """
    texts = _texts(model, draws, seed)
    part = _vibration(texts, duration_s, lead_s, sample_rate_hz, progress)
    return _result(model, texts, [part], limit, seed)
