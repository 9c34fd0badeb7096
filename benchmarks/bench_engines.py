"""The engines a sweep could run on, measured on what a sweep asks of them: the time to start
(until the first trivial task has come back), the overhead per task (many trivial tasks, one
after another and all at once, per task) and the time to shut down.

    python benchmarks/bench_engines.py --out benchmarks/results/bench_engines.json

Candidates (each skipped with a note if its package is not installed): the standard library's
process pool (``concurrent.futures.ProcessPoolExecutor``, spawn; no engine, the floor), Dask's
``distributed`` with a ``LocalCluster`` of processes (one worker per core, one thread each), and
Ray (``ray.init`` of a local head). The script needs neither lamella nor Numba, so it runs in any
environment that has the candidate (Ray was measured from a throw-away virtual environment:
``python -m venv /tmp/ray-venv && /tmp/ray-venv/bin/pip install ray``, then this script with
that Python and ``--only ray``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

TASKS = 200


def trivial(x: int) -> int:
    return x + 1


def measure_pool(workers: int) -> dict:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, wait

    start = time.perf_counter()
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    pool.submit(trivial, 0).result()
    startup = time.perf_counter() - start
    start = time.perf_counter()
    for k in range(TASKS):
        pool.submit(trivial, k).result()
    serial = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    wait([pool.submit(trivial, k) for k in range(TASKS)])
    batch = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    pool.shutdown()
    return {"startup_s": startup, "round_trip_s": serial, "batch_per_task_s": batch,
            "shutdown_s": time.perf_counter() - start}


def measure_dask(workers: int) -> dict:
    import dask
    from distributed import Client, LocalCluster, wait

    start = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    client.submit(trivial, 0, pure=False).result()
    startup = time.perf_counter() - start
    start = time.perf_counter()
    for k in range(TASKS):
        client.submit(trivial, k, pure=False).result()
    serial = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    wait([client.submit(trivial, k, pure=False) for k in range(TASKS)])
    batch = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    client.close()
    cluster.close()
    return {"version": dask.__version__, "startup_s": startup, "round_trip_s": serial,
            "batch_per_task_s": batch, "shutdown_s": time.perf_counter() - start}


def measure_ray(workers: int) -> dict:
    import ray

    start = time.perf_counter()
    ray.init(num_cpus=workers, include_dashboard=False, logging_level="ERROR")
    remote = ray.remote(trivial)
    ray.get(remote.remote(0))
    startup = time.perf_counter() - start
    start = time.perf_counter()
    for k in range(TASKS):
        ray.get(remote.remote(k))
    serial = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    ray.get([remote.remote(k) for k in range(TASKS)])
    batch = (time.perf_counter() - start) / TASKS
    start = time.perf_counter()
    ray.shutdown()
    return {"version": ray.__version__, "startup_s": startup, "round_trip_s": serial,
            "batch_per_task_s": batch, "shutdown_s": time.perf_counter() - start}


CANDIDATES = {"process_pool": measure_pool, "dask_distributed": measure_dask, "ray": measure_ray}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--only", nargs="*", choices=list(CANDIDATES))
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    results = {}
    for name in args.only or CANDIDATES:
        runs = []
        for _ in range(args.repeats):
            try:
                runs.append(CANDIDATES[name](args.workers))
            except ImportError as exc:
                runs = [{"skipped": f"not installed ({exc})"}]
                break
        results[name] = runs
        print(name, json.dumps(runs), file=sys.stderr)
    report = {"benchmark": "bench_engines",
              "command": "python benchmarks/bench_engines.py " + " ".join(sys.argv[1:]),
              "date": time.strftime("%Y-%m-%d"), "tasks": TASKS, "workers": args.workers,
              "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                          "python": platform.python_version()},
              "results": results}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
