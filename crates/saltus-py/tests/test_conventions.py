"""Issue #24: one vocabulary. docs/conventions.md's table of names (the ```text block after
"The table of names": one row per name, ``name | unit | meaning``) is the rule; this test reads
it and checks

* every column of every table the Python package returns, for both kinds of model: its name is
  one of the table's and its unit (``Table.units``) the one the table gives it;
* every column name of the CSV files the CLI writes: one of the table's, or one of the known
  exceptions listed below (names the CLI has not moved to yet; the rule's name beside each);
* that the CLI and Python name the same quantity alike: every column of a CLI CSV that follows
  the rule is a column of the Python table of the same result.
"""

from __future__ import annotations

import csv
import functools
import pickle
import re

import numpy as np
import pytest

import saltus
import saltus.crowd as crowd

from conftest import REPO

DOC = REPO / "docs" / "conventions.md"
GRANDSTAND = REPO / "examples" / "scenarios" / "grandstand.toml"
CONCERT = REPO / "examples" / "scenarios" / "concert_jumping.toml"
TWO_MODES = REPO / "examples" / "scenarios" / "two_mode_tier.toml"


# -- the rule ----------------------------------------------------------------------------------


def vocabulary():
    """``(name, unit)`` of every row of docs/conventions.md's table of names."""
    text = DOC.read_text()
    block = text.split("## The table of names", 1)[1].split("```text", 1)[1].split("```", 1)[0]
    rows = []
    for line in block.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        name, unit, _meaning = (x.strip() for x in line.split("|", 2))
        if (name, unit) != ("name", "unit"):  # the header row (`name | text` is a name)
            rows.append((name, unit))
    return rows


VOCABULARY = vocabulary()
EXPLICIT = {n: u for n, u in VOCABULARY if "<" not in n}


def _pattern(name: str) -> re.Pattern:
    out = ""
    for part in re.split(r"(<[a-z]+>)", name):
        if part in ("<k>", "<n>", "<i>", "<j>"):
            out += r"[1-9][0-9]*"
        elif part == "<key>":
            out += r"[a-z0-9_]+"
        elif part.startswith("<"):
            out += r"(?P<inner>[a-z][a-z0-9_]*)"
        else:
            out += re.escape(part)
    return re.compile(out + r"\Z")


# Names with placeholders, in the table's order. `<param>` stands for a parameter's own name,
# each of which is a row of its own; `group<k>_<name>` and `<q>_absmax` take their unit from the
# name they wrap.
PATTERNS = [(n, _pattern(n), u) for n, u in VOCABULARY if "<" in n and n != "<param>"]


@functools.lru_cache(maxsize=None)
def unit_of(name: str):
    """The unit docs/conventions.md gives ``name``, or None if the name is not in it."""
    if name in EXPLICIT:
        return EXPLICIT[name]
    for _, pat, unit in PATTERNS:
        m = pat.match(name)
        if not m:
            continue
        inner = m.groupdict().get("inner")
        if inner is None:
            return unit
        inner_unit = unit_of(inner)
        if inner_unit is not None and unit.startswith("(as"):
            return inner_unit
    return None


def test_the_table_reads_and_has_no_name_twice():
    names = [n for n, _ in VOCABULARY]
    assert len(names) > 200
    assert len(names) == len(set(names)), sorted({n for n in names if names.count(n) > 1})
    for n, u in VOCABULARY:
        assert re.fullmatch(r"[a-z0-9_<>\[\].]+", n), n
        assert u, n
    # The placeholders resolve as the rules say.
    assert unit_of("group2_f_min") == "bw" and unit_of("z3dot") == "y_s omega"
    assert unit_of("wddot_absmax") == "g" and unit_of("z1dot_absmax") == "y_s omega"
    assert unit_of("multiplier4_abs") == "1" and unit_of("value") == "1"
    assert unit_of("mu1_re") is None and unit_of("force_n") is None


# -- every Python table ------------------------------------------------------------------------


