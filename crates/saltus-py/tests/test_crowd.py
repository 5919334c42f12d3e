"""The crowd Monte Carlo: each draw is a scenario file whose crowd is a ``[[crowd]]`` table
expanded by the library (one description of a crowd), draws independent of the split, each
draw's number the assessment of its own scenario file."""

from __future__ import annotations

import math
import warnings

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
    # The seed of draw i is a function of (seed, i): SeedSequence(seed).spawn's i-th child.
    child = np.random.SeedSequence(11).spawn(5)[4]
    assert crowd.draw_seed(11, 4) == int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
    assert len({crowd.draw_seed(11, i) for i in range(100)}) == 100


def test_a_draw_is_the_crowd_its_scenario_file_describes():
    # The draw's scenario holds one [[crowd]] table with the model's distributions and the
    # draw's seed; the drawn values are the library's expansion of that table, exactly: the
    # same table in a file of its own (another structure, which the crowd does not depend on)
    # gives the same individuals.
    text = crowd.scenario_text(MODEL, 2, seed=11)
    assert text.count("[[crowd]]") == 1 and "[[groups]]" not in text
    assert f"seed = {crowd.draw_seed(11, 2)}" in text
    assert "individuals = 2" in text and "people = 40" in text
    assert "natural_hz = { mean = 3.0, sd = 0.3, low = 1.5, high = 6.0 }" in text
    assert "phase_deg = { low = 0.0, high = 360.0 }" in text
    d = crowd.draw(MODEL, 3, seed=11)
    own = saltus.Scenario.parse(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 7.0\ndamping_ratio = 0.05\n"
        "modal_mass_kg = 1e6\n\n" + crowd.crowd_table(MODEL, crowd.draw_seed(11, 2))
    ).to_dict()
    for g, si in enumerate(own["input"]["groups"]):
        assert si["people"] == 20
        assert d["mass_kg"][2, g] == si["mass_kg"]
        assert d["person_hz"][2, g] == si["natural_hz"]
        assert d["person_damping"][2, g] == si["damping_ratio"] == 0.1
        assert d["rate_hz"][2, g] == si["rate_hz"]
        assert d["phase_deg"][2, g] == si["actuator"][0][2]
        assert d["actuator_bw"][2, g] == own["params"]["groups"][g]["actuator"][0]["amplitude"]
        # amplitude_n = amplitude_bw m g, to rounding.
        assert math.isclose(si["actuator"][0][1], 1.3 * si["mass_kg"] * 9.80665, rel_tol=1e-15)


def test_distributions_are_respected():
    d = crowd.draw(MODEL, 400, seed=3)
    assert np.all((d["person_hz"] >= 1.5) & (d["person_hz"] <= 6.0))
    assert np.all((d["phase_deg"] >= 0) & (d["phase_deg"] < 360))
    assert np.all(d["person_damping"] == 0.1)
    assert np.all(d["actuator_bw"] == 1.3)
    # 800 draws of N(75, 12) truncated at 40 and 130 (2.9 and 4.6 sd out: the truncation moves
    # the mean by 0.07 kg, 0.16 standard errors): mean within 4 standard errors, sd within 4
    # standard errors of a normal's sample sd (12 / sqrt(2 x 799)).
    assert abs(d["mass_kg"].mean() - 75.0) < 4 * 12 / np.sqrt(800)
    assert abs(d["mass_kg"].std(ddof=1) - 12.0) < 4 * 12 / np.sqrt(2 * 799)
    # Rates N(2, 0.05): a spread, every individual its own.
    assert abs(d["rate_hz"].mean() - 2.0) < 4 * 0.05 / np.sqrt(800)
    assert len(np.unique(d["rate_hz"])) == 800


