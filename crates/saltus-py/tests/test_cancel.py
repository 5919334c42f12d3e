"""Ctrl-C stops every computing call promptly with ``KeyboardInterrupt`` (issue #23).

On main, a call without a progress tick (simulate, orbit, lyapunov, continuation, assess)
could not stop and raised a ``PanicException`` when it was the first numpy-returning call of
the process, and ``crowd.monte_carlo`` took 40.7 s of a 65 s run to stop. Each case below is a
call that would run for minutes, in a fresh process that sends itself SIGINT after 1 s (the
issue's reproducer); the child reports what it caught and how long after the signal.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
import textwrap
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
CONCERT = REPO / "examples" / "scenarios" / "concert.toml"
TIER = REPO / "examples" / "scenarios" / "two_mode_tier.toml"

CHILD = """
import os, signal, threading, time
import saltus
import saltus.crowd as crowd
fired = []
def fire():
    fired.append(time.monotonic())
    os.kill(os.getpid(), signal.SIGINT)
timer = threading.Timer(1.0, fire)
timer.start()
try:
    {call}
except BaseException as e:
    timer.cancel()
    after = "%.3f" % (time.monotonic() - fired[0]) if fired else "early"
    print(type(e).__name__, after, " ".join(str(e).split()))
else:
    timer.cancel()
    print("finished")
"""

CASES = {
    # The reproducer, as it was filed.
    "reproducer": "saltus.simulate(saltus.Params(eta=1.8), periods=2000000, "
    "samples_per_period=0, transient=0)",
    "simulate": "saltus.simulate(saltus.Params(eta=1.8), periods=1, samples_per_period=0, "
    "transient=10**9)",
    "simulate_scenario": f"saltus.simulate(saltus.Scenario.load({str(CONCERT)!r}), periods=1, "
    "samples_per_period=0, transient=10**9)",
    "simulate_modes": f"saltus.simulate(saltus.Scenario.load({str(TIER)!r}), periods=1, "
    "samples_per_period=0, transient=10**9)",
    "orbit": "saltus.orbit(saltus.Params(eta=1.8), 10**9, guess=[-1.0, 0.0])",
    "orbit_start": "saltus.orbit(saltus.Params(eta=1.8), 5 * 10**6)",
    "lyapunov": "saltus.lyapunov(saltus.Params(eta=1.8), transient=10**9, periods=10)",
    "continuation": "saltus.continuation('eta', 0.1, 2.1, base=saltus.Params(), "
    "period=65536, switch_depth=0, guess=[-1.0, 0.0])",
    "assess": f"saltus.assess(saltus.Scenario.load({str(CONCERT)!r}), duration_s=15000.0)",
    "assess_modes": f"saltus.assess(saltus.Scenario.load({str(TIER)!r}), duration_s=3000.0)",
    "assess_sweep": f"saltus.assess_sweep(saltus.Scenario.load({str(CONCERT)!r}), 'jump_hz', "
    "[1.8, 1.9, 2.0, 2.1], duration_s=15000.0)",
    "monte_carlo": "crowd.monte_carlo(crowd.CrowdModel(structure_hz=4.0, "
    "structure_damping=0.02, modal_mass_kg=40000.0, groups=2, people_per_group=20), "
    "draws=64, duration_s=600.0, lead_s=2.0)",
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_ctrl_c_stops_the_call_with_keyboard_interrupt(name):
    code = textwrap.dedent(CHILD).format(call=CASES[name])
    t0 = time.monotonic()
    p = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    wall = time.monotonic() - t0
    assert p.returncode == 0, p.stderr
    out = p.stdout.split()
    assert out and out[0] == "KeyboardInterrupt", (p.stdout, p.stderr)
    # Stopped within a second of the signal (the watcher polls every 100 ms; the analyses check
    # every forcing period, Newton or continuation step, value or draw), in a process that
    # would otherwise run for minutes.
    assert float(out[1]) < 1.0, p.stdout
    assert wall < 10.0, wall
