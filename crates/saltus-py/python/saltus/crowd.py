"""Crowd Monte Carlo: the spread of a structure's response over many drawn crowds.

A crowd is ``groups`` groups of ``people_per_group`` people each. For every draw, each group's
natural frequency, mass, leg damping, jumping rate, actuator amplitude and phase are drawn from
the distributions of a :class:`CrowdModel`; the crowd on the structure is written as a scenario
file (:func:`scenario_text`) and assessed (:func:`saltus.assess`, the same 1-s running RMS
acceleration with the Wb weighting that ``saltus assess`` reports). :func:`monte_carlo`
returns the draws as a :class:`saltus.Table` (one row per draw: each group's drawn values and
the structure's vibration, named by docs/conventions.md) and the distribution of the peak 1-s
RMS acceleration.

Draw ``i`` of a study with seed ``s`` comes from its own random stream
(``numpy.random.SeedSequence(s).spawn``), so a draw does not depend on how the study is split
into tasks: :func:`saltus.dask.crowd_monte_carlo` gives the same bytes as :func:`monte_carlo`.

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
    "scenario_text",
    "monte_carlo",
    "summarise",
    "draws_table",
    "GROUP_COLUMNS",
    "VIBRATION_KEYS",
]


@dataclass(frozen=True)
class Normal:
    """A normal distribution truncated to ``[low, high]`` (by redrawing)."""

    mean: float
    sd: float
    low: float = -math.inf
    high: float = math.inf

    def sample(self, rng: np.random.Generator) -> float:
        if not (math.isfinite(self.mean) and self.sd >= 0 and self.low < self.high):
            raise ValueError(f"invalid {self}: need a finite mean, sd >= 0 and low < high")
        for _ in range(10_000):
            v = float(rng.normal(self.mean, self.sd))
            if self.low <= v <= self.high:
                return v
        raise ValueError(f"{self}: no draw within [low, high] in 10000 tries")


@dataclass(frozen=True)
class Uniform:
    """A uniform distribution on ``[low, high)``."""

    low: float
    high: float

    def sample(self, rng: np.random.Generator) -> float:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"invalid {self}: need finite low <= high")
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class Fixed:
    """One value."""

    value: float

    def sample(self, rng: np.random.Generator) -> float:
        return float(self.value)


Dist = Union[Normal, Uniform, Fixed, float]


def _sample(d: Dist, rng: np.random.Generator) -> float:
    return float(d) if isinstance(d, (int, float)) else d.sample(rng)


#: The drawn quantities of each group, in the order they are drawn.
GROUP_KEYS = ("natural_hz", "mass_kg", "damping_ratio", "rate_hz", "actuator_bw", "phase_deg")

#: Each drawn group quantity's column name in the draws' table (docs/conventions.md's names:
#: ``group<k>_person_hz`` for the drawn ``natural_hz``...) and unit.
GROUP_COLUMNS = {
    "natural_hz": ("person_hz", "Hz"),
    "mass_kg": ("mass_kg", "kg"),
    "damping_ratio": ("person_damping", "1"),
    "rate_hz": ("rate_hz", "Hz"),
    "actuator_bw": ("actuator_bw", "bw"),
    "phase_deg": ("phase_deg", "deg"),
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


@dataclass(frozen=True)
class CrowdModel:
    """A structure and the distributions of the crowd jumping on it (SI units).

    Defaults: people of 3 Hz +- 0.3 Hz (legs with bent knees) and 75 +- 12 kg, leg damping 0.1,
    jumping to a 2 Hz beat with a spread of 0.05 Hz, an actuator of 1.3 body weights (normal
    jumping), and phases uniform over the cycle.
    """

    structure_hz: float
    structure_damping: float
    modal_mass_kg: float
    groups: int = 4
    people_per_group: int = 25
    natural_hz: Dist = Normal(3.0, 0.3, 1.5, 6.0)
    mass_kg: Dist = Normal(75.0, 12.0, 40.0, 130.0)
    damping_ratio: Dist = 0.1
    rate_hz: Dist = Normal(2.0, 0.05, 1.0, 4.0)
    actuator_bw: Dist = 1.3
    phase_deg: Dist = Uniform(0.0, 360.0)
    base_rate_hz: Optional[float] = None
    title: str = "crowd Monte Carlo draw"
    extra_groups: Sequence[Dict[str, float]] = field(default_factory=tuple)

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


def draw(model: CrowdModel, draws: int, seed: int) -> Dict[str, np.ndarray]:
    """The drawn group parameters: for each key of :data:`GROUP_KEYS` a ``(draws, groups)``
    array. Draw ``i`` uses its own stream ``SeedSequence(seed).spawn(draws)[i]``."""
    model.validate()
    if not (isinstance(draws, int) and draws >= 1):
        raise ValueError(f"invalid draws = {draws}: must be at least 1")
    streams = np.random.SeedSequence(seed).spawn(draws)
    out = {k: np.empty((draws, model.groups)) for k in GROUP_KEYS}
    for i, ss in enumerate(streams):
        rng = np.random.default_rng(ss)
        for g in range(model.groups):
            for k in GROUP_KEYS:
                out[k][i, g] = _sample(getattr(model, k), rng)
    return out


def _num(x: float) -> str:
    # repr of a float is its shortest round-trip form, which TOML reads back exactly.
    return repr(float(x))


def scenario_text(model: CrowdModel, drawn: Dict[str, np.ndarray], i: int) -> str:
    """The scenario file (TOML) of draw ``i``."""
    base = model.base_rate_hz
    if base is None:
        base = float(np.mean(drawn["rate_hz"][i]))
    lines = [
        f'title = "{model.title} {i + 1}"',
        f"rate_hz = {_num(base)}",
        "",
        "[structure]",
        f"natural_hz = {_num(model.structure_hz)}",
        f"damping_ratio = {_num(model.structure_damping)}",
        f"modal_mass_kg = {_num(model.modal_mass_kg)}",
    ]
    for g in range(model.groups):
        lines += [
            "",
            "[[groups]]",
            f'name = "group {g + 1}"',
            f"people = {model.people_per_group}",
            f"mass_kg = {_num(drawn['mass_kg'][i, g])}",
            f"natural_hz = {_num(drawn['natural_hz'][i, g])}",
            f"damping_ratio = {_num(drawn['damping_ratio'][i, g])}",
            f"rate_hz = {_num(drawn['rate_hz'][i, g])}",
            "",
            "[[groups.actuator]]",
            "n = 1",
            f"amplitude_bw = {_num(drawn['actuator_bw'][i, g])}",
            f"phase_deg = {_num(drawn['phase_deg'][i, g])}",
        ]
    for extra in model.extra_groups:
        lines += ["", "[[groups]]"] + [
            f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}" for k, v in extra.items()
        ]
    return "\n".join(lines) + "\n"


def _texts(model: CrowdModel, draws: int, seed: int):
    drawn = draw(model, draws, seed)
    return drawn, [scenario_text(model, drawn, i) for i in range(draws)]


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


def draws_table(model: CrowdModel, drawn: Dict[str, np.ndarray], vibration: Table) -> Table:
    """One row per draw: ``index`` (from 0), each group's drawn values
    (``group<k>_person_hz``, ``group<k>_mass_kg``, ``group<k>_person_damping``,
    ``group<k>_rate_hz``, ``group<k>_actuator_bw``, ``group<k>_phase_deg``) and the vibration
    columns of :data:`VIBRATION_KEYS`."""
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
    return Table(cols, units, {"groups": model.groups})


def _result(model, drawn, parts, limit):
    vib = Table.concat(parts)
    table = draws_table(model, drawn, vib)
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

    Returns ``drawn`` (the drawn values, :func:`draw`), ``draws`` (a :class:`saltus.Table`,
    one row per draw: :func:`draws_table`) and ``summary``: the distribution of the peak 1-s
    RMS acceleration (Wb weighted, ``wddot_wb_rms1s_max_m_s2``) against ``limit`` (default
    1.27 m/s^2, the top of level C of IStructE/DCLG/DCMS 2008; see ``saltus assess``'s caveat
    on the limits).
    """
    drawn, texts = _texts(model, draws, seed)
    part = _vibration(texts, duration_s, lead_s, sample_rate_hz, progress)
    return _result(model, drawn, [part], limit)
