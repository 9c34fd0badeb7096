"""Cost of the full film step: bubbles of 2.8k, 10k, 100k and 1M particles on 1 and 2 threads,
what a step runs, and the validation scenes.

    python benchmarks/bench_step.py --out benchmarks/results/bench_step.json

Each size and thread count runs in its own process (peak memory is that size's own): a soap
bubble with enclosed gas (R = 1 cm at 2.8k, scaled with N at about 27 neighbours, h = 500 nm,
default FilmParameters, the working surfactant concentration), two warm-up steps, then the
median over the timed steps of the wall time per step, split by the stages of
``Simulation.timings``, in us per particle per step. In the same process, on the same surface:
the bare kernel sweep, the thickness sum ``projected_density`` over the neighbour lists (one
kernel evaluation per pair, the cheapest sweep a step has), so ``step_over_sweep`` (the step in
such sweeps) does not depend on the machine. ``bytes_per_particle``: the peak RSS over the
smallest size's at the same thread count, per particle more. The census (``--census-size``, in
a process of its own, since counting slows the step down): per step, the Numba kernels called
from Python, the neighbour sweeps among them and the parallel regions they start
(``benchmarks/_census.py``).
The validation scenes (the particle counts of tests/validation) report steps and wall time per
simulated second at their stable dt.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import sys
import time
from pathlib import Path

from _harness import run_child, write_report

SIZES = (2827, 10_000, 100_000, 1_000_000)
THREADS = (1, 2)
GAMMA0 = 4.1e-6  # mol/m^2: gamma = 0.03 N/m, E = 0.02 N/m with the default linear law


def bubble(count: int):
    from lamella import sample
    from lamella.physics.surfactant import with_concentration

    radius = 0.01 * math.sqrt(count / 2827)  # keeps the validation bubble's R / dx = 15 at 2.8k
    spacing = math.sqrt(4 * math.pi * radius**2 / count)
    return with_concentration(sample.sphere(radius, spacing, 5e-7, seed=0, jitter=0.1), GAMMA0)


def bare_sweep_seconds(sim, repeats: int = 7) -> float:
    """Median wall time of one thickness sum ``projected_density`` over the step's lists."""
    import numpy as np

    from lamella.physics.thickness import projected_density

    surface, state = sim.workspace.surface, sim.state
    args = (surface.neighbors.offsets, surface.neighbors.indices, state.positions,
            np.ones(state.count), state.positions, surface.normals, surface.support_radius,
            surface.kernel.code)
    projected_density(*args)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        projected_density(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def census(count: int, steps: int) -> dict:
    """Per step of the ``count`` bubble: kernels, neighbour sweeps, parallel regions."""
    import _census

    _census.count_parallel_regions()  # before any kernel is loaded
    from lamella.params import FilmParameters
    from lamella.solver import Simulation

    sim = Simulation(bubble(count), FilmParameters(), enclosed="all")
    for _ in range(2):
        sim.step()
    kernels = _census.KernelCensus()
    regions = _census.REGIONS[0]
    for _ in range(steps):
        sim.step()
    return {"particles": sim.state.count, "steps": steps,
            "parallel_regions_per_step": (_census.REGIONS[0] - regions) / steps,
            **kernels.counts(steps)}


def measure(count: int, steps: int, skin: float | None = None) -> dict:
    from lamella.backends.numba.threads import thread_count
    from lamella.params import FilmParameters
    from lamella.solver import STAGES, Simulation

    sim = Simulation(bubble(count), FilmParameters(), enclosed="all")
    if skin is not None:
        sim.neighbor_cache.skin = skin
    for _ in range(2):
        sim.step()
    searches = sim.neighbor_cache.searches
    names = [stage.__name__ for stage in STAGES]
    walls, stages = [], {name: [] for name in names}
    for _ in range(steps):
        before = dict(sim.timings)
        start = time.perf_counter()
        sim.step()
        walls.append(time.perf_counter() - start)
        for name in names:
            stages[name].append(sim.timings[name] - before[name])
    n = sim.state.count
    us = statistics.median(walls) / n * 1e6
    sweep = bare_sweep_seconds(sim)
    return {
        "particles": n,
        "neighbors_per_particle": float(sim.workspace.surface.neighbor_counts.mean()),
        "threads": thread_count(),
        "steps_timed": steps,
        "us_per_particle_step": us,
        "us_per_particle_step_mean": statistics.mean(walls) / n * 1e6,
        "s_per_step": statistics.median(walls),
        "bare_sweep_us_per_particle": sweep / n * 1e6,
        "step_over_sweep": statistics.median(walls) / sweep,
        "neighbor_skin": sim.neighbor_cache.skin,
        "neighbor_searches_in_timed_steps": sim.neighbor_cache.searches - searches,
        "us_per_particle_step_by_stage": {
            name: statistics.median(v) / n * 1e6 for name, v in stages.items()},
        "dt_s": sim.dt,
        "dt_bound": sim.dt_bound,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def validation_scenes(steps: int) -> list[dict]:
    """Steps and wall time per simulated second of the validation scenes (tests/validation)."""
    import numpy as np

    from lamella import sample
    from lamella.params import FilmParameters
    from lamella.physics.air import bubble_added_mass
    from lamella.physics.surfactant import with_concentration
    from lamella.solver import Simulation

    params = FilmParameters()
    square = with_concentration(sample.square(0.01, 2.5e-4, 5e-7), GAMMA0)
    jittered = with_concentration(sample.square(0.01, 2.5e-4, 5e-7, seed=5, jitter=0.2), GAMMA0)
    scenes = {
        "bubble at rest (#4), R = 1 cm": (bubble(2827), params, "all"),
        "flexural wave (#5), 1 cm square": (square, params, ()),
        "l = 2 oscillation without air (#6)": (bubble(2827), params, "all"),
        "l = 2 oscillation with air (#6)": (bubble(2827), params.replace(
            air_added_mass=bubble_added_mass(0.01)), "all"),
        "Marangoni start-up (#7), 1 cm square": (square, params, ()),
        "jittered flat film (regularity)": (jittered, params, ()),
    }
    rows = []
    for name, (state, p, enclosed) in scenes.items():
        sim = Simulation(state, p, enclosed=enclosed)
        sim.step()
        start, t0 = time.perf_counter(), sim.time
        for _ in range(steps):
            sim.step()
        wall, simulated = time.perf_counter() - start, sim.time - t0
        rows.append({
            "scene": name, "particles": sim.state.count, "dt_s": simulated / steps,
            "dt_bound": sim.dt_bound, "steps_per_simulated_s": steps / simulated,
            "wall_s_per_simulated_s": wall / simulated,
            "us_per_particle_step": wall / steps / sim.state.count * 1e6,
        })
        assert np.isfinite(wall)
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, help="write the results here as JSON")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--threads", type=int, nargs="+", default=list(THREADS),
                        help="Numba thread counts to run each size with (NUMBA_NUM_THREADS)")
    parser.add_argument("--census-size", type=int, default=10_000,
                        help="the bubble the census counts kernels in (0: no census)")
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--scene-steps", type=int, default=100)
    parser.add_argument("--skins", type=float, nargs="+",
                        help="neighbour-list skins to compare (fractions of the support "
                             "radius; 0: a fresh search every step); default: the solver's")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)  # child process: one size
    parser.add_argument("--skin", type=float, help=argparse.SUPPRESS)  # child process
    parser.add_argument("--census", action="store_true", help=argparse.SUPPRESS)  # child
    args = parser.parse_args()
    if args.one:
        print(json.dumps(census(args.one, args.steps) if args.census else
                         measure(args.one, args.steps, args.skin)))
        return 0
    results = []
    for count in args.sizes:
        for threads in args.threads:
            for skin in args.skins or [None]:
                extra = () if skin is None else ("--skin", str(skin))
                result = run_child(__file__, count, "--steps", str(args.steps), *extra,
                                   env={"NUMBA_NUM_THREADS": str(threads)})
                results.append(result)
                stages = ", ".join(f"{k} {v:.2f}" for k, v in
                                   result["us_per_particle_step_by_stage"].items())
                print(f"N={result['particles']}, {result['threads']} threads, skin "
                      f"{result['neighbor_skin']}: {result['us_per_particle_step']:.2f} "
                      f"us/particle/step (mean {result['us_per_particle_step_mean']:.2f}; "
                      f"{result['s_per_step']:.3f} s/step = {result['step_over_sweep']:.1f} "
                      f"bare sweeps of {result['bare_sweep_us_per_particle']:.3f} us; "
                      f"{stages}); {result['neighbor_searches_in_timed_steps']} searches; "
                      f"{result['neighbors_per_particle']:.1f} neighbours; peak "
                      f"{result['peak_rss_mib']:.0f} MiB", flush=True)
    for result in results:
        smallest = min((r for r in results if r["threads"] == result["threads"]),
                       key=lambda r: r["particles"])
        extra = result["particles"] - smallest["particles"]
        result["bytes_per_particle"] = ((result["peak_rss_mib"] - smallest["peak_rss_mib"])
                                        * 2**20 / extra if extra else None)
    counted = None
    if args.census_size:
        counted = run_child(__file__, args.census_size, "--steps", str(args.steps), "--census")
        print(f"census, N={counted['particles']}: per step {counted['kernel_calls_per_step']:.1f}"
              f" kernel calls, {counted['neighbor_sweeps_per_step']:.1f} neighbour sweeps, "
              f"{counted['parallel_regions_per_step']:.1f} parallel regions", flush=True)
    scenes = validation_scenes(args.scene_steps)
    for row in scenes:
        print(f"{row['scene']}: N={row['particles']}, dt {row['dt_s']:.3g} s ({row['dt_bound']}),"
              f" {row['steps_per_simulated_s']:.0f} steps and {row['wall_s_per_simulated_s']:.1f}"
              f" s wall per simulated second", flush=True)
    write_report("bench_step", args.out, results=results, census=counted,
                 validation_scenes=scenes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
