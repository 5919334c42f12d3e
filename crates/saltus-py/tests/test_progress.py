"""Issue #24: progress callbacks of the long calls, and ``sweep(transient="auto")``."""

from __future__ import annotations

import threading
import time

import pytest

import saltus
import saltus.crowd as crowd


class Recorder:
    """A progress callback that records its calls, their thread and their times."""

    def __init__(self):
        self.calls = []
        self.threads = set()
        self.times = []

    def __call__(self, done, total):
        self.calls.append((done, total))
        self.threads.add(threading.get_ident())
        self.times.append(time.perf_counter())

    def check(self, total):
        assert self.calls, "never called"
        assert self.calls[-1] == (total, total)
        assert all(t == total for _, t in self.calls)
        done = [d for d, _ in self.calls]
        assert done == sorted(done) and len(set(done)) == len(done), done
        # From the calling thread, never from a worker.
        assert self.threads == {threading.get_ident()}
        # At most about 10 a second: consecutive calls (but the last) 100 ms apart or more.
        gaps = [b - a for a, b in zip(self.times[:-2], self.times[1:-1])]
        assert all(g >= 0.09 for g in gaps), gaps


def test_sweep_progress_both_models(scenario_path):
    r = Recorder()
    saltus.sweep("eta", 0.5, 2.5, 40, base=saltus.Params(), periods=50, direction="both", progress=r)
    r.check(80)
    r = Recorder()
    s = saltus.Scenario.load(scenario_path)
    saltus.sweep("jump_hz", 1.8, 2.2, 4, base=s, transient=30, periods=10, progress=r)
    r.check(4)


def test_map_basins_and_assess_sweep_progress(repo):
    r = Recorder()
    start = time.perf_counter()
    m = saltus.map(("omega", 0.6, 1.4, 40), ("eta", 0, 3, 30), base=saltus.Params(),
                   transient=1000, progress=r)
    took = time.perf_counter() - start
    r.check(1200)
    # A map that lasts longer than the callback's 100-ms interval reports along the way, not
    # only at the end (about 0.5 s of work on 2 cores: judged on the time it really took).
    if took > 0.3:
        assert len(r.calls) >= 2, (r.calls, took)
    assert len(m["cells"]) == 1200
    r = Recorder()
    saltus.map(("omega", 0.6, 1.4, 4), ("eta", 0, 3, 6), base=saltus.Params(),
                      shard=(2, 3), progress=r)
    r.check(8)
    r = Recorder()
    saltus.basins(saltus.Params(eta=2.41), (-6, 6, 9), (-6, 6, 7), transient=100, periods=50,
                  progress=r)
    r.check(63)
    r = Recorder()
    c = saltus.Scenario.load(repo / "examples" / "scenarios" / "concert_jumping.toml")
    saltus.assess_sweep(c, "jump_hz", [1.9, 2.0, 2.1], duration_s=3.0, lead_s=1.0, progress=r)
    r.check(3)


def test_progress_from_a_worker_pool_is_deterministic():
    """The callback does not change the result (the same bytes with and without it)."""
    x, y = ("omega", 0.6, 1.4, 9), ("eta", 0, 3, 7)
    a = saltus.map(x, y, base=saltus.Params(), transient=50, periods=20)
    b = saltus.map(x, y, base=saltus.Params(), transient=50, periods=20,
                          progress=lambda d, t: None)
    assert a["text"] == b["text"] and a["cells"] == b["cells"]


def test_an_exception_in_the_callback_stops_the_call():
    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop(f"{done} of {total}")

    start = time.perf_counter()
    with pytest.raises(Stop):
        saltus.map(("omega", 0.5, 1.5, 200), ("eta", 0, 3, 200), base=saltus.Params(),
                          progress=stop)
    assert time.perf_counter() - start < 5.0
    # The next call works.
    assert len(saltus.map(("omega", 0.6, 1.4, 3), ("eta", 0, 3, 2),
                                 base=saltus.Params())["cells"]) == 6


def test_transient_auto_is_the_clis(cli):
    base = saltus.Params(0.1, 0.9, 1.0)
    s = saltus.sweep("eta", 1.0, 2.4, 8, base=base, transient="auto", periods=50, direction="both")
    j = cli(["sweep", "--param", "eta", "--start", 1.0, "--stop", 2.4, "--steps", 8, "--periods", 50,
             "--transient", "auto", "--direction", "both", "--json"], json_out=True)
    for side in ["up", "down"]:
        pts = [p for p in j["points"] if p["direction"] == side]
        d = s[side]
        assert d["transient_used"].tolist() == [p["transient_used"] for p in pts]
        assert d["transient_end"].tolist() == [p["transient_end"] for p in pts]
        assert d["settled"].tolist() == [p["settled"] for p in pts]
        assert d["regime"].tolist() == [p["regime"] for p in pts]
    assert min(s["up"]["transient_used"]) >= 200
    capped = saltus.sweep("eta", 1.0, 2.4, 8, base=base, transient="auto", transient_cap=300,
                          periods=50)
    assert max(capped["up"]["transient_used"]) <= 300


def test_transient_auto_for_a_scenario(scenario_path):
    s = saltus.Scenario.load(scenario_path)
    a = saltus.sweep("jump_hz", 1.8, 2.2, 3, base=s, transient="auto", periods=20)
    up = a["up"]
    assert all(200 <= t <= 20000 for t in up["transient_used"].tolist())
    assert set(up["transient_end"].tolist()) <= {"periodic", "lyapunov", "cap"}
    fixed = saltus.sweep("jump_hz", 1.8, 2.2, 3, base=s, transient=150, periods=20)
    assert fixed["up"]["transient_used"].tolist() == [150, 150, 150]
    assert fixed["up"]["transient_end"].tolist() == ["fixed"] * 3


def test_bad_transients_are_refused():
    p = saltus.Params()
    for kwargs, msg in [
        (dict(transient="soon"), "neither a number of periods nor 'auto'"),
        (dict(transient=100, transient_cap=500), "transient_cap needs transient='auto'"),
        (dict(transient="auto", transient_cap=50), "must be at least 200"),
        (dict(transient=-3), "a number of periods"),
    ]:
        with pytest.raises(saltus.ParameterError, match=msg):
            saltus.sweep("eta", 1.0, 2.0, 3, base=p, **kwargs)


def test_crowd_progress():
    m = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=1, people_per_group=10)
    r = Recorder()
    crowd.monte_carlo(m, draws=3, seed=2, duration_s=3.0, lead_s=1.0, progress=r)
    r.check(3)