def tables(result, where=""):
    """Every saltus.Table in a result (a Table, or dicts and lists of them)."""
    if isinstance(result, saltus.Table):
        yield where, result
    elif isinstance(result, dict):
        for k, v in result.items():
            yield from tables(v, f"{where}.{k}")
    elif isinstance(result, (list, tuple)):
        for i, v in enumerate(result):
            yield from tables(v, f"{where}[{i}]")


@pytest.fixture(scope="module")
def results():
    """One small run of every function that returns a table, for both kinds of model."""
    p = saltus.Params(0.1, 0.9, 1.8)
    g = saltus.Scenario.load(GRANDSTAND)
    c = saltus.Scenario.load(CONCERT)
    crowd_model = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02,
                                   modal_mass_kg=40000.0, groups=2, people_per_group=10)
    r = {
        "simulate(Params)": saltus.simulate(p, periods=4, samples_per_period=8, si=True),
        "simulate(Scenario)": saltus.simulate(g, periods=3, samples_per_period=8, si=True),
        "sweep(Params)": saltus.sweep("eta", 1.0, 2.0, 3, base=p, periods=4, direction="both"),
        "sweep(Scenario)": saltus.sweep("jump_hz", 1.8, 2.2, 3, base=g, transient=30, periods=4),
        "continuation(Params)": saltus.continuation("eta", 0.1, 2.1, base=p),
        "continuation(Scenario)": saltus.continuation("jump_hz", 1.8, 2.2, base=g),
        "map(Params)": saltus.map(("omega", 0.6, 1.4, 3), ("eta", 0, 3, 2),
                                                base=p, transient=20, periods=10),
        "map(Scenario)": saltus.map(
            ("jump_hz", 1.8, 2.2, 2), ("structure_damping", 0.01, 0.04, 2), base=g,
            transient=20, periods=10),
        "basins(Params)": saltus.basins(p, (-1, 1, 2), (-1, 1, 2), transient=20, periods=10),
        "basins(Scenario)": saltus.basins(g, (-4, 0, 2), (-0.6, 0, 2), transient=20, periods=10,
                                          slice=("z1", "w")),
        "assess": saltus.assess(c, duration_s=4.0, lead_s=1.0),
        "assess_sweep": saltus.assess_sweep(c, "jump_hz", [1.9, 2.1], duration_s=3.0,
                                            lead_s=1.0),
        "crowd.monte_carlo": crowd.monte_carlo(crowd_model, draws=2, seed=1, duration_s=3.0,
                                               lead_s=1.0),
    }
    if TWO_MODES.exists():
        r["simulate(two modes)"] = saltus.simulate(saltus.Scenario.load(TWO_MODES), periods=2,
                                                   samples_per_period=4, si=True)
        r["assess(two modes)"] = saltus.assess(saltus.Scenario.load(TWO_MODES), duration_s=4.0,
                                               lead_s=1.0)
        r["assess_sweep(two modes)"] = saltus.assess_sweep(
            saltus.Scenario.load(TWO_MODES), "jump_hz", [1.9, 2.1], duration_s=3.0, lead_s=1.0)
    return r


def test_every_python_column_is_named_and_unitised_by_the_rule(results):
    checked, wrong = 0, []
    for call, result in results.items():
        found = list(tables(result))
        assert found, call
        for where, t in found:
            for col in t.columns:
                checked += 1
                want = unit_of(col)
                if want is None:
                    wrong.append(f"{call}{where}: {col} is not in docs/conventions.md")
                elif t.units[col] != want:
                    wrong.append(f"{call}{where}: {col} in {t.units[col]!r}, the rule says {want!r}")
    assert not wrong, "\n".join(wrong)
    assert checked > 400


def test_both_models_give_the_same_keys(results):
    for name in ["simulate", "sweep", "continuation", "map", "basins"]:
        a, b = results[f"{name}(Params)"], results[f"{name}(Scenario)"]
        assert set(a) == set(b), name
        for k in a:
            assert isinstance(a[k], saltus.Table) == isinstance(b[k], saltus.Table), (name, k)


# -- the CLI's CSV files -----------------------------------------------------------------------

