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
