"""The coupled crowd-structure model through Python, against the CLI's --scenario output."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest

import saltus


def json_like(v):
    """What serde_json writes for `v`: NaN as null, tuples as lists."""
    if isinstance(v, float) and v != v:
        return None
    if isinstance(v, dict):
        return {k: json_like(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_like(x) for x in v]
    return v


@pytest.fixture(scope="module")
def grandstand(scenario_path):
    return saltus.Scenario.load(scenario_path)


def test_scenario_loads_describes_and_pickles(grandstand, cli, scenario_path):
    s = grandstand
    assert s.dimension == 6
    assert s.state_names == ["z1", "z1dot", "z2", "z2dot", "w", "wdot"]
    assert s.initial.dtype == np.float64 and s.initial.shape == (6,)
    q = pickle.loads(pickle.dumps(s))
    assert q.text == s.text and q.describe() == s.describe()
    assert s.to_dict()["input"]["structure_hz"] == 4.0
    name, value = s.model_parameter("structure_hz", 4.0)
    assert s.get(name) == value


def test_bad_scenario_is_a_value_error_with_the_cli_message(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text('rate_hz = 2.0\n[structure]\nnatural_hz = -4.0\ndamping_ratio = 0.02\n'
                   'modal_mass_kg = 1000.0\n[[groups]]\npeople = 1\nmass_kg = 80.0\n'
                   'natural_hz = 3.0\n')
    err = cli(["simulate", "--scenario", bad, "--json"], fail=True).strip()
    with pytest.raises(ValueError) as e:
        saltus.Scenario.load(bad)
    assert err == f"saltus: {e.value}"


def test_simulate_matches_cli(grandstand, cli, scenario_path):
    r = saltus.simulate(grandstand, periods=20, transient=200, samples_per_period=16)
    j = cli(["simulate", "--scenario", scenario_path, "--periods", 20, "--samples-per-period", 16,
             "--json"], json_out=True)
    # One report: the CLI's --json, key for key (the file's path as each was given it aside).
    assert {k: v for k, v in r["summary"].items() if k != "scenario"} == \
        {k: v for k, v in j.items() if k != "scenario"}
    assert len(r["poincare"]) == 20 and len(r["samples"]) == 320
    assert r["poincare"].to_numpy(grandstand.state_names).shape == (20, 6)
    assert r["samples"]["mode"].dtype == np.uint64
    # The samples' time in seconds is tau / omega of the scenario's reference person.
    omega = grandstand.to_dict()["si"]["omega"]  # rad/s
    assert np.allclose(r["samples"]["t_s"], r["samples"]["tau"] / omega, rtol=1e-15, atol=0)


def test_simulate_has_the_paper_models_keys(grandstand):
    """Issue #24: one result shape for both model kinds: the same keys, tables throughout."""
    a = saltus.simulate(saltus.Params(eta=1.8), periods=4, samples_per_period=4)
    b = saltus.simulate(grandstand, periods=4, samples_per_period=4)
    assert set(a) == set(b)
    for k in ["samples", "events", "periods", "poincare"]:
        assert isinstance(a[k], saltus.Table) and isinstance(b[k], saltus.Table), k
        assert a[k].columns[0] == b[k].columns[0], k
    # The paper's model's columns are the scenario's with the group index dropped.
    assert set(a["periods"].columns) - {"log_det"} <= {
        c.replace("group1_", "") for c in b["periods"].columns}
    assert b["periods"]["index"].tolist() == a["periods"]["index"].tolist()
    pd = pytest.importorskip("pandas")
    assert pd.DataFrame(b["samples"]).shape == (16, len(b["samples"].columns))
    # The summaries are one report: the same keys but for what one kind alone has.
    assert set(a["summary"]) - {"grazing_eta", "contact_ratio"} == \
        set(b["summary"]) - {"scenario", "title", "structure", "si"}


