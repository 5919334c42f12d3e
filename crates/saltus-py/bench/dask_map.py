"""A 400 x 400 regime map: single process (rayon on every core) against saltus.dask on a
LocalCluster of 2 worker processes on the same machine, interleaved, with the outputs compared
byte for byte. Prints one JSON line per run and a summary.

    python crates/saltus-py/bench/dask_map.py [--n 400] [--repeats 2] [--tasks 16]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import time

import distributed

import saltus
import saltus.dask as sd


def cpu_self() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def cpu_workers(client) -> float:
    return sum(client.run(cpu_self).values())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--tasks", type=int, default=16)
    a = ap.parse_args()
    x, y = ("omega", 0.5, 1.5, a.n), ("eta", 0.0, 3.0, a.n)
    base = saltus.Params(0.1, 0.9, 1.0)
    cores = os.cpu_count() or 1
    # Two worker processes sharing the machine's cores: one rayon thread each on 2 cores.
    threads = max(1, cores // 2)
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        env={"RAYON_NUM_THREADS": str(threads)},
    )
    client = distributed.Client(cluster)
    # Warm the workers (import saltus) outside the timing.
    sd.regime_map(client, ("omega", 0.5, 1.5, 4), ("eta", 0, 3, 4), base=base, tasks=2)
    single, dist, single_cpu, dist_cpu = [], [], [], []
    reference = None
    for r in range(a.repeats):
        c0, t = cpu_self(), time.perf_counter()
        m1 = saltus.regime_map(x, y, base=base)
        single.append(time.perf_counter() - t)
        single_cpu.append(cpu_self() - c0)
        # CPU of the whole distributed run: the workers, and this process (client and the
        # LocalCluster's scheduler, which runs in it).
        c0, w0, t = cpu_self(), cpu_workers(client), time.perf_counter()
        m2 = sd.regime_map(client, x, y, base=base, tasks=a.tasks)
        dist.append(time.perf_counter() - t)
        dist_cpu.append(cpu_workers(client) - w0 + cpu_self() - c0)
        same = m1["text"] == m2["text"]
        reference = reference or m1["text"]
        print(json.dumps({"repeat": r, "single_s": single[-1], "dask_s": dist[-1],
                          "single_cpu_s": single_cpu[-1], "dask_cpu_s": dist_cpu[-1],
                          "load1": os.getloadavg()[0],
                          "identical": same and m1["text"] == reference}), flush=True)
        assert same
    client.close()
    cluster.close()
    best_s, best_d = min(single), min(dist)
    print(json.dumps({
        "grid": f"{a.n}x{a.n}", "tasks": a.tasks, "cores": cores,
        "cpu": platform.processor() or platform.machine(),
        "single_best_s": best_s, "dask_best_s": best_d,
        "overhead_pct": 100 * (best_d / best_s - 1),
        "cpu_overhead_pct": 100 * (min(dist_cpu) / min(single_cpu) - 1),
        "single_all_s": single, "dask_all_s": dist,
        "single_cpu_s": single_cpu, "dask_cpu_s": dist_cpu,
    }))


if __name__ == "__main__":
    main()
