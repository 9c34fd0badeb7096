"""Scale check of ``lamella sweep`` on this machine: a sweep of 8 small cases on the embedded
local engine (one worker per core, one Numba thread each), its wall time against the ideal, the
sum of the cases' single-run CPU times over the cores.

    python benchmarks/bench_sweep.py --out benchmarks/results/bench_sweep.json

The cases: the 800-particle ``oscillating_bubble`` (spacing 1.25 mm), 120 frames of 0.5 ms, no
USD or mesh, at 8 film thicknesses. Each single run is timed alone, in its own process with
``NUMBA_NUM_THREADS=1``: the CPU time (user + system, ``time.process_time``) of
``lamella.run`` for the case, which builds, steps and writes it (imports and Numba's cache
loading excluded: a sweep worker pays them once, not per case). The sweep's wall time is
everything ``lamella.sweep`` does: validating the cases, starting the pool, the workers'
imports, the runs, the summaries and the table. Target (issue #18): within 1.3 x the ideal.
On a machine that other processes load, the single runs' wall times exceed their CPU times;
the report also gives the ratio to the single runs' wall times over the cores (measured under
the same load) and the load average before and after the sweep. And the machine's own
concurrency: the same single runs ``cores`` at a time as independent processes (what
``xargs -P 2`` would do, each paying its imports), their total wall time and how much slower
each run is than alone; and the sweep's overhead: its wall time less the sum of its cases'
wall times (inside the workers) over the cores (the pool's start, the workers' imports, the
checks of the cases, the table, and the tail of unequal cases).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import run_child, write_report

SWEEP = """schema_version = 1

[sweep]
name = "bench_sweep"
scene = "oscillating_bubble"
frames = {frames}

[set]
"output.frame_time" = 5e-4
"output.usd" = false
"output.mesh" = false
"geometry.spacing" = 1.25e-3

[vary.grid]
"film.thickness" = {{ start = 3e-7, stop = 1e-6, num = {cases} }}

[record.pressure]
series = "gas_pressure_excess[0]"
stat = "last"
unit = "Pa"
"""


def one(index: int, sweep_file: str) -> dict:
    """Case ``index`` of the sweep alone, in this process: CPU and wall time of its run."""
    from lamella.runner import run
    from lamella.scene import load_scene
    from lamella.sweeps import load_sweep

    spec, cases, scene = load_sweep(sweep_file)
    loaded = load_scene(scene, {**spec.set, **cases[index]}, spec.sweep.quality)
    with tempfile.TemporaryDirectory() as folder:
        cpu, wall = time.process_time(), time.perf_counter()
        run(loaded, Path(folder) / "run", spec.sweep.frames)
        return {"case": index, "cpu_s": time.process_time() - cpu,
                "wall_s": time.perf_counter() - wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--cases", type=int, default=8)
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)
    parser.add_argument("sweep_file", nargs="?", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(one(args.one, args.sweep_file)))
        return
    import lamella

    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        sweep_file = Path(tmp) / "bench_sweep.toml"
        sweep_file.write_text(SWEEP.format(frames=args.frames, cases=args.cases))
        # warm Numba's cache on disk first (neither measurement should pay a compilation)
        run_child(__file__, 0, str(sweep_file), env={"NUMBA_NUM_THREADS": "1"})
        singles = [run_child(__file__, k, str(sweep_file), env={"NUMBA_NUM_THREADS": "1"})
                   for k in range(args.cases)]
        # the machine's own concurrency: the same single runs two at a time, as independent
        # processes (what `xargs -P 2` would do), each timed as above
        pairs, start = [], time.perf_counter()
        for k in range(0, args.cases, cores):
            children = [subprocess.Popen(
                [sys.executable, __file__, "--one", str(j), str(sweep_file)],
                stdout=subprocess.PIPE, text=True, env={**os.environ, "NUMBA_NUM_THREADS": "1"})
                for j in range(k, min(k + cores, args.cases))]
            pairs += [json.loads(c.communicate()[0].strip().splitlines()[-1]) for c in children]
        pairs_wall = time.perf_counter() - start
        load_before = os.getloadavg()
        start = time.perf_counter()
        result = lamella.sweep(sweep_file, Path(tmp) / "sweep")
        wall = time.perf_counter() - start
        load_after = os.getloadavg()
    assert result.complete == args.cases, [r["error"] for r in result.rows]
    cpu = sum(s["cpu_s"] for s in singles)
    ideal = cpu / cores
    single_wall = sum(s["wall_s"] for s in singles)
    report = write_report(
        "bench_sweep", args.out, cases=args.cases, frames=args.frames, cores=cores,
        single_runs=singles, sum_single_cpu_s=cpu, ideal_wall_s=ideal, sweep_wall_s=wall,
        ratio_to_ideal=wall / ideal, target_ratio=1.3,
        sum_single_wall_s=single_wall, ratio_to_single_walls_over_cores=wall / (
            single_wall / cores),
        concurrent_runs=pairs, concurrent_runs_wall_s=pairs_wall,
        concurrent_slowdown=sum(p["wall_s"] for p in pairs) / single_wall,
        ratio_to_concurrent_runs=wall / pairs_wall,
        sweep_overhead_s=wall - sum(r["wall_s"] for r in result.rows) / cores,
        case_wall_s_in_sweep=[r["wall_s"] for r in result.rows],
        load_average_before_after=[load_before, load_after])
    print(json.dumps(report, indent=1))
    print(f"sweep of {args.cases} cases: {wall:.1f} s wall; ideal {ideal:.1f} s (sum of single "
          f"CPU {cpu:.1f} s / {cores} cores): ratio {wall / ideal:.2f} (target 1.3); the same "
          f"runs {cores} at a time as separate processes: {pairs_wall:.1f} s (each run "
          f"{report['concurrent_slowdown']:.2f} x slower than alone), sweep / that "
          f"{wall / pairs_wall:.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
