"""The paper's model through Python: numbers against the CLI's JSON for the same inputs, the
closed forms and invariants, dtypes and shapes."""

from __future__ import annotations

import math
import pickle
import threading
import time

import numpy as np
import pytest

import saltus


def test_params_validate_like_the_cli(cli):
    for args, kwargs in [
        (["--gamma", "-0.1"], dict(gamma=-0.1)),
        (["--omega", "0"], dict(omega=0.0)),
        (["--omega", "NaN"], dict(omega=math.nan)),
    ]:
        err = cli(["simulate", "--eta", "1.0", *args], fail=True).strip().splitlines()
        with pytest.raises(ValueError) as e:
            saltus.Params(**kwargs)
        assert isinstance(e.value, saltus.ParameterError)
        assert isinstance(e.value, saltus.SaltusError)
        assert err == [f"saltus: {e.value}"]


def test_params_pickle_and_with():
    p = saltus.Params(0.1, 0.9, 1.5)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and repr(q) == "Params(gamma=0.1, omega=0.9, eta=1.5)"
    assert p.with_("eta", 2.0).eta == 2.0 and p.with_("eta", 2.0).omega == 0.9
    assert p.period == 2 * math.pi / 0.9
    with pytest.raises(ValueError):
        p.with_("beta", 1.0)


def test_grazing_closed_form_and_cli(cli):
    # docs/model.md: eta_g = sqrt((1 - W^2)^2 + (2 g W)^2) / (W^2 sqrt(1 + 4 g^2 W^2)).
    for omega, gamma in [(0.9, 0.1), (0.5, 0.0), (1.3, 0.25), (2.0, 0.05)]:
        expected = math.sqrt((1 - omega**2) ** 2 + (2 * gamma * omega) ** 2) / (
            omega**2 * math.sqrt(1 + 4 * gamma**2 * omega**2)
        )
        got = saltus.grazing_eta(omega, gamma)
        assert got == pytest.approx(expected, rel=1e-14)
        j = cli(["grazing-eta", "--omega", omega, "--gamma", gamma, "--json"], json_out=True)
        assert j["grazing_eta"] == got
    # Just below eta_g the person never leaves the floor; just above, they do.
    eta_g = saltus.grazing_eta(0.9, 0.1)
    below = saltus.simulate(saltus.Params(0.1, 0.9, eta_g * 0.999), periods=20, transient=400)
    above = saltus.simulate(saltus.Params(0.1, 0.9, eta_g * 1.02), periods=20, transient=400)
    assert below["summary"]["events_per_period"] == 0.0
    assert above["summary"]["events_per_period"] > 0.0


def test_simulate_matches_cli_json_and_csv(cli, tmp_path):
    p = saltus.Params(0.1, 0.9, 1.8)
    run = saltus.simulate(p, periods=40, transient=100, samples_per_period=32)
    out = tmp_path / "run.csv"
    ev = tmp_path / "events.csv"
    j = cli(
        ["simulate", "--eta", 1.8, "--periods", 40, "--transient", 100, "--samples-per-period", 32,
         "--out", out, "--events", ev, "--json"],
        json_out=True,
    )
    s = run["summary"]
    for k in ["period", "regime", "events_per_period", "f_min", "f_max", "z_min", "z_max",
              "contact_ratio", "admissible", "f_ok", "z_ok", "f_limit", "z_limit",
              "grazing_eta"]:
        assert s[k] == j[k], k
    assert "jump_height" not in s and "flight_fraction" not in s
    assert run["poincare"].to_numpy(["z", "zdot"]).tolist() == j["poincare"]
    # The dense samples are the CSV's numbers, to the last bit.
    csv = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    for k in ["tau", "cycles", "z", "zdot", "u0", "u1", "f"]:
        assert np.array_equal(run["samples"][k], csv[k]), k
    assert np.array_equal(run["samples"]["mode"], csv["mode"])
    evc = np.genfromtxt(ev, delimiter=",", names=True, dtype=None, encoding="utf-8")
    for k in ["tau", "cycles", "group", "z", "zdot", "kind"]:
        assert np.array_equal(run["events"][k], evc[k]), k


