"""The crowd Monte Carlo: draws independent of the split, each draw's number is the assessment
of its own scenario file."""

from __future__ import annotations

import numpy as np
import pytest

import saltus
import saltus.crowd as crowd

MODEL = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=2, people_per_group=20)


def test_draw_i_does_not_depend_on_the_number_of_draws():
    a = crowd.draw(MODEL, 3, seed=11)
    b = crowd.draw(MODEL, 8, seed=11)
    for k in crowd.GROUP_KEYS:
        assert a[k].shape == (3, 2)
        assert np.array_equal(a[k], b[k][:3])
    assert not np.array_equal(crowd.draw(MODEL, 3, seed=12)["mass_kg"], a["mass_kg"])


def test_distributions_are_respected():
    d = crowd.draw(MODEL, 400, seed=3)
    assert np.all((d["natural_hz"] >= 1.5) & (d["natural_hz"] <= 6.0))
    assert np.all((d["phase_deg"] >= 0) & (d["phase_deg"] < 360))
    assert np.all(d["damping_ratio"] == 0.1)
    # 800 draws of N(75, 12) truncated far out: mean within 4 standard errors.
    assert abs(d["mass_kg"].mean() - 75.0) < 4 * 12 / np.sqrt(800)


def test_each_value_is_the_assessment_of_its_scenario():
    r = crowd.monte_carlo(MODEL, draws=3, seed=5, duration_s=8.0, lead_s=2.0)
    for i in range(3):
        text = crowd.scenario_text(MODEL, r["draws"], i)
        a = saltus.assess(saltus.Scenario.parse(text), duration_s=8.0, lead_s=2.0)
        assert r["max_rms_wb"][i] == a["vibration"]["max_rms_wb"]
        assert r["peak_acceleration"][i] == a["vibration"]["peak_acceleration"]
        # The file holds the drawn numbers exactly.
        s = saltus.Scenario.parse(text).to_dict()
        assert s["input"]["groups"][0]["mass_kg"] == r["draws"]["mass_kg"][i, 0]
    assert r["summary"]["max"] == r["max_rms_wb"].max()


def test_fixed_crowd_is_one_scenario():
    # No spread: every draw is the same crowd, so every value is the same.
    m = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=1, people_per_group=30, natural_hz=3.0, mass_kg=80.0,
                         rate_hz=2.0, phase_deg=0.0)
    r = crowd.monte_carlo(m, draws=3, seed=0, duration_s=8.0, lead_s=2.0)
    assert np.all(r["max_rms_wb"] == r["max_rms_wb"][0])


def test_bad_models():
    with pytest.raises(ValueError):
        crowd.draw(crowd.CrowdModel(structure_hz=0.0, structure_damping=0.02,
                                    modal_mass_kg=1e4), 2, 0)
    with pytest.raises(ValueError):
        crowd.draw(MODEL, 0, 0)