# CLI column names that the Python tables do not share, each with what Python has instead. The
# CLI follows docs/conventions.md everywhere; what is left are the `;`-separated lists of a
# hybrid map's file, which docs/conventions.md ("Maps: one column per list") argues for and
# names (Python unpacks them into group<k>_contact_ratio and <q>_absmax). A name listed here
# that the CLI no longer writes fails the test, so the list only shrinks.
# (None left: a map's ;-separated lists are its group<k>_contact_ratio and <q>_absmax columns.)
KNOWN_CLI_EXCEPTIONS: dict[str, str] = {}
# Patterns of the same (none left: continuation's multiplier<i>_re and assess sweep's
# group<k>_dlf<n> follow the rule).
KNOWN_CLI_PATTERNS: dict[str, str] = {}


def known_exception(name: str) -> bool:
    return name in KNOWN_CLI_EXCEPTIONS or any(re.fullmatch(p, name) for p in KNOWN_CLI_PATTERNS)


def header(path):
    with open(path, newline="") as f:
        return next(csv.reader(f))


@pytest.fixture(scope="module")
def cli_csvs(cli_files):
    """The header of every CSV the CLI writes, by the Python result that holds the same data:
    ``{kind: header}``."""
    return {kind: header(path) for kind, path in cli_files.items()}


@pytest.fixture(scope="module")
def cli_files(cli, tmp_path_factory):
    """Every CSV file the CLI writes, by the Python result that holds the same data:
    ``{kind: path}``."""
    d = tmp_path_factory.mktemp("csv")
    g, c = str(GRANDSTAND), str(CONCERT)
    runs = {
        "samples(Params)": ["simulate", "--eta", 1.8, "--periods", 2, "--si", "--out", "{}"],
        "events(Params)": ["simulate", "--eta", 1.8, "--periods", 2, "--events", "{}"],
        "samples(Scenario)": ["simulate", "--scenario", g, "--periods", 2, "--out", "{}"],
        "samples(Scenario, si)": ["simulate", "--scenario", g, "--periods", 2, "--si",
                                  "--out", "{}"],
        "events(Scenario)": ["simulate", "--scenario", g, "--periods", 2, "--events", "{}"],
        "events(Scenario, si)": ["simulate", "--scenario", g, "--periods", 2, "--si",
                                 "--events", "{}"],
        "sweep(Params)": ["sweep", "--param", "eta", "--start", 1, "--stop", 2, "--steps", 3,
                          "--periods", 2, "--out", "{}"],
        "sweep(Scenario)": ["sweep", "--scenario", g, "--param", "jump_hz", "--start", 1.8,
                            "--stop", 2.2, "--steps", 2, "--periods", 2, "--transient", 10,
                            "--out", "{}"],
        "map(Params)": ["map", "--x-axis", "omega:0.5:1.5:2", "--y-axis", "eta:0:3:2", "--transient", 10,
                        "--periods", 10, "--out", "{}"],
        "map(Scenario)": ["map", "--scenario", g, "--x-axis", "jump_hz:1.8:2.2:2", "--y-axis",
                          "structure_damping:0.01:0.04:2", "--transient", 10, "--periods", 10,
                          "--out", "{}"],
        "basins(Params)": ["basins", "--eta", 2.2, "--i-range=-1:1:2", "--j-range=-1:1:2",
                           "--transient", 10, "--periods", 10, "--out", "{}"],
        "basins(Scenario)": ["basins", "--scenario", g, "--slice", "z1,w", "--i-range=-4:0:2",
                             "--j-range=-0.6:0:2", "--transient", 10, "--periods", 10,
                             "--out", "{}"],
        "continuation(Params)": ["continuation", "--param", "eta", "--start", 0.1, "--stop", 2.1,
                                 "--out", "{}"],
        "continuation(Scenario)": ["continuation", "--scenario", g, "--param", "jump_hz", "--start",
                                   1.8, "--stop", 2.2, "--out", "{}"],
    }
    out = {}
    for i, (kind, args) in enumerate(runs.items()):
        path = d / f"{i}.csv"
        cli([str(path) if a == "{}" else a for a in args])
        out[kind] = path
    cli(["assess", c, "--duration-s", 4, "--out", d / "assess"])
    out["histories"] = d / "assess" / "time_history.csv"
    cli(["assess", TWO_MODES, "--duration-s", 4, "--out", d / "assess2"])
    out["histories(two modes)"] = d / "assess2" / "time_history.csv"
    cli(["assess", c, "--duration-s", 3, "--sweep", "jump_hz:1.9:2.1:2", "--out", d / "sweep"])
    out["assess_sweep"] = d / "sweep" / "sweep.csv"
    cli(["assess", TWO_MODES, "--duration-s", 3, "--sweep", "jump_hz:1.9:2.1:2", "--out",
         d / "sweep2"])
    out["assess_sweep(two modes)"] = d / "sweep2" / "sweep.csv"
    return out