def test_simulate_dtypes_and_shapes():
    run = saltus.simulate(saltus.Params(0.1, 0.9, 1.0), periods=10, samples_per_period=16)
    assert isinstance(run["poincare"], saltus.Table) and len(run["poincare"]) == 10
    assert run["poincare"].to_numpy(run["state_names"]).shape == (10, 2)
    for k in ["tau", "z", "zdot", "f"]:
        a = run["samples"][k]
        assert a.dtype == np.float64 and a.shape == (160,)
    assert run["samples"]["mode"].dtype == np.uint64
    assert run["jacobians"].shape == (10, 2, 2)
    assert run["periods"]["take_offs"].dtype == np.uint64
    # The run's forcing period T = 2 pi / Omega in tau; the summary's `period` is the Poincare
    # points' periodicity (P1 here).
    assert run["forcing_period"] == pytest.approx(2 * math.pi / 0.9, rel=1e-15)
    assert run["summary"]["period"] == 1 and "period" not in run
    n = len(run["events"])
    assert run["events"]["z"].shape == (n,) and run["events"]["kind"].shape == (n,)
    assert set(run["events"]["kind"]) <= {"take-off", "touch-down"}
    assert set(run["events"]["group"]) == {1}


def test_period_jacobian_det_is_exp_minus_2_gamma_contact():
    gamma = 0.15
    run = saltus.simulate(saltus.Params(gamma, 0.9, 2.2), periods=30, transient=50)
    per = run["periods"]
    det = np.linalg.det(run["jacobians"])
    assert np.allclose(det, np.exp(-2 * gamma * per["contact_time"]), rtol=1e-10, atol=0)
    assert np.allclose(per["log_det"], -2 * gamma * per["contact_time"], rtol=0, atol=1e-10)


def test_orbit_matches_cli_and_invariants(cli):
    p = saltus.Params(0.1, 0.9, 1.0)
    o = saltus.orbit(p, period=1)
    j = cli(["orbit", "--eta", 1.0, "--json"], json_out=True)
    assert o["x"].tolist() == j["x"] and j["state_names"] == ["z", "zdot"]
    assert o["multipliers"].dtype == np.complex128
    assert [[m.real, m.imag] for m in o["multipliers"]] == [[m["re"], m["im"]]
                                                             for m in j["multipliers"]]
    assert o["log_det"] == j["log_det"] and o["log_det_expected"] == j["log_det_expected"]
    assert o["spectral_radius"] == j["spectral_radius"] and o["z_max"] == j["z_max"]
    assert o["contact_time"] == j["contact_time"] and o["stable"] == j["stable"]
    assert o["sequence"] == j["sequence"] == ["CFC"] and o["residuals"].tolist() == j["residuals"]
    assert o["model"] == j["model"] == "jumper-floor" and o["period_s"] is None
    # det DP = exp(-2 gamma t_contact), and the multipliers are DP's eigenvalues.
    assert abs(math.exp(o["log_det"]) - math.exp(-2 * 0.1 * o["contact_time"])) < 1e-13
    assert o["log_det_expected"] == -2 * 0.1 * o["contact_time"]
    assert np.linalg.det(o["jacobian"]) == pytest.approx(math.exp(o["log_det_expected"]), rel=1e-12)
    assert o["spectral_radius"] == max(abs(o["multipliers"]))
    ev = np.sort_complex(np.linalg.eigvals(o["jacobian"]))
    assert np.allclose(ev, np.sort_complex(o["multipliers"]), rtol=0, atol=1e-13)
    # A fixed point of P: one simulated period from it returns to it.
    run = saltus.simulate(p, periods=1, transient=0, samples_per_period=0, initial=list(o["x"]))
    assert np.allclose(run["poincare"].to_numpy(["z", "zdot"])[0], o["x"], rtol=0, atol=1e-10)


