"""``assess_sweep`` dropped each value's warnings (issue #23, the unit slip): a swept value
outside the typical range now gives a Python warning naming it, and ``row_warnings`` carries
it per value."""

from __future__ import annotations

import pathlib
import warnings

import saltus

REPO = pathlib.Path(__file__).resolve().parents[3]


def test_assess_sweep_warns_about_each_value_outside_the_typical_range():
    sc = saltus.Scenario.load(REPO / "examples" / "scenarios" / "concert.toml")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = saltus.assess_sweep(sc, "jump_hz", [2.0, 12.6], duration_s=2.0, lead_s=1.0)
    texts = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert len(texts) == 1, texts
    assert texts[0].startswith("at jump_hz = 12.6: rate_hz = 12.6 Hz is outside"), texts
    assert "2.005 Hz" in texts[0]
    assert s["row_warnings"][0] == []
    assert s["row_warnings"][1][0].startswith("rate_hz = 12.6 Hz")
    assert s["warnings"] == texts


def test_assess_sweep_of_several_modes_is_the_clis_and_warns_per_value():
    """Several modes: the library's sweep (the CLI's sweep.csv columns, one row per value),
    the middle value the scenario's own rate and so ``assess`` run alone, and a rate outside
    the typical range warned about at its value."""
    path = REPO / "examples" / "scenarios" / "two_mode_tier.toml"
    sc = saltus.Scenario.load(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = saltus.assess_sweep(sc, "rate_hz", [1.9, 2.0, 12.6], duration_s=3.0, lead_s=1.0)
    texts = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert any(t.startswith("at rate_hz = 12.6:") for t in texts), texts
    t = s["points"]
    assert t["rate_hz"].tolist() == [1.9, 2.0, 12.6]
    assert s["point_names"] == ["front", "back", "tip"]
    alone = saltus.assess(sc, duration_s=3.0, lead_s=1.0)
    for i, p in enumerate(alone["points"]):
        assert t[f"acc{i + 1}_wb_rms1s_max_m_s2"][1] == p["vibration"]["wddot_wb_rms1s_max_m_s2"]
    assert t["regime"][1] == alone["regime"]
    assert s["row_warnings"][2] and not s["row_warnings"][0]
