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
(``benchmarks/_census.py``). ``machine_speedup``: what 2 threads gave over 1 on this machine
in the same run, on a loop with no memory traffic and nothing shared (before and after the
sizes), the most the step's own 2-thread speed-up could be here and now.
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


def machine_speedup(rounds: int = 5) -> float:
    """Median over ``rounds`` of t(1 thread) / t(2 threads) for an arithmetic parallel loop."""
    import numba
    import numpy as np

    @numba.njit(parallel=True)
    def arithmetic(n):
        out = np.empty(n)
        for i in numba.prange(n):
            total = 0.0
            for k in range(200):
                total += math.sin(i * 1e-3 + k)
            out[i] = total
        return out

    arithmetic(1000)
    ratios = []
    for _ in range(rounds):
        seconds = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            start = time.perf_counter()
            arithmetic(100_000)
            seconds[threads] = time.perf_counter() - start
        ratios.append(seconds[1] / seconds[2])
    return statistics.median(ratios)


def scene_simulation(name: str, after: float):
    """The preset ``name`` built (relaxed, as ``lamella run`` starts it) and run to ``after`` s
    (a burst: past its rupture)."""
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation

    sim = build_simulation(load_scene(name))
    while sim.time < after:
        sim.step()
    return sim


def census(count: int, steps: int, scene: str | None = None, after: float = 0.0) -> dict:
    """Per step of the ``count`` bubble (or of the preset ``scene`` from ``after`` s on):
    kernels, neighbour sweeps, parallel regions; and the geometry stage's calls per step."""
    import _census

    _census.count_parallel_regions()  # before any kernel is loaded
    sim = scene_simulation(scene, after) if scene else bubble_simulation(count)
    kernels = _census.KernelCensus()
    regions, particles = _census.REGIONS[0], []
    for _ in range(steps):
        sim.step()
        particles.append(sim.state.count)
    counts = kernels.counts(steps)
    return {"scene": scene or f"bubble of {count}", "particles": statistics.median(particles),
            "steps": steps, "parallel_regions_per_step": (_census.REGIONS[0] - regions) / steps,
            # every geometry, the step's own and the topology stage's rebuilds, computes frames
            "geometries_per_step": counts["kernels"].get("geometry.pca_frames",
                                                         {"calls": 0})["calls"],
            **counts}


def timed_steps(sim, steps: int) -> tuple[list[float], float, dict[str, list[float]]]:
    """``steps`` steps of ``sim``: the wall time of each (s), the median particle count, and
    each stage's time per step (s, ``Simulation.timings``)."""
    from lamella.solver import STAGES

    names = [stage.__name__ for stage in STAGES]
    walls, particles, stages = [], [], {name: [] for name in names}
    for _ in range(steps):
        before, start = dict(sim.timings), time.perf_counter()
        sim.step()
        walls.append(time.perf_counter() - start)
        particles.append(sim.state.count)
        for name in names:
            stages[name].append(sim.timings[name] - before[name])
    return walls, statistics.median(particles), stages


def per_particle_us(seconds: list[float], particles: float) -> float:
    """The median of ``seconds`` per particle, us."""
    return statistics.median(seconds) / particles * 1e6


def measure_scene(name: str, after: float, steps: int) -> dict:
    """us per particle-step of the preset ``name`` over ``steps`` steps from ``after`` s on."""
    walls, n, stages = timed_steps(scene_simulation(name, after), steps)
    return {"scene": name, "after_s": after, "steps_timed": steps, "particles": n,
            "us_per_particle_step": per_particle_us(walls, n),
            "us_per_particle_step_by_stage": {k: per_particle_us(v, n)
                                              for k, v in stages.items()}}


def bubble_simulation(count: int, skin: float | None = None):
    """The ``count`` bubble with its gas (the neighbour cache's ``skin`` if given), after two
    warm-up steps (the kernels loaded)."""
    from lamella.params import FilmParameters
    from lamella.solver import Simulation

    sim = Simulation(bubble(count), FilmParameters(), enclosed="all")
    if skin is not None:
        sim.neighbor_cache.skin = skin
    for _ in range(2):
        sim.step()
    return sim