def test_orbit_jacobian_by_finite_differences():
    p = saltus.Params(0.1, 0.9, 1.8)
    o = saltus.orbit(p, period=2)
    x = o["x"]

    def P2(x0):
        r = saltus.simulate(p, periods=2, transient=0, samples_per_period=0, initial=list(x0))
        return r["poincare"].to_numpy(["z", "zdot"])[1]

    h = 1e-6
    fd = np.column_stack([(P2(x + h * e) - P2(x - h * e)) / (2 * h) for e in np.eye(2)])
    assert np.allclose(fd, o["jacobian"], rtol=0, atol=1e-6)


def test_sweep_matches_cli(cli):
    base = saltus.Params(0.1, 0.9, 1.0)
    s = saltus.sweep("eta", 0.5, 2.5, 21, base=base, periods=8, direction="both")
    j = cli(["sweep", "--param", "eta", "--start", 0.5, "--stop", 2.5, "--steps", 21, "--periods", 8,
             "--direction", "both", "--json"], json_out=True)
    for side in ["up", "down"]:
        pts = [q for q in j["points"] if q["direction"] == side]
        d = s[side]
        assert d["eta"].tolist() == [q["value"] for q in pts]
        assert d["regime"].tolist() == [q["regime"] for q in pts]
        assert d["f_min"].tolist() == [q["f_min"] for q in pts]
        assert d["transient_end"].tolist() == [q["transient_end"] for q in pts]
        flat = [xy for q in pts for xy in q["poincare"]]
        pc = s["poincare"]
        mine = pc["direction"] == side
        assert pc.to_numpy(["z", "zdot"])[mine].tolist() == flat
        assert pc["value_index"].dtype == np.uint64
        assert pc["eta"][mine].tolist() == [q["value"] for q in pts for _ in q["poincare"]]
    # The tables drop into pandas as they are.
    pd = pytest.importorskip("pandas")
    assert pd.DataFrame(s["up"]).shape == (21, len(s["up"].columns))


def test_continue_matches_cli(cli):
    base = saltus.Params(0.1, 0.9, 1.0)
    c = saltus.continuation("eta", 0.1, 2.1, base=base)
    j = cli(["continuation", "--param", "eta", "--start", 0.1, "--stop", 2.1, "--json"], json_out=True)
    assert [b["value"] for b in c["bifurcations"]] == [b["value"] for b in j["bifurcations"]]
    assert [b["kind"] for b in c["bifurcations"]] == [b["kind"] for b in j["bifurcations"]]
    assert c["cascade"]["doublings"].tolist() == j["cascade"]["doublings"]
    assert len(c["branches"]) == len(j["branches"])
    pts = c["points"]
    first = pts["branch"] == 0
    assert pts.to_numpy(["z", "zdot"])[first][-1].tolist() == j["branches"][0]["points"][-1]["x"]
    assert [b["points"] for b in c["branches"]] == [len(b["points"]) for b in j["branches"]]
    # A period doubling has a multiplier at -1.
    pd = [b for b in c["bifurcations"] if b["kind"] == "period-doubling"]
    assert pd
    for b in pd:
        assert b["multipliers"].dtype == np.complex128
        assert np.min(np.abs(b["multipliers"] + 1)) < 1e-6
    # The table's multipliers are the branch points' of the JSON.
    m = [q["multipliers"] for q in j["branches"][0]["points"]]
    assert pts["multiplier1_re"][first].tolist() == [q[0]["re"] for q in m]
    assert pts["multiplier2_im"][first].tolist() == [q[1]["im"] for q in m]
    assert [(b["end"], b["end_value"]) for b in c["branches"]] == \
        [(b["end"], b.get("end_value")) for b in j["branches"]]
    cc, cj = c["cascade"], j["cascade"]
    assert (cc["end"], cc["end_value"], cc["period"], cc["branch_end"]) == \
        (cj["end"], cj["end_value"], cj["period"], cj["branch_end"])


