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
    t = r["draws"]
    assert isinstance(t, saltus.Table) and len(t) == 3
    assert t["index"].tolist() == [0, 1, 2]
    for i in range(3):
        text = crowd.scenario_text(MODEL, r["drawn"], i)
        a = saltus.assess(saltus.Scenario.parse(text), duration_s=8.0, lead_s=2.0)
        assert t["wddot_wb_rms1s_max_m_s2"][i] == a["vibration"]["max_rms_wb"]
        assert t["wddot_absmax_m_s2"][i] == a["vibration"]["peak_acceleration"]
        assert t["wddot_wb_vdv_m_s1_75"][i] == a["vibration"]["vdv_wb"]
        # The file holds the drawn numbers exactly, and so does the table.
        s = saltus.Scenario.parse(text).to_dict()
        assert s["input"]["groups"][0]["mass_kg"] == r["drawn"]["mass_kg"][i, 0]
        assert t["group1_mass_kg"][i] == r["drawn"]["mass_kg"][i, 0]
        assert t["group2_person_hz"][i] == r["drawn"]["natural_hz"][i, 1]
    assert r["summary"]["max"] == t["wddot_wb_rms1s_max_m_s2"].max()
    assert t.units["group1_mass_kg"] == "kg" and t.units["wddot_wb_vdv_m_s1_75"] == "m/s^1.75"


def test_fixed_crowd_is_one_scenario():
    # No spread: every draw is the same crowd, so every value is the same.
    m = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=1, people_per_group=30, natural_hz=3.0, mass_kg=80.0,
                         rate_hz=2.0, phase_deg=0.0)
    r = crowd.monte_carlo(m, draws=3, seed=0, duration_s=8.0, lead_s=2.0)
    v = r["draws"]["wddot_wb_rms1s_max_m_s2"]
    assert np.all(v == v[0])


def test_progress_counts_the_draws():
    calls = []
    crowd.monte_carlo(MODEL, draws=4, seed=1, duration_s=4.0, lead_s=1.0,
                      progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (4, 4)
    assert all(t == 4 for _, t in calls)
    assert [d for d, _ in calls] == sorted({d for d, _ in calls})


def test_bad_models():
    with pytest.raises(ValueError):
        crowd.draw(crowd.CrowdModel(structure_hz=0.0, structure_damping=0.02,
                                    modal_mass_kg=1e4), 2, 0)
    with pytest.raises(ValueError):
        crowd.draw(MODEL, 0, 0)
