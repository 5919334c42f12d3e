"""Studies split into tasks on a ``dask.distributed`` cluster (``pip install saltus[dask]``).

Each function takes a :class:`distributed.Client` and returns exactly what the single-process
function returns -- the same bytes -- because every task computes a part that the
single-process run computes the same way (whole rows of a map or of a basin grid, whole sweep
lines, whole Monte Carlo draws), and the parts are joined in order by the library:

========================  ==========================================  =====================
here                      single process                              split into
========================  ==========================================  =====================
:func:`map`               :func:`saltus.map`                          blocks of rows
:func:`sweep_lines`       :func:`saltus.sweep`, once per line          one task per line
:func:`basins`            :func:`saltus.basins`                        blocks of rows
:func:`crowd_monte_carlo` :func:`saltus.crowd.monte_carlo`             chunks of draws
========================  ==========================================  =====================

Point it at any cluster::

    from distributed import Client
    client = Client("tcp://scheduler:8786")           # a running scheduler
    # or, on Slurm/PBS (pip install "saltus[jobqueue]"): one worker process per job, whose
    # thread pool (rayon) takes the job's cores and no more:
    # from dask_jobqueue import SLURMCluster
    # cluster = SLURMCluster(cores=8, processes=1, memory="16GB",
    #                        job_script_prologue=["export RAYON_NUM_THREADS=8"])
    # cluster.scale(jobs=10)
    # client = Client(cluster)
    m = saltus.dask.map(client, ("omega", 0.5, 1.5, 400), ("eta", 0, 3, 400),
                               base=saltus.Params())

Every worker needs the same ``saltus`` wheel installed. Each task runs its rows in parallel on
the worker's cores (rayon), which by default are all the machine's: set ``RAYON_NUM_THREADS``
in the workers' environment (as above) to the cores a worker process owns.

Every function checks its inputs on the client, with a small run of the same call, before it
submits a task: a typo (``"Eta"``) raises the one :class:`saltus.ParameterError` here, not one
traceback per worker.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _saltus, crowd
from ._result import MapResult
from ._table import Table

__all__ = ["map", "regime_map", "sweep_lines", "basins", "crowd_monte_carlo", "blocks"]

Axis = Tuple[str, float, float, int]


def blocks(n: int, parts: int) -> List[Tuple[int, int]]:
    """``parts`` contiguous blocks ``[start, end)`` covering ``range(n)`` (as ``--shard K/N``
    divides rows), empty blocks left out."""
    if n < 1 or parts < 1:
        raise ValueError(f"invalid blocks({n}, {parts}): both must be at least 1")
    parts = min(parts, n)
    out = [((k - 1) * n // parts, k * n // parts) for k in range(1, parts + 1)]
    return [b for b in out if b[1] > b[0]]


def _default_tasks(client, n: int) -> int:
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # pragma: no cover - a client without scheduler info
        workers = 1
    return min(n, 8 * workers)


def _small(axis, count_at: int):
    """``axis`` with at most 2 points (its ends): the inputs of a check, at little cost."""
    a = tuple(axis)
    return a[:count_at] + (min(int(a[count_at]), 2),) + a[count_at + 1 :]


def _map_shard(x, y, base, transient, periods, fresh, k, n):
    return _saltus.map(
        x, y, base=base, transient=transient, periods=periods, fresh=fresh, shard=(k, n)
    )


def _renamed(new, old, names, default=None):
    """An argument given by its name or by its old name (docs/conventions.md): the old one
    accepted for one release with a ``DeprecationWarning``, as :func:`saltus.map` does."""
    import warnings

    if new is not None and old is not None:
        raise TypeError(f"give {names[0]} or its old name {names[1]}, not both")
    if old is not None:
        warnings.warn(f"{names[1]} is deprecated, use {names[0]}", DeprecationWarning,
                      stacklevel=3)
        return old
    if new is None and default is None:
        raise TypeError(f"missing the argument {names[0]}")
    return new if new is not None else default


def map(  # noqa: A001 (saltus.dask.map is saltus.map split into tasks)
    client,
    x_axis: Optional[Axis] = None,
    y_axis: Optional[Axis] = None,
    *,
    base,
    transient: int = 200,
    periods: Optional[int] = None,
    fresh: bool = False,
    tasks: Optional[int] = None,
    x: Optional[Axis] = None,
    y: Optional[Axis] = None,
    keep: Optional[int] = None,
) -> Dict[str, Any]:
    """:func:`saltus.map` as ``tasks`` shards (default: 8 per worker, at most one per
    row), computed on the cluster and merged by :func:`saltus.merge` (which checks that
    they cover every cell once). The result equals the single-process map: ``text`` byte for
    byte, every array element for element. ``x``, ``y``, ``keep``: the old names of
    ``x_axis``, ``y_axis``, ``periods`` (deprecated)."""
    x = _renamed(x_axis, x, ("x_axis", "x"))
    y = _renamed(y_axis, y, ("y_axis", "y"))
    periods = _renamed(periods, keep, ("periods", "keep"), 100)
    # The same call on the axes' ends: raises any error of the inputs before a task is submitted.
    _saltus.map(
        _small(x, 3), _small(y, 3), base=base, transient=transient, periods=periods,
        fresh=fresh
    )
    n_rows = int(y[3])
    n = tasks or _default_tasks(client, n_rows)
    n = max(1, min(n, n_rows))
    futures = [
        client.submit(_map_shard, x, y, base, transient, periods, fresh, k, n, pure=False)
        for k in range(1, n + 1)
    ]
    parts = client.gather(futures)
    out: Dict[str, Any] = MapResult(parts[0])
    out["text"] = _saltus.merge([p["text"] for p in parts])
    out["rows"] = (0, n_rows)
    # Every array rebuilt here (an array unpickled from a worker has a dtype object of its own,
    # which would pickle to other bytes than the single-process result's).
    out["x_values"] = np.concatenate([parts[0]["x_values"]])
    out["y_values"] = np.concatenate([p["y_values"] for p in parts])
    cells = Table.concat([p["cells"] for p in parts])
    meta = cells.meta
    grid = dict(meta["grid"])
    grid["y_values"] = [v for p in parts for v in p["cells"].meta["grid"]["y_values"]]
    meta["grid"] = grid
    out["cells"] = Table(dict(cells), cells.units, meta)
    return out


def regime_map(client, *args, **kwargs) -> Dict[str, Any]:
    """Alias of :func:`map` (its name before docs/conventions.md; deprecated, kept for one
    release)."""
    import warnings

    warnings.warn("saltus.dask.regime_map is deprecated, use saltus.dask.map",
                  DeprecationWarning, stacklevel=2)
    return map(client, *args, **kwargs)


def _sweep_line(param, start, stop, steps, base, kwargs):
    return _saltus.sweep(param, start, stop, steps, base=base, **kwargs)


def sweep_lines(
    client,
    param: str,
    start: float,
    stop: float,
    steps: int,
    *,
    bases: Sequence[Any],
    **kwargs: Any,
) -> List[Dict[str, Any]]:
    """:func:`saltus.sweep` of ``param`` along one line per model in ``bases`` (e.g. a
    bifurcation diagram in ``eta`` at each of several ``omega``), one task per line, in the
    order of ``bases``. ``kwargs`` are :func:`saltus.sweep`'s (``direction``, ``transient``,
    ``periods``...)."""
    for b in bases[:1]:  # the same call at 2 values: the inputs' errors raised here
        _saltus.sweep(param, start, stop, min(int(steps), 2), base=b, **kwargs)
    futures = [
        client.submit(_sweep_line, param, start, stop, steps, b, kwargs, pure=False)
        for b in bases
    ]
    return client.gather(futures)


def _basin_rows(model, i_range, j_range, rows, transient, periods, slice):
    return _saltus._basin_rows(
        model, i_range, j_range, rows, transient=transient, periods=periods, slice=slice
    )


def basins(
    client,
    model,
    i_range: Optional[Tuple[float, float, int]] = None,
    j_range: Optional[Tuple[float, float, int]] = None,
    *,
    transient: int = 300,
    periods: Optional[int] = None,
    slice: Optional[Tuple[str, str]] = None,
    tasks: Optional[int] = None,
    z: Optional[Tuple[float, float, int]] = None,
    zdot: Optional[Tuple[float, float, int]] = None,
    keep: Optional[int] = None,
) -> Dict[str, Any]:
    """:func:`saltus.basins` (of either model; ``slice`` ``("z", "zdot")`` by default for the
    paper's model, needed for a scenario), its rows (values of the slice's second component)
    split into ``tasks`` blocks; the attractors are numbered over the whole grid in row-major
    order, as one run numbers them. ``z``, ``zdot``, ``keep``: the old names of ``i_range``,
    ``j_range``, ``periods`` (deprecated)."""
    i_range = _renamed(i_range, z, ("i_range", "z"))
    j_range = _renamed(j_range, zdot, ("j_range", "zdot"))
    periods = _renamed(periods, keep, ("periods", "keep"), 200)
    _saltus.basins(  # the same call on the grid's corners: the inputs' errors raised here
        model, _small(i_range, 2), _small(j_range, 2), transient=transient, periods=periods,
        slice=slice
    )
    n_rows = int(j_range[2])
    n = tasks or _default_tasks(client, n_rows)
    futures = [
        client.submit(_basin_rows, model, i_range, j_range, b, transient, periods, slice,
                      pure=False)
        for b in blocks(n_rows, n)
    ]
    parts = client.gather(futures)
    return _saltus._basins_from_rows(
        model, i_range, j_range, parts, transient=transient, periods=periods, slice=slice
    )


def _crowd_chunk(texts, duration_s, lead_s, sample_rate_hz):
    return crowd._vibration(texts, duration_s, lead_s, sample_rate_hz)


def crowd_monte_carlo(
    client,
    model: "crowd.CrowdModel",
    draws: int,
    seed: int = 0,
    *,
    duration_s: float = 60.0,
    lead_s: float = 10.0,
    sample_rate_hz: float = 1000.0,
    limit: Optional[float] = 1.27,
    tasks: Optional[int] = None,
) -> Dict[str, Any]:
    """:func:`saltus.crowd.monte_carlo` with its draws split into ``tasks`` chunks. Each draw
    is its own scenario file (a ``[[crowd]]`` table with the seed
    :func:`saltus.crowd.draw_seed` ``(seed, i)``), written here and assessed on a worker, so
    the result is the single-process one, byte for byte."""
    texts = crowd._texts(model, draws, seed)
    for i, text in enumerate(texts):  # every drawn crowd parses, before any task
        _saltus.Scenario.parse(text, f"draw {i}")
    if texts:  # and the first is assessed here: the settings' errors raised here
        _crowd_chunk(texts[:1], duration_s, lead_s, sample_rate_hz)
    n = tasks or _default_tasks(client, draws)
    futures = [
        client.submit(
            _crowd_chunk, texts[a:b], duration_s, lead_s, sample_rate_hz, pure=False
        )
        for a, b in blocks(draws, n)
    ]
    parts = client.gather(futures)
    return crowd._result(model, texts, parts, limit, seed)
