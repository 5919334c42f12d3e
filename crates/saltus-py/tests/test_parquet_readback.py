"""Issue #15: the Parquet outputs of the saltus CLI, read with pyarrow, hold exactly the CSV's
columns and numbers (read with Python's csv module), and the run's parameters in the file's
key-value metadata.

The binary is the one of conftest.py ($SALTUS_BIN, else the workspace's target/debug/saltus).
"""

import csv
import json
import subprocess

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from conftest import REPO, _binary

BIN = str(_binary())
SCENARIO = str(REPO / "examples" / "scenarios" / "grandstand.toml")


def run(*args):
    subprocess.run([BIN, *args], check=True, capture_output=True, text=True)


def both(tmp, stem, args):
    """Runs args with "{}" replaced by stem.csv, then by stem.parquet."""
    paths = [tmp / f"{stem}.csv", tmp / f"{stem}.parquet"]
    for p in paths:
        run(*[a.replace("{}", str(p)) for a in args])
    return paths


def read_csv(path, skip=0):
    with open(path, newline="") as f:
        lines = f.readlines()[skip:]
    rows = list(csv.reader(lines))
    return rows[0], rows[1:]


def compare(csv_path, parquet_path, skip=0):
    """Every column, in order, equal: floats exactly (both are the same f64s), integers,
    booleans and text as written. Returns the metadata as a str -> str dict."""
    header, rows = read_csv(csv_path, skip)
    table = pq.read_table(parquet_path)
    assert table.column_names == header
    assert table.num_rows == len(rows) > 0
    for j, name in enumerate(header):
        col = table.column(name)
        values = col.to_pylist()
        kind = col.type
        for i, (got, row) in enumerate(zip(values, rows)):
            field = row[j]
            if pa.types.is_floating(kind):
                want = None if field == "" else float(field)
                assert got == want or (got != got and want != want), (name, i, field, got)
            elif pa.types.is_integer(kind):
                assert got == int(field), (name, i)
            elif pa.types.is_boolean(kind):
                assert got == {"true": True, "false": False}[field], (name, i)
            else:
                assert pa.types.is_string(kind) or pa.types.is_large_string(kind), kind
                assert got == field, (name, i)
    meta = pq.read_metadata(parquet_path).metadata or {}
    return {k.decode(): v.decode() for k, v in meta.items()}


def check_meta(meta, output, keys=("saltus.config",)):
    assert meta["saltus.output"] == output
    assert meta["saltus.version"]
    for k in keys:
        assert k in meta, (k, sorted(meta))


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("parquet")


def test_sweep(tmp):
    c, q = both(tmp, "sweep", ["sweep", "--param", "eta", "--start", "1.5", "--stop", "2.2",
                               "--steps", "41", "--direction", "both", "--out", "{}"])
    meta = compare(c, q)
    check_meta(meta, "sweep")
    config = json.loads(meta["saltus.config"])
    assert config["param"] == "eta" and config["steps"] == 41
    assert config["base"]["gamma"] == 0.1


def test_simulate_samples_and_events(tmp):
    c, q = both(tmp, "run", ["simulate", "--eta", "2.2", "--periods", "20", "--si", "--out", "{}"])
    meta = compare(c, q)
    check_meta(meta, "samples")
    config = json.loads(meta["saltus.config"])
    assert config["params"]["eta"] == 2.2 and config["config"]["periods"] == 20
    c, q = both(tmp, "events", ["simulate", "--eta", "2.2", "--periods", "20", "--events", "{}"])
    check_meta(compare(c, q), "events")


def test_coupled_model_columns(tmp):
    c, q = both(tmp, "crowd", ["simulate", "--scenario", SCENARIO, "--periods", "4",
                               "--out", "{}"])
    check_meta(compare(c, q), "samples")
    c, q = both(tmp, "crowd_events", ["simulate", "--scenario", SCENARIO, "--periods", "4",
                                      "--si", "--events", "{}"])
    header, rows = read_csv(c)
    if rows:
        check_meta(compare(c, q), "events")


def test_continuation(tmp):
    c, q = both(tmp, "branches", ["continuation", "--param", "eta", "--start", "0.1", "--stop", "2.1",
                                  "--out", "{}"])
    meta = compare(c, q)
    check_meta(meta, "continuation")
    assert json.loads(meta["saltus.config"])["period"] == 1


def test_map(tmp):
    c, q = both(tmp, "map", ["map", "--x-axis", "omega:0.5:1.5:5", "--y-axis", "eta:0:3:4",
                             "--transient", "20", "--periods", "20", "--out", "{}"])
    meta = compare(c, q)
    check_meta(meta, "map", keys=("saltus.map.header", "saltus.map.sha256"))
    # Issue #24: the CSV is plain; its sidecar holds the footer's metadata.
    with open(str(c) + ".json") as f:
        side = json.load(f)
    assert side == {k: v for k, v in meta.items() if k != "ARROW:schema"}
    assert side["saltus.map.header"].startswith(
        "# saltus map format=2 model=jumper-floor dim=2 surfaces=1 state=z,zdot x=omega:0.5:1.5:5 ")


def test_a_csv_map_reads_as_typed_columns(tmp):
    """Issue #24: pandas.read_csv returned a (401, 1) frame of a map (its `#` header line) and
    polars inferred integers from a float column written `0`. pyarrow's CSV reader, which infers
    types as polars does, now reads the map's header row and a float64 column for every real."""
    import pyarrow.csv as pcsv
    out = tmp / "m.csv"
    run("map", "--x-axis", "omega:0.5:1.5:5", "--y-axis", "eta:0:3:4", "--transient", "20",
        "--periods", "20", "--out", str(out))
    t = pcsv.read_csv(out)
    assert t.num_rows == 20
    assert t.column_names == ["ix", "iy", "omega", "eta", "regime", "code", "period", "lambda1",
                              "events_per_period", "f_min", "z_max", "admissible",
                              "contact_ratio"]
    for name in ["omega", "eta", "lambda1", "events_per_period", "f_min", "z_max",
                 "contact_ratio"]:
        assert pa.types.is_floating(t.schema.field(name).type), name
    assert 1.0 in t.column("omega").to_pylist() and 0.0 in t.column("eta").to_pylist()


def test_basins(tmp):
    c, q = both(tmp, "basins", ["basins", "--eta", "2.2", "--i-range=-1:1:4", "--j-range=-1:1:3",
                                "--transient", "50", "--periods", "20", "--out", "{}"])
    meta = compare(c, q)
    check_meta(meta, "basins")
    config = json.loads(meta["saltus.config"])
    assert config["i_range"] == [-1.0, 1.0, 4] and config["slice"] == ["z", "zdot"]


def test_merged_parquet_shards_equal_the_whole_map(tmp):
    grid = ["--x-axis", "omega:0.5:1.5:4", "--y-axis", "eta:0:3:5", "--transient", "20", "--periods", "20"]
    run("map", *grid, "--out", str(tmp / "whole.csv"))
    run("map", *grid, "--shard", "1/2", "--out", str(tmp / "s1.parquet"))
    run("map", *grid, "--shard", "2/2", "--out", str(tmp / "s2.parquet"))
    run("merge", str(tmp / "s1.parquet"), str(tmp / "s2.parquet"), "--out", str(tmp / "m.parquet"))
    compare(tmp / "whole.csv", tmp / "m.parquet")
