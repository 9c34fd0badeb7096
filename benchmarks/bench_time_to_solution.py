"""Time to solution: wall seconds per simulated millisecond of a 40k-particle, 1 cm soap bubble
with air (issue #13, item 6; the target: one simulated second in at most 30 minutes on 2 cores).

    python benchmarks/bench_time_to_solution.py --out benchmarks/results/bench_time_to_solution.json

The bubble: R = 1 cm, 40,000 particles (jitter 0.1), h = 500 nm, default FilmParameters with the
air's added mass of a 1 cm bubble, the working surfactant concentration, its gas enclosed. Two
warm-up steps (the kernels load), then ``--ms`` simulated milliseconds, each one ``advance``
(equal steps at the stable dt) timed whole: everything a run does but write files. Reports the
wall time of each, their median, the steps per simulated second and the minutes one simulated
second would take at that rate.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

from _harness import write_report

GAMMA0 = 4.1e-6  # mol/m^2, as in bench_step.py


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, help="write the results here as JSON")
    parser.add_argument("--particles", type=int, default=40_000)
    parser.add_argument("--radius", type=float, default=0.01, help="bubble radius, m")
    parser.add_argument("--ms", type=int, default=3, help="simulated milliseconds to time")
    args = parser.parse_args()

    from lamella import sample
    from lamella.backends.numba.threads import thread_count
    from lamella.params import FilmParameters
    from lamella.physics.air import bubble_added_mass
    from lamella.physics.surfactant import with_concentration
    from lamella.solver import Simulation

    spacing = math.sqrt(4 * math.pi * args.radius**2 / args.particles)
    state = with_concentration(sample.sphere(args.radius, spacing, 5e-7, seed=0, jitter=0.1),
                               GAMMA0)
    params = FilmParameters().replace(air_added_mass=bubble_added_mass(args.radius))
    sim = Simulation(state, params, enclosed="all")
    for _ in range(2):
        sim.step()
    bound = sim.dt_bound  # what sets the stable dt (the last step of an advance: "frame end")
    walls, steps = [], []
    for _ in range(args.ms):
        before, start = sim.steps, time.perf_counter()
        sim.advance(1e-3)
        walls.append(time.perf_counter() - start)
        steps.append(sim.steps - before)
        print(f"1 simulated ms: {steps[-1]} steps in {walls[-1]:.2f} s", flush=True)
    median = statistics.median(walls)
    result = {
        "particles": sim.state.count, "radius_m": args.radius, "threads": thread_count(),
        "dt_s": 1e-3 / statistics.median(steps), "dt_bound": bound,
        "steps_per_simulated_s": statistics.median(steps) * 1e3,
        "wall_s_per_simulated_ms": median, "wall_s_each_ms": walls,
        "minutes_per_simulated_s": median * 1e3 / 60,
        "us_per_particle_step": median / statistics.median(steps) / sim.state.count * 1e6,
    }
    print(f"N={result['particles']}, {result['threads']} threads, dt {result['dt_s']:.3g} s "
          f"({result['dt_bound']}): {median:.2f} s wall per simulated ms (median of {args.ms}),"
          f" so {result['minutes_per_simulated_s']:.0f} min per simulated second; "
          f"{result['us_per_particle_step']:.2f} us per particle-step")
    write_report("bench_time_to_solution", args.out, result=result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