def test_each_value_is_the_assessment_of_its_scenario():
    r = crowd.monte_carlo(MODEL, draws=3, seed=5, duration_s=8.0, lead_s=2.0)
    t = r["draws"]
    assert isinstance(t, saltus.Table) and len(t) == 3
    assert t["index"].tolist() == [0, 1, 2]
    assert t.meta["crowd_seeds"] == [crowd.draw_seed(5, i) for i in range(3)]
    for i in range(3):
        text = crowd.scenario_text(MODEL, i, seed=5)
        a = saltus.assess(saltus.Scenario.parse(text), duration_s=8.0, lead_s=2.0)
        assert t["wddot_wb_rms1s_max_m_s2"][i] == a["vibration"]["wddot_wb_rms1s_max_m_s2"]
        assert t["wddot_absmax_m_s2"][i] == a["vibration"]["wddot_absmax_m_s2"]
        assert t["wddot_wb_vdv_m_s1_75"][i] == a["vibration"]["wddot_wb_vdv_m_s1_75"]
        # The table holds the individuals the file's expansion drew, exactly.
        s = saltus.Scenario.parse(text).to_dict()
        assert t["group1_mass_kg"][i] == s["input"]["groups"][0]["mass_kg"]
        assert t["group2_person_hz"][i] == s["input"]["groups"][1]["natural_hz"]
        assert t["group2_rate_hz"][i] == s["input"]["groups"][1]["rate_hz"]
    assert np.array_equal(t["group1_mass_kg"], r["drawn"]["mass_kg"][:, 0])
    assert r["summary"]["max"] == t["wddot_wb_rms1s_max_m_s2"].max()
    assert t.units["group1_mass_kg"] == "kg" and t.units["wddot_wb_vdv_m_s1_75"] == "m/s^1.75"
    assert t.units["group1_person_damping"] == "1" and t.units["group1_actuator_bw"] == "bw"


def test_fixed_crowd_is_one_scenario():
    # No spread: every draw is the same crowd (only the seed differs), so every value is the
    # same.
    m = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=1, people_per_group=30, person_hz=3.0, mass_kg=80.0,
                         rate_hz=2.0, phase_deg=0.0)
    r = crowd.monte_carlo(m, draws=3, seed=0, duration_s=8.0, lead_s=2.0)
    v = r["draws"]["wddot_wb_rms1s_max_m_s2"]
    assert np.all(v == v[0])
    # and it is the crowd written as one group of the same people.
    group = saltus.Scenario.parse(
        "rate_hz = 2.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.02\n"
        "modal_mass_kg = 40000.0\n[[groups]]\npeople = 30\nmass_kg = 80.0\nnatural_hz = 3.0\n"
        "damping_ratio = 0.1\nrate_hz = 2.0\n[[groups.actuator]]\nn = 1\namplitude_bw = 1.3\n"
        "phase_deg = 0.0\n")
    a = saltus.assess(group, duration_s=8.0, lead_s=2.0)
    assert v[0] == a["vibration"]["wddot_wb_rms1s_max_m_s2"]


def test_old_names_are_accepted_with_a_deprecation_warning():
    with pytest.warns(DeprecationWarning, match="'natural_hz' is now 'person_hz'"):
        old = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02,
                               modal_mass_kg=40000.0, natural_hz=3.2)
    with pytest.warns(DeprecationWarning, match="'damping_ratio' is now 'person_damping'"):
        old2 = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02,
                                modal_mass_kg=40000.0, damping_ratio=0.2)
    assert old.person_hz == 3.2 and old2.person_damping == 0.2
    new = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                           person_hz=3.2)
    assert old == new
    with pytest.warns(DeprecationWarning):
        assert new.natural_hz == 3.2
    d = crowd.draw(MODEL, 2, seed=1)
    with pytest.warns(DeprecationWarning, match="'natural_hz' is now 'person_hz'"):
        assert d["natural_hz"] is d["person_hz"]
    with pytest.warns(DeprecationWarning):
        assert d["damping_ratio"] is d["person_damping"]
    with pytest.raises(KeyError):
        d["spread"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new names warn of nothing
        crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         person_hz=3.2, person_damping=0.2)
    with pytest.raises(TypeError, match="both"):
        with pytest.warns(DeprecationWarning):
            crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=4e4,
                             person_hz=3.2, natural_hz=3.3)
    with pytest.raises(TypeError, match="unexpected keyword"):
        crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=4e4,
                         natral_hz=3.2)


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
    with pytest.raises(ValueError, match="sd >= 0"):
        crowd.draw(crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02,
                                    modal_mass_kg=1e4, mass_kg=crowd.Normal(80.0, -1.0)), 2, 0)
    # A distribution the library cannot draw inside its key's range: its one-line error,
    # naming the [[crowd]] key.
    with pytest.raises(saltus.ParameterError, match=r"crowd\[1\]\.natural_hz"):
        crowd.draw(crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02,
                                    modal_mass_kg=1e4,
                                    person_hz=crowd.Normal(3.0, 0.1, 10.0, 20.0)), 2, 0)