def test_lyapunov_matches_cli_and_sum_rule(cli):
    p = saltus.Params(0.1, 0.9, 2.2)
    e = saltus.lyapunov(p, periods=2000, transient=500)
    j = cli(["lyapunov", "--eta", 2.2, "--periods", 2000, "--transient", 500, "--json"],
            json_out=True)
    assert e["exponents_per_tau"].tolist() == j["exponents_per_tau"]
    assert e["x_end"].tolist() == j["x_end"] and e["contact_ratio"].tolist() == j["contact_ratio"]
    assert e["regime"] == j["regime"] == "chaotic"
    # lambda1 + lambda2 = -2 gamma (fraction of time in contact), per unit time.
    assert e["exponents_per_tau"].sum() == pytest.approx(-2 * 0.1 * e["contact_ratio"][0], abs=1e-12)
    assert e["sum_rule_expected"] == -2 * 0.1 * e["contact_ratio"][0] == j["sum_rule_expected"]
    assert e["sum_rule_error"] == j["sum_rule_error"] and e["model"] == j["model"]


def test_regime_map_text_is_the_cli_csv_and_shards_merge(cli):
    base = saltus.Params(0.1, 0.9, 1.0)
    x, y = ("omega", 0.6, 1.4, 9), ("eta", 0.0, 3.0, 7)
    m = saltus.map(x, y, base=base, transient=100, periods=40)
    text = cli(["map", "--x-axis", "omega:0.6:1.4:9", "--y-axis", "eta:0:3:7", "--transient", 100,
                "--periods", 40])
    # The text is the header line, then the CSV the CLI prints (a plain CSV, issue #24).
    header, csv = m["text"].split("\n", 1)
    assert header.startswith("# saltus map ") and csv == text
    text = m["text"]
    cells = m["cells"]
    assert len(cells) == 63 and cells["code"].dtype == np.uint64
    assert cells["lambda1"].dtype == np.float64 and cells["admissible"].dtype == np.bool_
    # Every column of the table is the CLI's CSV column (x, y named by the parameters).
    rows = [line.split(",") for line in csv.strip().splitlines()]
    header, rows = rows[0], rows[1:]
    for name, mine in [("ix", "ix"), ("iy", "iy"), ("omega", "omega"), ("eta", "eta"),
                       ("regime", "regime"), ("code", "code"), ("lambda1", "lambda1"),
                       ("f_min", "f_min"), ("z_max", "z_max"), ("admissible", "admissible")]:
        got = [str(v).lower() if isinstance(v, (bool, np.bool_)) else v for v in cells[mine].tolist()]
        col = [r[header.index(name)] for r in rows]
        kind = type(got[0])
        assert got == [kind(c) if kind is not str else c for c in col], name
    shards = [saltus.map(x, y, base=base, transient=100, periods=40, shard=(k, 3))["text"]
              for k in (1, 2, 3)]
    assert saltus.merge(shards) == text
    with pytest.raises(saltus.SaltusError) as e:
        saltus.merge(shards[:2])
    assert not isinstance(e.value, ValueError)


def test_basins_match_cli(cli):
    p = saltus.Params(0.1, 0.9, 2.41)
    b = saltus.basins(p, (-6, 6, 7), (-6, 6, 5))
    j = cli(["basins", "--eta", 2.41, "--i-range", "-6:6:7", "--j-range", "-6:6:5", "--json"],
            json_out=True)
    cells = b["cells"]
    assert len(cells) == 35
    assert cells["attractor"].tolist() == j["ids"]
    assert [a["regime"] for a in b["attractors"]] == [a["regime"] for a in j["attractors"]]
    assert [a["bounds"].tolist() for a in b["attractors"]] == [a["bounds"] for a in j["attractors"]]
    assert cells["z"][:7].tolist() == [-6, -4, -2, 0, 2, 4, 6]
    assert cells["zdot"][::7].tolist() == [-6, -3, 0, 3, 6]
    assert cells["regime"].tolist() == [j["attractors"][i - 1]["regime"] for i in j["ids"]]
    assert [a["attractor"] for a in j["attractors"]] == list(range(1, len(j["attractors"]) + 1))
    # The scenario's form for the paper's model too: the slice, its ranges, a [min, max] pair
    # per component.
    assert b["slice"] == ("z", "zdot") and j["slice"] == ["z", "zdot"]
    assert tuple(b["i_range"]) == (-6, 6, 7) and j["j_range"] == [-6.0, 6.0, 5]
    assert all(a["bounds"].shape == (2, 2) for a in b["attractors"])
    assert cells.columns == ["i", "j", "z", "zdot", "attractor", "regime", "run_regime", "period"]