def test_a_scenario_run_has_its_jacobians_and_liouville(grandstand):
    """Issue #21, every feature to every model: a scenario of one mode has each kept period's
    Jacobian DP (so lambda1 and a chaotic label), and det DP is Liouville's exp(log_det), the
    trace of A integrated over the period's modes by the propagator: two computations."""
    r = saltus.simulate(grandstand, periods=30, transient=20, samples_per_period=0)
    jac = r["jacobians"]
    assert jac.shape == (30, 6, 6)
    det = np.linalg.det(jac)
    assert np.allclose(np.log(det), r["periods"]["log_det"], rtol=0, atol=1e-9)
    s = r["summary"]
    assert s["lambda1"] < 0 and s["regime"] in ("bobbing", "P1")
    # Each group's record, and the flat extremes over every group.
    assert len(s["groups"]) == 2
    assert s["f_min"] == min(g["f_min"] for g in s["groups"])
    assert s["z_max"] == max(g["z_max"] for g in s["groups"])


def test_orbit_matches_cli_and_log_det(grandstand, cli, scenario_path):
    o = saltus.orbit(grandstand, period=1)
    j = cli(["orbit", "--scenario", scenario_path, "--json"], json_out=True)
    assert o["x"].tolist() == j["x"] and j["state_names"] == grandstand.state_names
    assert [(m.real, m.imag) for m in o["multipliers"]] == [(m["re"], m["im"]) for m in j["multipliers"]]
    # One report for both models: the same keys (a scenario's file besides).
    assert set(o) - {"scenario"} == set(saltus.orbit(saltus.Params()))
    # The product of the multipliers is det DP; Liouville's closed form from the contact times.
    assert np.prod(o["multipliers"]).real == pytest.approx(np.exp(o["log_det"]), rel=1e-9)
    assert np.linalg.det(o["jacobian"]) == pytest.approx(np.exp(o["log_det"]), rel=1e-9)
    assert o["log_det"] == pytest.approx(o["log_det_expected"], rel=1e-12)
    # The CLI's report, value for value, with the sequence and each group's exact extremes.
    for k in ["sequence", "warnings", "period_s", "log_det", "log_det_expected", "iterations"]:
        assert o[k] == j[k], k
    for k in ["contact_time", "f_min", "z_max", "x_si", "residuals"]:
        assert o[k].tolist() == j[k], k
    assert len(o["f_min"]) == 2 and o["sequence"][0].count("/") == 1


def test_map_text_is_the_cli_csv(grandstand, cli, scenario_path, tmp_path):
    m = saltus.map(("jump_hz", 1.8, 2.2, 4), ("structure_damping", 0.01, 0.04, 3),
                          base=grandstand, transient=50, periods=20)
    args = ["map", "--scenario", scenario_path, "--x-axis", "jump_hz:1.8:2.2:4",
            "--y-axis", "structure_damping:0.01:0.04:3", "--transient", 50, "--periods", 20]
    text = cli(args)
    # The text is the header line that identifies the run, then the CSV the CLI prints (a plain
    # CSV, issue #24); the CLI's file keeps the same header line in its sidecar.
    header, csv = m["text"].split("\n", 1)
    assert csv == text
    cli([*args, "--out", tmp_path / "m.csv"])
    with open(tmp_path / "m.csv.json") as f:
        assert json.load(f)["saltus.map.header"] == header
    cells = m["cells"]
    assert len(cells) == 12 and m["x_param"] == "omega" and m["y_param"] == "zeta"
    rows = [line.split(",") for line in csv.strip().splitlines()]
    header, rows = rows[0], rows[1:]
    # One record: every column of the CLI's CSV is a column of the same name here, with the
    # same values (the CSV's text read back), and no other.
    assert cells.columns == header
    for j, name in enumerate(header):
        col = [r[j] for r in rows]
        got = cells[name].tolist()
        if isinstance(got[0], bool):
            assert got == [c == "true" for c in col], name
        else:
            assert got == [type(got[0])(c) for c in col], name
    assert "group2_contact_ratio" in header and "wddot_absmax" in header