def test_every_cli_csv_has_its_sidecar(cli_files):
    """Issue #24: a CSV alone never loses what the run was. Beside every CSV the CLI writes
    lies ``<csv>.json``: one JSON object of strings, the metadata a Parquet file keeps in its
    footer (the kind of output, saltus's version and, but for a map, whose header line and
    checksum identify it, the run's configuration as JSON)."""
    import json
    import pathlib

    outputs = {}
    for kind, path in cli_files.items():
        side = pathlib.Path(str(path) + ".json")
        assert side.is_file(), f"{kind}: no sidecar {side.name}"
        meta = json.loads(side.read_text())
        assert isinstance(meta, dict) and meta, kind
        assert all(isinstance(v, str) for v in meta.values()), kind
        assert meta["saltus.version"] == saltus.__version__, kind
        outputs[kind] = meta["saltus.output"]
        if outputs[kind] == "map":
            assert meta["saltus.map.header"].startswith("# saltus "), kind
            assert re.fullmatch(r"[0-9a-f]{64}", meta["saltus.map.sha256"]), kind
        else:
            assert isinstance(json.loads(meta["saltus.config"]), dict), kind
    assert outputs["samples(Params)"] == "samples" and outputs["events(Scenario)"] == "events"
    assert outputs["sweep(Scenario)"] == "sweep" and outputs["map(Scenario)"] == "map"
    assert outputs["continuation(Params)"] == "continuation"
    assert outputs["basins(Params)"] == "basins" and outputs["histories"] == "time_history"
    assert outputs["assess_sweep"] == "assess_sweep"
    # The run is in it: the paper's samples name their eta, the scenario's its file.
    samples = json.loads(json.loads(
        (pathlib.Path(str(cli_files["samples(Params)"]) + ".json")).read_text())["saltus.config"])
    assert samples["params"]["eta"] == 1.8
    hist = json.loads(json.loads(
        (pathlib.Path(str(cli_files["histories"]) + ".json")).read_text())["saltus.config"])
    assert hist["scenario"].endswith("concert_jumping.toml") and hist["options"]["duration_s"] == 4


def test_every_cli_column_follows_the_rule_or_is_a_known_exception(cli_csvs):
    wrong = []
    seen = set()
    for kind, cols in cli_csvs.items():
        for col in cols:
            seen.add(col)
            if unit_of(col) is None and not known_exception(col):
                wrong.append(f"{kind}: {col}")
    assert not wrong, "CLI columns outside docs/conventions.md:\n" + "\n".join(wrong)
    stale = [n for n in KNOWN_CLI_EXCEPTIONS if n not in seen]
    assert not stale, f"known exceptions the CLI no longer writes (remove them): {stale}"
    for p in KNOWN_CLI_PATTERNS:
        assert any(re.fullmatch(p, c) for c in seen), p


