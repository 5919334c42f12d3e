"""saltus.dask on a LocalCluster of two worker processes: every distributed result is
byte-identical to the single-process one."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import saltus
import saltus.crowd as crowd

distributed = pytest.importorskip("distributed")
import saltus.dask as sd  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        env={"RAYON_NUM_THREADS": "1"},
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def same_bytes(a, b):
    return pickle.dumps(a, protocol=5) == pickle.dumps(b, protocol=5)


def test_two_worker_processes(client):
    pids = client.run(lambda: __import__("os").getpid())
    assert len(set(pids.values())) == 2


def test_regime_map_is_the_single_process_map(client):
    base = saltus.Params(0.1, 0.9, 1.0)
    x, y = ("omega", 0.6, 1.4, 12), ("eta", 0.0, 3.0, 10)
    local = saltus.map(x, y, base=base, transient=100, periods=40)
    dist = sd.map(client, x, y, base=base, transient=100, periods=40, tasks=4)
    assert dist["text"] == local["text"]
    assert dist["cells"] == local["cells"] and dist["cells"].meta.keys() == local["cells"].meta.keys()
    assert same_bytes(dist, local)


def test_scenario_map(client, scenario_path):
    s = saltus.Scenario.load(scenario_path)
    x, y = ("jump_hz", 1.8, 2.2, 3), ("structure_damping", 0.01, 0.04, 4)
    local = saltus.map(x, y, base=s, transient=30, periods=10)
    dist = sd.map(client, x, y, base=s, transient=30, periods=10, tasks=3)
    assert same_bytes(dist, local)


def test_sweep_lines(client):
    bases = [saltus.Params(0.1, om, 1.0) for om in (0.8, 0.9, 1.0)]
    local = [saltus.sweep("eta", 0.5, 2.5, 15, base=b, periods=10) for b in bases]
    dist = sd.sweep_lines(client, "eta", 0.5, 2.5, 15, bases=bases, periods=10)
    assert same_bytes(dist, local)


def test_basins(client):
    p = saltus.Params(0.1, 0.9, 2.41)
    local = saltus.basins(p, (-6, 6, 9), (-6, 6, 7), transient=100, periods=50)
    dist = sd.basins(client, p, (-6, 6, 9), (-6, 6, 7), transient=100, periods=50, tasks=3)
    assert same_bytes(dist, local)
    assert len(local["attractors"]) >= 1


def test_crowd_monte_carlo(client):
    m = crowd.CrowdModel(structure_hz=4.0, structure_damping=0.02, modal_mass_kg=40000.0,
                         groups=2, people_per_group=20)
    local = crowd.monte_carlo(m, draws=6, seed=7, duration_s=8.0, lead_s=2.0)
    dist = sd.crowd_monte_carlo(client, m, draws=6, seed=7, duration_s=8.0, lead_s=2.0,
                                tasks=3)
    assert same_bytes(dist, local)
    # Each draw is the library's expansion of its own [[crowd]] table, whichever task ran it.
    drawn = crowd.draw(m, 6, seed=7)
    for k in crowd.GROUP_KEYS:
        assert np.array_equal(dist["drawn"][k], drawn[k], equal_nan=True)
    assert dist["draws"].meta["crowd_seeds"] == [crowd.draw_seed(7, i) for i in range(6)]
    v = local["draws"]["wddot_wb_rms1s_max_m_s2"]
    assert v.shape == (6,)
    assert np.all(v > 0)
    s = local["summary"]
    assert s["p05"] <= s["p50"] <= s["p95"] <= s["max"]


def test_blocks_cover_the_rows():
    for n, k in [(10, 3), (7, 7), (5, 9), (400, 16)]:
        b = sd.blocks(n, k)
        assert b[0][0] == 0 and b[-1][1] == n
        assert all(b[i][1] == b[i + 1][0] for i in range(len(b) - 1))


def test_scenario_basins(client, scenario_path):
    s = saltus.Scenario.load(scenario_path)
    kw = dict(transient=40, periods=20, slice=("z1", "w"))
    local = saltus.basins(s, (-4, 0, 4), (-0.6, 0, 5), **kw)
    dist = sd.basins(client, s, (-4, 0, 4), (-0.6, 0, 5), tasks=2, **kw)
    assert same_bytes(dist, local)


class _NoSubmit:
    """A client that fails the test if anything is submitted to it."""

    def scheduler_info(self):
        return {"workers": {"a": {}, "b": {}}}

    def submit(self, *args, **kwargs):
        raise AssertionError("a task was submitted before the inputs were checked")

    gather = submit


@pytest.mark.parametrize(
    "call",
    [
        lambda c: sd.map(c, ("Eta", 0, 3, 10), ("omega", 0.5, 1.5, 10), base=saltus.Params()),
        lambda c: sd.map(c, ("eta", 0, 3, 10), ("omega", 0.5, 1.5, 10), base=saltus.Params(), periods=0),
        lambda c: sd.sweep_lines(c, "Eta", 0.0, 3.0, 10, bases=[saltus.Params()]),
        lambda c: sd.basins(c, saltus.Params(eta=1.8), (-3, 1e300, 5), (-3, 3, 5)),
    ],
)
def test_bad_input_is_refused_before_anything_is_submitted(call):
    with pytest.raises(saltus.ParameterError):
        call(_NoSubmit())


def test_crowd_is_there_without_an_import():
    import importlib
    import subprocess
    import sys

    code = "import saltus; print(saltus.crowd.monte_carlo.__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "monte_carlo"
    assert importlib.import_module("saltus.crowd") is saltus.crowd
