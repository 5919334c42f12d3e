"""Issue #24: tabular results drop into pandas, polars and xarray."""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest

import saltus
from saltus import Table


@pytest.fixture(scope="module")
def run():
    return saltus.simulate(saltus.Params(eta=1.8), periods=5, samples_per_period=8, si=True)


def test_a_table_is_a_read_only_dict_of_1d_columns(run):
    t = run["samples"]
    assert isinstance(t, dict) and len(t) == 40 and t.shape == (40, len(t.columns))
    assert list(t) == t.columns and all(t[c].ndim == 1 and len(t[c]) == 40 for c in t)
    assert t.units["tau"] == "tau" and t.units["f_n"] == "N"
    with pytest.raises(TypeError, match="read-only"):
        t["z"] = np.zeros(40)
    with pytest.raises(KeyError, match="no column 'nope'.*tau, cycles"):
        t["nope"]
    assert pickle.loads(pickle.dumps(t)) == t
    with pytest.raises(ValueError, match="not 1-D"):
        Table({"a": np.zeros((2, 2))}, {"a": "1"})
    with pytest.raises(ValueError, match="3 rows, the others 2"):
        Table({"a": [1.0, 2.0], "b": [1.0, 2.0, 3.0]}, {"a": "1", "b": "1"})
    with pytest.raises(ValueError, match="no unit"):
        Table({"a": [1.0]}, {})


def test_pandas(run):
    pd = pytest.importorskip("pandas")
    for k in ["samples", "events", "periods", "poincare"]:
        t = run[k]
        df = pd.DataFrame(t)  # the failure of issue #24: 'Per-column arrays must each be 1-D'
        assert df.shape == t.shape and list(df.columns) == t.columns
        d2 = t.to_pandas()
        assert d2.equals(df) and d2.attrs["units"] == t.units
    s = saltus.sweep("eta", 1.0, 2.0, 5, base=saltus.Params(), periods=4)
    df = s["up"].to_pandas()
    assert df["eta"].tolist() == s["up"]["eta"].tolist() and df.attrs["param"] == "eta"
    assert pd.DataFrame(s["up"]).shape == (5, len(s["up"].columns))


def test_polars(run):
    pl = pytest.importorskip("polars")
    ev = run["events"]
    df = ev.to_polars()
    assert df.shape == ev.shape and df.columns == ev.columns
    assert df["kind"].to_list() == ev["kind"].tolist()
    assert df["tau"].dtype == pl.Float64 and df["group"].dtype == pl.UInt64
    assert pl.DataFrame(ev).shape == ev.shape


def test_map_to_xarray(scenario_path):
    xr = pytest.importorskip("xarray")
    m = saltus.map(("omega", 0.6, 1.4, 5), ("eta", 0, 3, 4), base=saltus.Params(),
                          transient=30, periods=20)
    cells = m["cells"]
    ds = cells.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["code"].dims == ("eta", "omega") and ds["code"].shape == (4, 5)
    assert ds["omega"].values.tolist() == m["x_values"].tolist()
    assert ds["eta"].values.tolist() == m["y_values"].tolist()
    assert ds["eta"].attrs["units"] == "y_s" and ds["lambda1"].attrs["units"] == "1/T"
    # Cell (iy, ix) of the grid is the row iy * nx + ix of the table.
    for i in range(len(cells)):
        iy, ix = int(cells["iy"][i]), int(cells["ix"][i])
        assert ds["lambda1"].values[iy, ix] == cells["lambda1"][i]
        assert ds["regime"].values[iy, ix] == cells["regime"][i]
    s = saltus.Scenario.load(scenario_path)
    ms = saltus.map(("jump_hz", 1.8, 2.2, 3), ("structure_damping", 0.01, 0.04, 2),
                           base=s, transient=20, periods=10)
    dss = ms["cells"].to_xarray()
    assert dss["wddot_absmax"].dims == ("zeta", "omega") and dss["wddot_absmax"].attrs["units"] == "g"
    shard = saltus.map(("omega", 0.6, 1.4, 5), ("eta", 0, 3, 4), base=saltus.Params(),
                              transient=30, periods=20, shard=(2, 2))
    assert shard["cells"].to_xarray()["code"].shape == (2, 5)


def test_basins_to_xarray(scenario_path):
    pytest.importorskip("xarray")
    b = saltus.basins(saltus.Params(eta=2.41), (-6, 6, 7), (-6, 6, 5), transient=100, periods=50)
    ds = b["cells"].to_xarray()
    assert ds["attractor"].dims == ("zdot", "z") and ds["attractor"].shape == (5, 7)
    assert ds["z"].values.tolist() == [-6, -4, -2, 0, 2, 4, 6]
    assert ds["z"].attrs["units"] == "y_s" and ds["zdot"].attrs["units"] == "y_s omega"
    s = saltus.Scenario.load(scenario_path)
    bs = saltus.basins(s, (-4, 0, 3), (-0.6, 0, 2), transient=20, periods=10, slice=("z1", "w"))
    assert bs["cells"].to_xarray()["run_regime"].dims == ("w", "z1")


def test_to_xarray_is_for_grids(run):
    with pytest.raises(TypeError, match="grid"):
        run["samples"].to_xarray()


@pytest.mark.parametrize("method,module,extra", [
    ("to_pandas", "pandas", "pandas"), ("to_polars", "polars", "polars"),
])
def test_a_missing_library_is_a_clear_import_error(run, monkeypatch, method, module, extra):
    monkeypatch.setitem(sys.modules, module, None)  # `import module` now raises ImportError
    with pytest.raises(ImportError, match=rf'pip install "saltus\[{extra}\]"'):
        getattr(run["samples"], method)()


def test_missing_xarray_is_a_clear_import_error(monkeypatch):
    m = saltus.map(("omega", 0.6, 1.4, 3), ("eta", 0, 3, 2), base=saltus.Params(),
                          transient=20, periods=10)
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match=r'pip install "saltus\[xarray\]"'):
        m["cells"].to_xarray()