def test_assess_matches_cli(repo, cli, tmp_path):
    path = repo / "examples" / "scenarios" / "concert_jumping.toml"
    s = saltus.Scenario.load(path)
    a = saltus.assess(s, duration_s=20.0, limits={"wddot_wb_rms1s_max_m_s2": 0.74})
    cli(["assess", path, "--duration-s", 20, "--limit", "wddot_wb_rms1s_max_m_s2=0.74", "--out",
         tmp_path / "a"])
    j = json.loads((tmp_path / "a" / "assessment.json").read_text())
    for k in ["vibration", "modes", "groups", "regime", "period", "lambda1", "checks",
              "admissible"]:
        assert json_like(a[k]) == j[k], k
    h = a["histories"]
    assert h["t_s"].dtype == np.float64 and h["t_s"].shape == h["wddot_wb_rms1s_m_s2"].shape
    # The running RMS never exceeds the peak, and its maximum is the reported one.
    v = a["vibration"]
    assert h["wddot_wb_rms1s_m_s2"].max() == pytest.approx(v["wddot_wb_rms1s_max_m_s2"], rel=1e-12)
    assert np.max(np.abs(h["wddot_m_s2"])) == v["wddot_absmax_m_s2"]
    # time_history.csv holds the same series under the same names, to the last bit (the crowd's
    # force in N, upward positive, as everywhere).
    th = np.genfromtxt(tmp_path / "a" / "time_history.csv", delimiter=",", names=True)
    assert list(th.dtype.names) == list(h.columns)
    for k in h.columns:
        assert np.array_equal(th[k], h[k]), k
    # The crowd stands on the structure: its mean force is downward (rule 5: negative).
    assert h["crowd_force_n"].mean() < 0
    assert v["wddot_rms1s_max_m_s2"] <= v["wddot_absmax_m_s2"]
    # An old limit key is the new one, with a DeprecationWarning: peak_force_bw = F is
    # f_min = -F.
    with pytest.warns(DeprecationWarning, match="f_min"):
        old = saltus.assess(s, duration_s=2.0, lead_s=1.0, limits={"peak_force_bw": 4.0})
    (c,) = [c for c in old["checks"] if c["key"] == "f_min"]
    assert c["limit"] == -4.0 and c["bound"] == "min" and c["observed"] < 0
    assert c["pass"] == (c["observed"] >= -4.0)
    with pytest.raises(TypeError):
        saltus.assess(saltus.Params())
    with pytest.raises(ValueError):
        saltus.assess(s, limits={"no_such_limit": 1.0})


def test_lyapunov_sum_rule(grandstand):
    e = saltus.lyapunov(grandstand, periods=200, transient=100)
    assert e["exponents_per_period"].shape == (6,)
    assert abs(e["sum_rule_error"]) < 1e-12
    # Liouville per unit tau: the exponents' sum against the mean trace from the contact ratios.
    assert e["exponents_per_tau"].sum() == pytest.approx(e["sum_rule_expected"], abs=1e-12)
    assert e["exponents_per_s"] == pytest.approx(e["exponents_per_period"] / e["period_s"],
                                                 rel=1e-15)
    assert set(e) - {"scenario"} == set(saltus.lyapunov(saltus.Params(), periods=10,
                                                        transient=0))


def test_lyapunov_matches_cli(grandstand, cli, scenario_path):
    e = saltus.lyapunov(grandstand, periods=50, transient=50)
    j = cli(["lyapunov", "--scenario", scenario_path, "--periods", 50, "--transient", 50,
             "--json"], json_out=True)
    for k in ["exponents_per_tau", "exponents_per_period", "exponents_per_s", "contact_ratio",
              "x_end"]:
        assert e[k].tolist() == j[k], k
    for k in ["sum_rule_error", "sum_rule_expected", "regime", "period_s", "lambda1_stderr"]:
        assert e[k] == j[k], k