def measure(count: int, steps: int, skin: float | None = None) -> dict:
    from lamella.backends.numba.threads import thread_count

    sim = bubble_simulation(count, skin)
    searches = sim.neighbor_cache.searches
    walls, _, stages = timed_steps(sim, steps)
    n = sim.state.count  # a bubble at rest keeps its particles
    sweep = bare_sweep_seconds(sim)
    return {
        "particles": n,
        "neighbors_per_particle": float(sim.workspace.surface.neighbor_counts.mean()),
        "threads": thread_count(),
        "steps_timed": steps,
        "us_per_particle_step": per_particle_us(walls, n),
        "us_per_particle_step_mean": statistics.mean(walls) / n * 1e6,
        "s_per_step": statistics.median(walls),
        "bare_sweep_us_per_particle": sweep / n * 1e6,
        "step_over_sweep": statistics.median(walls) / sweep,
        "neighbor_skin": sim.neighbor_cache.skin,
        "neighbor_searches_in_timed_steps": sim.neighbor_cache.searches - searches,
        "us_per_particle_step_by_stage": {k: per_particle_us(v, n) for k, v in stages.items()},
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
    parser.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    parser.add_argument("--threads", type=int, nargs="+", default=list(THREADS),
                        help="Numba thread counts to run each size with (NUMBA_NUM_THREADS)")
    parser.add_argument("--census-size", type=int, default=10_000,
                        help="the bubble the census counts kernels in (0: no census)")
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--scene-steps", type=int, default=100)
    parser.add_argument("--burst", default="bubble_burst",
                        help="a preset timed (its steps per particle against the intact bubble "
                             "of its size) and counted past its rupture ('': none)")
    parser.add_argument("--burst-after", type=float, default=1e-3,
                        help="when the burst's timed steps start, s")
    parser.add_argument("--skins", type=float, nargs="+",
                        help="neighbour-list skins to compare (fractions of the support "
                             "radius; 0: a fresh search every step); default: the solver's")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)  # child process: one size
    parser.add_argument("--skin", type=float, help=argparse.SUPPRESS)  # child process
    parser.add_argument("--census", action="store_true", help=argparse.SUPPRESS)  # child
    parser.add_argument("--machine", action="store_true", help=argparse.SUPPRESS)  # child
    parser.add_argument("--scene", help=argparse.SUPPRESS)  # child: a preset
    parser.add_argument("--after", type=float, default=0.0, help=argparse.SUPPRESS)  # child
    args = parser.parse_args()
    if args.one:
        if args.machine:
            result = {"machine_speedup": machine_speedup()}
        elif args.census:
            result = census(args.one, args.steps, args.scene, args.after)
        elif args.scene:
            result = measure_scene(args.scene, args.after, args.steps)
        else:
            result = measure(args.one, args.steps, args.skin)
        print(json.dumps(result))
        return 0
    speedups = [run_child(__file__, 1, "--machine", env={"NUMBA_NUM_THREADS": "2"})]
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
    speedups.append(run_child(__file__, 1, "--machine", env={"NUMBA_NUM_THREADS": "2"}))
    machine = {"before": speedups[0]["machine_speedup"], "after": speedups[1]["machine_speedup"]}
    print(f"this machine's 2-thread speed-up on arithmetic: {machine['before']:.2f} before, "
          f"{machine['after']:.2f} after", flush=True)
    for result in results:
        smallest = min((r for r in results if r["threads"] == result["threads"]),
                       key=lambda r: r["particles"])
        extra = result["particles"] - smallest["particles"]
        result["bytes_per_particle"] = ((result["peak_rss_mib"] - smallest["peak_rss_mib"])
                                        * 2**20 / extra if extra else None)
    step_speedup = {}  # particles -> the 1-thread step over the 2-thread step
    for count in {r["particles"] for r in results}:
        by_threads = {r["threads"]: r["s_per_step"] for r in results if r["particles"] == count}
        if 1 in by_threads and 2 in by_threads:
            step_speedup[count] = by_threads[1] / by_threads[2]
            print(f"N={count}: the step on 2 threads is {step_speedup[count]:.2f} x faster than"
                  f" on 1", flush=True)
    counted = None
    if args.census_size:
        counted = run_child(__file__, args.census_size, "--steps", str(args.steps), "--census")
        print(f"census, N={counted['particles']}: per step {counted['kernel_calls_per_step']:.1f}"
              f" kernel calls, {counted['neighbor_sweeps_per_step']:.1f} neighbour sweeps, "
              f"{counted['parallel_regions_per_step']:.1f} parallel regions", flush=True)
    burst = None
    if args.burst:
        extra = ("--scene", args.burst, "--after", str(args.burst_after))
        burst = {"timed": run_child(__file__, 1, "--steps", str(args.scene_steps), *extra),
                 "census": run_child(__file__, 1, "--steps", str(args.scene_steps), "--census",
                                     *extra)}
        burst["timed"]["intact_bubble"] = intact = run_child(
            __file__, round(burst["timed"]["particles"]), "--steps", str(args.scene_steps))
        burst["over_intact_per_particle"] = (burst["timed"]["us_per_particle_step"]
                                             / intact["us_per_particle_step"])
        print(f"{args.burst} after {args.burst_after} s: {burst['timed']['particles']:.0f} "
              f"particles, {burst['timed']['us_per_particle_step']:.2f} us/particle/step = "
              f"{burst['over_intact_per_particle']:.2f} x an intact bubble of that size; "
              f"{burst['census']['geometries_per_step']:.2f} geometries, "
              f"{burst['census']['neighbor_sweeps_per_step']:.1f} neighbour sweeps per step",
              flush=True)
    scenes = validation_scenes(args.scene_steps)
    for row in scenes:
        print(f"{row['scene']}: N={row['particles']}, dt {row['dt_s']:.3g} s ({row['dt_bound']}),"
              f" {row['steps_per_simulated_s']:.0f} steps and {row['wall_s_per_simulated_s']:.1f}"
              f" s wall per simulated second", flush=True)
    write_report("bench_step", args.out, machine_speedup=machine,
                 step_speedup=step_speedup, results=results, census=counted, burst=burst,
                 validation_scenes=scenes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