def python_columns(results, kind):
    """The columns of the Python table(s) that hold what the CLI's CSV ``kind`` holds."""
    def cols(*ts):
        return {c for t in ts for c in t.columns}

    r = results
    return {
        "samples(Params)": lambda: cols(r["simulate(Params)"]["samples"]),
        "events(Params)": lambda: cols(r["simulate(Params)"]["events"]),
        "samples(Scenario)": lambda: cols(r["simulate(Scenario)"]["samples"]),
        "samples(Scenario, si)": lambda: cols(r["simulate(Scenario)"]["samples"]),
        "events(Scenario)": lambda: cols(r["simulate(Scenario)"]["events"]),
        "events(Scenario, si)": lambda: cols(r["simulate(Scenario)"]["events"]),
        "sweep(Params)": lambda: cols(r["sweep(Params)"]["up"], r["sweep(Params)"]["poincare"]),
        "sweep(Scenario)": lambda: cols(r["sweep(Scenario)"]["up"],
                                        r["sweep(Scenario)"]["poincare"]),
        "map(Params)": lambda: cols(r["map(Params)"]["cells"]),
        "map(Scenario)": lambda: cols(r["map(Scenario)"]["cells"]),
        "basins(Params)": lambda: cols(r["basins(Params)"]["cells"]),
        "basins(Scenario)": lambda: cols(r["basins(Scenario)"]["cells"]),
        "continuation(Params)": lambda: cols(r["continuation(Params)"]["points"]),
        "continuation(Scenario)": lambda: cols(r["continuation(Scenario)"]["points"]),
        "histories": lambda: cols(r["assess"]["histories"]),
        "histories(two modes)": lambda: cols(r["assess(two modes)"]["histories"]),
        "assess_sweep": lambda: cols(r["assess_sweep"]["points"]),
        "assess_sweep(two modes)": lambda: cols(r["assess_sweep(two modes)"]["points"]),
    }[kind]()


def test_the_cli_and_python_name_a_quantity_alike(cli_csvs, results):
    missing = []
    for kind, cols in cli_csvs.items():
        mine = python_columns(results, kind)
        for col in cols:
            if not known_exception(col) and col not in mine:
                missing.append(f"{kind}: the CLI's {col} is not a Python column")
    assert not missing, "\n".join(missing)


# -- every JSON key and Python result key ------------------------------------------------------

# JSON keys and Python result keys outside docs/conventions.md's table, each with its reason. A
# key listed here that no output holds any more fails the test, so the list only shrinks.
KNOWN_KEY_EXCEPTIONS = {
    # saltus.crowd's draws (python/saltus/crowd.py, renamed with the crowd's own rewrite).
    "drawn": "saltus.crowd.monte_carlo's drawn parameters",
}
# Subtrees whose keys are another document's: `params` holds the model's parameters under the
# names of the scenario file's [model] table (docs/scenario.md: groups' `mu`, `r`, `gamma`,
# `phi`, `actuator` harmonics `n`, `amplitude`, `phase`, the `shaker`), which are the by-name
# parameters `groups[<k>].actuator_<n>` and `shaker_<n>` flattened; `options` of an assessment
# is checked (its keys are the table's), `params` is not.
FOREIGN_SUBTREES = {"params"}