def test_old_argument_names_of_map_and_basins_warn_and_do_the_same(cli):
    p = saltus.Params(0.1, 0.9, 2.41)
    new = saltus.basins(p, i_range=(-6, 6, 3), j_range=(-6, 6, 2), transient=50, periods=20)
    with pytest.warns(DeprecationWarning, match="z is deprecated, use i_range"):
        old = saltus.basins(p, z=(-6, 6, 3), zdot=(-6, 6, 2), transient=50, keep=20)
    assert old["cells"]["attractor"].tolist() == new["cells"]["attractor"].tolist()
    with pytest.raises(Exception, match="not both"):
        saltus.basins(p, (-6, 6, 3), (-6, 6, 2), periods=20, keep=20)
    with pytest.raises(Exception, match="the paper's model's grid varies z"):
        saltus.basins(p, (-6, 6, 3), (-6, 6, 2), slice=("zdot", "z"))
    x, y = ("omega", 0.6, 1.4, 3), ("eta", 0, 3, 2)
    m = saltus.map(x_axis=x, y_axis=y, base=saltus.Params(), transient=20, periods=10)
    with pytest.warns(DeprecationWarning, match="keep is deprecated, use periods"):
        o = saltus.map(x=x, y=y, base=saltus.Params(), transient=20, keep=10)
    assert o["text"] == m["text"]
    s = saltus.sweep("eta", 1.0, 2.0, 3, base=saltus.Params(), transient=20, periods=10)
    with pytest.warns(DeprecationWarning, match="keep is deprecated, use periods"):
        k = saltus.sweep("eta", 1.0, 2.0, 3, base=saltus.Params(), transient=20, keep=10)
    assert k["up"]["regime"].tolist() == s["up"]["regime"].tolist()
    assert k["poincare"]["z"].tolist() == s["poincare"]["z"].tolist()
    assert len(s["poincare"]["z"]) == 3 * 10
    with pytest.raises(Exception, match="not both"):
        saltus.sweep("eta", 1.0, 2.0, 3, base=saltus.Params(), periods=10, keep=10)


def test_calibrate_matches_cli(cli):
    c = saltus.calibrate(2.0, contact_ratio=1 / 3)
    j = cli(["calibrate", "--rate-hz", 2, "--contact-ratio", repr(1 / 3), "--json"], json_out=True)
    for k in ["actuator_bw", "achieved", "contact_ratio", "jump_height_mm", "flight_time_s",
              "f_min", "f_mean", "person_damping"]:
        assert c[k] == j[k], k
    assert c["dlfs"].tolist() == j["dlfs"]
    # Forces are signed as everywhere (compression negative): the mean is one body weight down.
    assert c["f_mean"] == pytest.approx(-1.0, abs=1e-9) and c["f_min"] < -1.0
    with pytest.raises(ValueError, match="exactly one target"):
        saltus.calibrate(2.0)


def test_errors_are_the_cli_messages(cli):
    err = cli(["sweep", "--param", "eta", "--start", 2, "--stop", 1, "--steps", 5], fail=True)
    with pytest.raises(ValueError) as e:
        saltus.sweep("eta", 2.0, 1.0, 5, base=saltus.Params())
    assert err.strip() == f"saltus: {e.value}"
    with pytest.raises(TypeError):
        saltus.simulate("not a model")
    with pytest.raises(ValueError):
        saltus.simulate(saltus.Params(), initial=[1.0, 2.0, 3.0])