def test_lyapunov_of_several_modes_matches_cli(repo, cli):
    """Several modes run on the crowd engine through the CLI's library function: the same
    exponents to the bit, all 2K + 2M of them, and the sum rule against the mean trace
    computed here by hand (tau in units of group 1's 3 Hz; the tier's CSV modes)."""
    path = repo / "examples" / "scenarios" / "two_mode_tier.toml"
    e = saltus.lyapunov(saltus.Scenario.load(path), periods=100, transient=50)
    j = cli(["lyapunov", "--scenario", path, "--periods", 100, "--transient", 50, "--json"],
            json_out=True)
    assert e["model"] == "crowd-modes-series" == j["model"]
    assert e["exponents_per_period"].shape == (8,)
    for k in ["exponents_per_tau", "exponents_per_period", "exponents_per_s", "contact_ratio",
              "x_end"]:
        assert e[k].tolist() == j[k], k
    for k in ["sum_rule_error", "sum_rule_expected", "regime", "period_s", "lambda1_stderr"]:
        assert e[k] == j[k], k
    c = e["contact_ratio"]
    flight = -2.0 * (0.015 * 3.2 / 3.0 + 0.02 * 5.1 / 3.0)
    front = -2.0 * 0.1 * 1.0 * (1.0 + 0.15 * 1.0 + 0.1 * 0.16)
    back = -2.0 * 0.4 * (5.0 / 3.0) * (1.0 + 0.1 * 0.36 + (8000.0 / 120000.0) * 0.81)
    assert e["exponents_per_tau"].sum() == pytest.approx(flight + front * c[0] + back * c[1],
                                                         abs=1e-10)


def test_sweep_matches_cli(grandstand, cli, scenario_path):
    s = saltus.sweep("jump_hz", 1.8, 2.2, 5, base=grandstand, transient=50, periods=4,
                     direction="both")
    j = cli(["sweep", "--scenario", scenario_path, "--param", "jump_hz", "--start", 1.8,
             "--stop", 2.2, "--steps", 5, "--transient", 50, "--periods", 4, "--direction", "both",
             "--json"], json_out=True)
    assert s["param"] == j["param"] == "omega" and s["si_param"] == j["si_param"] == "rate_hz"
    names = grandstand.state_names
    for side in ["up", "down"]:
        pts = [p for p in j["points"] if p["direction"] == side]
        d = s[side]
        assert d["omega"].tolist() == [p["value"] for p in pts]
        assert d["rate_hz"].tolist() == [p["si_value"] for p in pts]
        assert d["regime"].tolist() == [p["regime"] for p in pts]
        assert d["lambda1"].tolist() == [p["lambda1"] for p in pts]
        for i, n in enumerate(names):
            assert d[f"{n}_absmax"].tolist() == [p["x_absmax"][i] for p in pts], n
        # One report for both: the exact extremes of the groups and of the structure too.
        for k in ["f_min", "z_max", "w_absmax_mm", "wddot_absmax_m_s2"]:
            assert d[k].tolist() == [p[k] for p in pts], k
        assert d["group2_f_min"].tolist() == [p["groups"][1]["f_min"] for p in pts]
        assert d["transient_end"].tolist() == [p["transient_end"] for p in pts]
        # The crowd's extremes are its worst group's.
        assert (d["f_min"] == np.minimum(d["group1_f_min"], d["group2_f_min"])).all()
        assert (d["z_max"] == np.maximum(d["group1_z_max"], d["group2_z_max"])).all()
        pc = s["poincare"]
        mine = pc["direction"] == side
        assert pc.to_numpy(names)[mine].tolist() == [x for p in pts for x in p["poincare"]]