def json_keys(value, where=""):
    """``(key, where)`` of every key of a JSON-like value (dicts, lists, Tables skipped)."""
    if isinstance(value, saltus.Table):
        return
    if isinstance(value, dict):
        for k, v in value.items():
            yield k, f"{where}.{k}"
            if k not in FOREIGN_SUBTREES:
                yield from json_keys(v, f"{where}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value[:3]):
            yield from json_keys(v, f"{where}[{i}]")


@pytest.fixture(scope="module")
def cli_json(cli, tmp_path_factory):
    """The JSON of every CLI command that writes JSON, for both kinds of model:
    ``{command: parsed}`` (stdout of ``--json``; ``assessment.json``, ``sweep.json`` and the
    study's ``study.json``, which are the same objects)."""
    import json

    d = tmp_path_factory.mktemp("json")
    g, c = str(GRANDSTAND), str(CONCERT)
    runs = {
        "simulate": ["simulate", "--eta", 1.8, "--periods", 4, "--si"],
        "simulate --scenario": ["simulate", "--scenario", g, "--periods", 3],
        "sweep": ["sweep", "--param", "eta", "--start", 1.5, "--stop", 1.7, "--steps", 3,
                  "--periods", 4, "--transient", "auto", "--direction", "both"],
        "sweep --scenario": ["sweep", "--scenario", g, "--param", "jump_hz", "--start", 1.8,
                             "--stop", 2.2, "--steps", 2, "--periods", 4, "--transient", 20],
        "orbit": ["orbit", "--eta", 1.8, "--period", 2],
        "orbit --scenario": ["orbit", "--scenario", g],
        "continuation": ["continuation", "--param", "eta", "--start", 0.1, "--stop", 2.1],
        "continuation --scenario": ["continuation", "--scenario", g, "--param", "jump_hz",
                                    "--start", 1.8, "--stop", 2.2],
        "lyapunov": ["lyapunov", "--eta", 2.2, "--periods", 200, "--transient", 100],
        "lyapunov --scenario": ["lyapunov", "--scenario", g, "--periods", 50,
                                "--transient", 50],
        "basins": ["basins", "--eta", 2.2, "--i-range=-1:1:2", "--j-range=-1:1:2", "--transient", 10,
                   "--periods", 10],
        "basins --scenario": ["basins", "--scenario", g, "--slice", "z1,w", "--i-range=-4:0:2",
                              "--j-range=-0.6:0:2", "--transient", 10, "--periods", 10],
        "grazing-eta": ["grazing-eta", "--omega", 0.9],
        "calibrate": ["calibrate", "--rate-hz", 2, "--contact-ratio", 0.34],
        "assess": ["assess", c, "--duration-s", 3],
        "assess (two modes)": ["assess", str(TWO_MODES), "--duration-s", 3],
    }
    out = {name: cli(args + ["--json"], json_out=True) for name, args in runs.items()}
    cli(["assess", c, "--duration-s", 3, "--sweep", "jump_hz:1.9:2.1:2", "--out", d / "sw"])
    out["assess --sweep (sweep.json)"] = json.loads((d / "sw" / "sweep.json").read_text())
    cli(["assess", str(TWO_MODES), "--duration-s", 3, "--sweep", "jump_hz:1.9:2.1:2", "--out",
         d / "sw2"])
    out["assess --sweep, two modes (sweep.json)"] = json.loads(
        (d / "sw2" / "sweep.json").read_text())
    cli(["reproduce", "--study", "resonance", "--reduced", "--out", d / "study"])
    out["reproduce --study (study.json)"] = json.loads((d / "study" / "study.json").read_text())
    return out


def _keys_outside(named, seen):
    wrong = []
    for call, value in named.items():
        for key, where in json_keys(value):
            seen.add(key)
            if unit_of(key) is None and key not in KNOWN_KEY_EXCEPTIONS:
                wrong.append(f"{call}: {where}")
    return wrong


def test_every_cli_json_key_is_named_by_the_rule(cli_json):
    seen = set()
    wrong = _keys_outside(cli_json, seen)
    assert not wrong, "JSON keys outside docs/conventions.md:\n" + "\n".join(wrong)
    assert len(seen) > 150, len(seen)
    # Spot checks of what the rule says, beyond the names: signs, units, tokens.
    a = cli_json["assess"]
    (f,) = [c for c in a["checks"] if c["key"] == "f_min"]
    assert f["bound"] == "min" and f["limit"] == -5.0 and f["observed"] < 0
    assert a["regime"] in ("bobbing", "airborne", "chaotic", "long-period") or \
        re.fullmatch(r"P[1-9][0-9]*", a["regime"])
    assert all(b["end"] in ("left-range", "domain-boundary", "max-points", "step-too-small",
                            "closed", "first-doubling")
               for b in cli_json["continuation"]["branches"])
    m = cli_json["orbit"]["multipliers"][0]
    assert set(m) == {"re", "im", "abs"} and m["abs"] == (m["re"] ** 2 + m["im"] ** 2) ** 0.5
    si = cli_json["simulate"]["si"]
    assert si["u0ddot_absmax_pct_g"] == pytest.approx(100 * si["u0ddot_absmax_m_s2"] / 9.80665,
                                                      rel=1e-15)


@pytest.fixture(scope="module")
def python_dicts(results):
    """Every Python result that is a dict, with the calls that return no table too."""
    p = saltus.Params(0.1, 0.9, 1.8)
    g = saltus.Scenario.load(GRANDSTAND)
    r = dict(results)
    r.update({
        "orbit(Params)": saltus.orbit(p, period=2),
        "orbit(Scenario)": saltus.orbit(g),
        "lyapunov(Params)": saltus.lyapunov(p, periods=200, transient=100),
        "lyapunov(Scenario)": saltus.lyapunov(g, periods=50, transient=50),
        "calibrate": saltus.calibrate(rate_hz=2.0, contact_ratio=0.34),
    })
    return r


def test_every_python_result_key_is_named_by_the_rule(python_dicts):
    seen = set()
    named = {}
    for call, value in python_dicts.items():
        named[call] = value
    wrong = _keys_outside(named, seen)
    assert not wrong, "Python result keys outside docs/conventions.md:\n" + "\n".join(wrong)
    stale = [k for k in KNOWN_KEY_EXCEPTIONS if k not in seen]
    assert not stale, f"known exceptions no result holds any more (remove them): {stale}"


def test_the_cli_json_and_python_share_their_keys(cli_json, python_dicts):
    """The same quantity has the same key in the CLI's JSON and the Python dict: the keys of
    `orbit`, `lyapunov` and `calibrate` (both kinds of model where both exist) and of the
    simulate summary are the same sets but for what only one side holds (Python's arrays
    `jacobian` and tables; Python's SI keys are `None` for the paper's model, which the CLI's
    JSON leaves out)."""
    pairs = [("orbit", "orbit(Params)", {"jacobian", "period_s", "x_si"}, set()),
             ("orbit --scenario", "orbit(Scenario)", {"jacobian"}, set()),
             ("lyapunov", "lyapunov(Params)", {"period_s", "exponents_per_s"}, set()),
             ("lyapunov --scenario", "lyapunov(Scenario)", set(), set()),
             ("calibrate", "calibrate", set(), set())]
    for cli_name, py_name, py_only, cli_only in pairs:
        c = set(cli_json[cli_name]) - cli_only
        p = set(python_dicts[py_name]) - py_only
        assert c - {"params"} == p - {"params"}, (cli_name, c ^ p)
    s = python_dicts["simulate(Params)"]["summary"]
    assert set(s) <= set(cli_json["simulate"]) | {"si"}, set(s) - set(cli_json["simulate"])


def test_old_python_names_are_aliases_that_warn():
    p = saltus.Params(0.1, 0.9, 1.8)
    for old, new, args in [
        ("continue_orbit", "continuation", ("eta", 1.0, 1.1)),
        ("regime_map", "map", (("omega", 0.8, 1.0, 2), ("eta", 1, 2, 2))),
    ]:
        with pytest.warns(DeprecationWarning, match=f"saltus.{old} is deprecated"):
            a = getattr(saltus, old)(*args, base=p)
        b = getattr(saltus, new)(*args, base=p)
        assert a.keys() == b.keys(), old
        assert getattr(saltus, old).__wrapped__ is getattr(saltus, new)
    m = saltus.map(("omega", 0.8, 1.0, 2), ("eta", 1, 2, 2), base=p, shard=(1, 1))["text"]
    with pytest.warns(DeprecationWarning, match="saltus.merge_maps is deprecated"):
        assert saltus.merge_maps([m]) == saltus.merge([m])


def test_the_map_results_old_keys_read_with_a_warning():
    m = saltus.map(("omega", 0.8, 1.0, 3), ("eta", 1, 2, 2), base=saltus.Params(), periods=5,
                   transient=5)
    # The axes' values: the parameters' values of the cells (column and row), from their ends.
    assert np.allclose(m["x_values"], [0.8, 0.9, 1.0], rtol=0, atol=1e-15)
    assert m["y_values"].tolist() == [1.0, 2.0]
    assert m["cells"]["omega"][:3].tolist() == m["x_values"].tolist()
    assert "x" not in m and "y" not in m and m.get("x") is None
    for old, new in [("x", "x_values"), ("y", "y_values")]:
        with pytest.warns(DeprecationWarning, match=f"the map result's '{old}' is deprecated"):
            assert m[old] is m[new]
    with pytest.raises(KeyError):
        m["z"]
    # The single-process result and its copies are the same kind of dict.
    assert pickle.loads(pickle.dumps(m))["x_values"].tolist() == m["x_values"].tolist()