def test_long_computations_release_the_gil():
    # While a map runs in another thread, this thread keeps running Python: it could not if the
    # call held the GIL.
    done = threading.Event()
    result = {}

    def work():
        result["m"] = saltus.map(("omega", 0.6, 1.4, 30), ("eta", 0, 3, 30),
                                        base=saltus.Params(), transient=200, periods=100)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    t.start()
    start = time.perf_counter()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    assert elapsed > 0.05, "the map was too quick to tell"
    assert ticks > 10


def test_simulate_si_matches_cli(cli, tmp_path):
    out = tmp_path / "si.csv"
    j = cli(["simulate", "--eta", 1.0, "--periods", 3, "--samples-per-period", 8, "--si",
             "--person-hz", 2.5, "--mass-kg", 70, "--out", out, "--json"], json_out=True)
    r = saltus.simulate(saltus.Params(0.1, 0.9, 1.0), periods=3, samples_per_period=8, si=True,
                        person_hz=2.5, mass_kg=70.0)
    csv = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    sm = r["samples"]
    # The CLI's SI columns are these, to the last bit, under the same names.
    for k in ["t_s", "z_mm", "zdot_m_s", "u0_mm", "u1_mm", "f_n"]:
        assert np.array_equal(sm[k], csv[k]), k
    assert r["summary"]["si"] == j["si"]
    # Units by hand: t = tau / (2 pi f), y_s = g / (2 pi f)^2, force in body weights times m g.
    w = 2 * math.pi * 2.5
    assert np.allclose(sm["t_s"], sm["tau"] / w, rtol=1e-15, atol=0)
    assert np.allclose(sm["z_mm"], 1e3 * sm["z"] * 9.80665 / w**2, rtol=1e-15, atol=0)
    assert np.allclose(sm["zdot_m_s"], sm["zdot"] * 9.80665 / w, rtol=1e-15, atol=0)
    assert np.allclose(sm["f_n"], sm["f"] * 70 * 9.80665, rtol=1e-15, atol=0)
    assert sm.units["z_mm"] == "mm" and sm.units["f_n"] == "N" and sm.units["z"] == "y_s"


def test_ctrl_c_stops_a_long_map():
    # A map of some 20 s, interrupted after 0.3 s as Ctrl-C would (the signal's flag set for
    # the main thread): KeyboardInterrupt within about a cell's time, and the next call works.
    # Python's own SIGINT handler, as in a terminal or notebook (a process started in the
    # background by a non-interactive shell inherits SIGINT ignored, and then has none).
    import _thread
    import signal

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.3, _thread.interrupt_main)
        start = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            saltus.map(("omega", 0.5, 1.5, 300), ("eta", 0, 3, 300),
                              base=saltus.Params(), transient=200, periods=100)
        elapsed = time.perf_counter() - start
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert elapsed < 2.0
    m = saltus.map(("omega", 0.6, 1.4, 5), ("eta", 0, 3, 4), base=saltus.Params())
    assert len(m["cells"]) == 20


def test_ctrl_c_in_a_first_call_is_a_keyboard_interrupt():
    """Issue #23: a Ctrl-C during the process's first numpy-returning call (one without a
    progress tick) raised PanicException, 7 of 7 tries; it must be KeyboardInterrupt."""
    import subprocess
    import sys

    code = (
        "import saltus,os,signal,threading\n"
        "threading.Timer(0.2,lambda:os.kill(os.getpid(),signal.SIGINT)).start()\n"
        "saltus.simulate(saltus.Params(eta=1.8),periods=1000000,samples_per_period=0,transient=0)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode != 0
    assert "KeyboardInterrupt" in p.stderr, p.stderr
    assert "PanicException" not in p.stderr, p.stderr