def test_continue_matches_cli(grandstand, cli, scenario_path):
    c = saltus.continuation("jump_hz", 1.8, 2.2, base=grandstand)
    j = cli(["continuation", "--scenario", scenario_path, "--param", "jump_hz", "--start", 1.8,
             "--stop", 2.2, "--json"], json_out=True)
    assert [b["kind"] for b in c["bifurcations"]] == [b["kind"] for b in j["bifurcations"]]
    assert [b["value"] for b in c["bifurcations"]] == [b["value"] for b in j["bifurcations"]]
    for b, bj in zip(c["bifurcations"], j["bifurcations"]):
        assert b["x"].tolist() == bj["x"]
        assert b["multipliers"].dtype == np.complex128
    fold = [b for b in c["bifurcations"] if b["kind"] == "fold"]
    # At a fold a multiplier is +1.
    for b in fold:
        assert np.min(np.abs(b["multipliers"] - 1)) < 1e-6
    pts = c["points"]
    first = pts["branch"] == 0
    assert pts.to_numpy(grandstand.state_names)[first].shape == (c["branches"][0]["points"], 6)
    # |multiplier| is the modulus of its parts.
    assert np.allclose(pts["multiplier1_abs"], np.hypot(pts["multiplier1_re"], pts["multiplier1_im"]),
                       rtol=1e-15, atol=0)
    assert set(c) == set(saltus.continuation("eta", 0.1, 0.5, base=saltus.Params()))
    # One report for both: the CLI's points, sequences, SI values and cascade, to the bit.
    jp = [q for b in j["branches"] for q in b["points"]]
    assert pts["sequence"].tolist() == [" ".join(q["sequence"]) for q in jp]
    assert pts[c["si_param"]].tolist() == [q["si_value"] for q in jp]
    assert pts.to_numpy(grandstand.state_names).tolist() == [q["x"] for q in jp]
    assert c["cascade"]["end"] == j["cascade"]["end"]
    assert c["cascade"]["doublings"].tolist() == j["cascade"]["doublings"]


def test_simulate_si_matches_cli(grandstand, cli, scenario_path, tmp_path):
    out = tmp_path / "si.csv"
    cli(["simulate", "--scenario", scenario_path, "--periods", 3, "--samples-per-period", 8, "--si",
         "--out", out])
    r = saltus.simulate(grandstand, periods=3, samples_per_period=8, si=True)
    csv = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    names = list(csv.dtype.names)
    # The CLI's SI columns (which replace the model's there) are the table's, bit for bit.
    for k in names:
        assert np.array_equal(r["samples"][k], csv[k]), k


def test_one_group_is_the_cli_one_group(cli):
    # The defaults are the CLI's (one flag given at its default value selects the one-group model).
    s = saltus.Scenario.one_group()
    j = cli(["simulate", "--people", 100, "--periods", 10, "--json"], json_out=True)
    r = saltus.simulate(s, periods=10)
    assert r["summary"] == j
    t = saltus.Scenario.one_group(people=150, structure_hz=4.5, rate_hz=2.25)
    j = cli(["orbit", "--people", 150, "--structure-hz", 4.5, "--rate-hz", 2.25, "--json"],
            json_out=True)
    o = saltus.orbit(t)
    assert o["x"].tolist() == j["x"] and j["state_names"] == t.state_names
    q = pickle.loads(pickle.dumps(t))
    assert q.text is None and q.name == "flags" and q.describe() == t.describe()
    with pytest.raises(ValueError):
        saltus.Scenario.one_group(structure_hz=-1.0)


def test_basins_match_cli(grandstand, cli, scenario_path):
    b = saltus.basins(grandstand, (-4, 0, 5), (-0.6, 0, 4), transient=60, periods=30,
                      slice=("z1", "w"))
    j = cli(["basins", "--scenario", scenario_path, "--slice", "z1,w", "--i-range", "-4:0:5",
             "--j-range=-0.6:0:4", "--transient", 60, "--periods", 30, "--json"], json_out=True)
    cells = b["cells"]
    assert len(cells) == 20 and cells.columns[:4] == ["i", "j", "z1", "w"]
    assert cells["attractor"].tolist() == j["ids"]
    assert b["slice"] == ("z1", "w")
    assert [a["regime"] for a in b["attractors"]] == [a["regime"] for a in j["attractors"]]
    assert [a["count"] for a in b["attractors"]] == [a["count"] for a in j["attractors"]]
    with pytest.raises(ValueError, match="unknown state component"):
        saltus.basins(grandstand, (-4, 0, 5), (-0.6, 0, 4), slice=("z1", "q"))


def test_a_unit_slip_is_a_python_warning(scenario_path):
    """Issue #23: a structural damping ratio of 2 (meant as 2 %) loads, with a UserWarning that
    names the key and the likely slip; a typical scenario loads without one."""
    text = open(scenario_path).read()
    slipped = text.replace("damping_ratio = 0.02", "damping_ratio = 2", 1)
    assert slipped != text
    with pytest.warns(UserWarning, match=r"structure\.damping_ratio = 2 .*0\.02"):
        saltus.Scenario.parse(slipped, "slip.toml")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        saltus.Scenario.parse(text, "typical.toml")


def test_a_complex_initial_state_is_refused(grandstand):
    """Issue #23: `initial=np.array([1+1j, 2])` lost its imaginary part; complex input is an
    error naming the argument, for both kinds of model."""
    for model, n in [(saltus.Params(eta=1.0), 2), (grandstand, len(grandstand.initial))]:
        x = np.zeros(n, dtype=complex)
        x[0] = 1 + 1j
        for bad in [x, list(x), [complex(1, 1)] + [0.0] * (n - 1)]:
            with pytest.raises(Exception, match="initial must be real numbers"):
                saltus.simulate(model, periods=2, transient=0, initial=bad)


def test_assess_of_several_modes_matches_cli(repo, cli, tmp_path):
    """Several modes: the same library function as the CLI's, so the same DLFs, drop-out and
    checks as assessment.json, and the same time histories as time_history.csv to the bit;
    each point's acceleration is sum_j psi_j w_j'' of the modes' columns."""
    path = repo / "examples" / "scenarios" / "two_mode_tier.toml"
    a = saltus.assess(saltus.Scenario.load(path), duration_s=6.0, lead_s=2.0)
    cli(["assess", path, "--duration-s", 6, "--lead-s", 2, "--out", tmp_path / "m"])
    j = json.loads((tmp_path / "m" / "assessment.json").read_text())
    for k in ["modes", "points", "groups", "regime", "period", "checks", "pass", "admissible"]:
        assert json_like(a[k]) == j[k], k
    jumpers = a["groups"][0]
    assert len(jumpers["dlfs"]) == 3 and len(jumpers["rigid_dlfs"]) == 3
    assert jumpers["f_mean"] == pytest.approx(-1.0, abs=1e-9)
    # The checks once: a point's vibration checks name it, structure_hz and f_min do not.
    once = [c["key"] for c in a["checks"] if "point" not in c]
    assert sorted(once) == ["f_min", "structure_hz"]
    assert "Verdict" in a["report"] and "does not report DLFs" not in a["report"]
    h = a["histories"]
    th = np.genfromtxt(tmp_path / "m" / "time_history.csv", delimiter=",", names=True)
    assert list(th.dtype.names) == list(h.columns)
    for k in h.columns:
        assert np.array_equal(th[k], h[k]), k
    assert h.units["acc1_m_s2"] == "m/s^2" and h.units["w1_dyn_mm"] == "mm"
    m = len(a["modes"]["empty"])
    for i, p in enumerate(a["points"], start=1):
        total = sum(p["mode_shape"][j] * h[f"w{j + 1}ddot_m_s2"] for j in range(m))
        scale = np.max(np.abs(h[f"acc{i}_m_s2"]))
        assert np.max(np.abs(h[f"acc{i}_m_s2"] - total)) <= 1e-12 * scale, p["name"]


def test_analyses_of_several_modes_match_cli(repo, cli):
    """Several modes: orbit, sweep (by a mode's SI frequency), map and basins run on the crowd
    engine through the CLI's library functions: the same numbers to the bit; the orbit's
    det DP is Liouville's closed form and its point the attractor the basins reach."""
    path = repo / "examples" / "scenarios" / "two_mode_crosscheck.toml"
    s = saltus.Scenario.load(path)
    assert "modes[2].beta" in s.param_names and s.get("modes[2].beta") == 3.6
    o = saltus.orbit(s, period=1)
    j = cli(["orbit", "--scenario", path, "--json"], json_out=True)
    assert o["model"] == j["model"] == "crowd-modes-series"
    assert o["x"].tolist() == j["x"] and o["stable"] and o["minimal_period"] == 1
    assert np.linalg.det(o["jacobian"]) == pytest.approx(np.exp(o["log_det_expected"]), rel=1e-9)
    sw = saltus.sweep("modes[1].natural_hz", 6.6, 7.2, 3, base=s, transient=100, periods=8)
    js = cli(["sweep", "--scenario", path, "--param", "modes[1].natural_hz", "--start", 6.6,
              "--stop", 7.2, "--steps", 3, "--transient", 100, "--periods", 8, "--json"],
             json_out=True)
    assert sw["param"] == js["param"] == "modes[1].beta"
    assert sw["up"]["regime"].tolist() == [p["regime"] for p in js["points"]]
    assert sw["up"]["lambda1"].tolist() == [p["lambda1"] for p in js["points"]]
    b = saltus.basins(s, slice=("w1", "w2"), i_range=(-0.1, 0.1, 2), j_range=(-0.1, 0.1, 2))
    (a,) = b["attractors"]
    assert a["regime"] == "P1"
    assert np.asarray(a["mean"]) == pytest.approx(o["x"], rel=1e-9, abs=1e-11)


def test_an_unsolvable_one_mode_scenario_is_analysed_on_the_crowd_engine(cli, tmp_path):
    """The one-mode engine cannot solve an undamped mode shaken at its own frequency: orbit,
    lyapunov and assess warn and run on the crowd engine, as the CLI does; the orbit's det DP
    is Liouville's, the assessment the CLI's."""
    text = ("rate_hz = 4.0\n[structure]\nnatural_hz = 4.0\ndamping_ratio = 0.0\n"
            "modal_mass_kg = 40000.0\n[[structure.shaker]]\nn = 1\namplitude_n = 2000.0\n"
            "[[groups]]\npeople = 50\nnatural_hz = 3.0\ndamping_ratio = 0.1\n"
            "[[groups.actuator]]\nn = 1\namplitude_bw = 0.5\n")
    with pytest.warns(UserWarning):
        s = saltus.Scenario.parse(text, "undamped.toml")
    with pytest.warns(UserWarning, match="analysed on the crowd engine"):
        o = saltus.orbit(s, period=1)
    assert o["model"] == "crowd-modes-series"
    assert o["log_det"] == pytest.approx(o["log_det_expected"], abs=1e-10)
    with pytest.warns(UserWarning, match="analysed on the crowd engine"):
        e = saltus.lyapunov(s, periods=20)
    assert e["model"] == "crowd-modes-series"
    # Jumping (1.5 body weights), the crowd leaves the floor and the bare undamped mode, shaken
    # at its frequency, is a contact set of the assessment's run too.
    text = text.replace("amplitude_bw = 0.5", "amplitude_bw = 1.5")
    with pytest.warns(UserWarning):
        s = saltus.Scenario.parse(text, "undamped.toml")
    with pytest.warns(UserWarning, match="assessed on the crowd engine"):
        a = saltus.assess(s, duration_s=2.0, lead_s=1.0)
    path = tmp_path / "undamped.toml"
    path.write_text(text)
    ref = cli(["assess", path, "--duration-s", 2, "--lead-s", 1, "--json"], json_out=True)
    assert [p["name"] for p in a["points"]] == [p["name"] for p in ref["points"]]
    assert [p["vibration"] for p in a["points"]] == [p["vibration"] for p in ref["points"]]
    assert a["regime"] == ref["regime"]
    # Its sweep over the rate: the whole sweep on the crowd engine, with the warning, and at
    # the file's rate the assessment above.
    with pytest.warns(UserWarning, match="assessed on the crowd engine"):
        sw = saltus.assess_sweep(s, "rate_hz", [3.9, 4.0], duration_s=2.0, lead_s=1.0)
    assert sw["point_names"] == [p["name"] for p in a["points"]]
    assert sw["points"]["acc1_wb_rms1s_max_m_s2"].tolist()[1] == a["points"][0]["vibration"]["wddot_wb_rms1s_max_m_s2"]
    assert issubclass(saltus.UnsolvableModeError, saltus.SaltusError)
