"""What the paper-quality presets cost on this machine: each one built and stepped for a few
steps, and its whole run's wall time projected from them.

    python benchmarks/paper_presets.py --out benchmarks/results/paper_presets.json [NAME ...]

For each preset of ``lamella scenes --quality paper``: the particle count, the time to build the
simulation (sampling, first geometry), the median wall time of ``--steps`` steps after two warm-up
steps (Numba's default threads: both cores here), the stable dt at t = 0 and the projected wall
time of the run, duration / dt x the step's time. The projection leaves out output (frames,
meshes, checkpoints: 9-44 % of a preset run's wall time, ``bench_presets.py``) and assumes the
initial dt holds (a burst or a drip lowers it: the advection and force bounds). The preset
headers quote these figures.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from _harness import write_report


def measure(name: str, steps: int) -> dict:
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation

    scene = load_scene(name, quality="paper")
    start = time.perf_counter()
    sim = build_simulation(scene)
    built = time.perf_counter() - start
    dt, bound = sim.stable_dt()
    for _ in range(2):
        sim.step()
    times = []
    for _ in range(steps):
        start = time.perf_counter()
        sim.step()
        times.append(time.perf_counter() - start)
    step = statistics.median(times)
    duration = scene.output.frames * scene.output.frame_time + scene.solver.relax_time
    total_steps = duration / dt
    return {"name": name, "particles": sim.state.count, "s_build": built, "s_per_step": step,
            "us_per_particle_step": 1e6 * step / sim.state.count, "dt": dt, "dt_bound": bound,
            "simulated_s": duration, "steps": total_steps,
            "projected_wall_h": total_steps * step / 3600.0}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("names", nargs="*")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--steps", type=int, default=5)
    args = parser.parse_args()
    from lamella.scene import preset_names

    results = []
    for name in args.names or preset_names("paper"):
        r = measure(name, args.steps)
        results.append(r)
        print(f"{name}: {r['particles']} particles, built in {r['s_build']:.1f} s, "
              f"{r['s_per_step']:.3f} s per step ({r['us_per_particle_step']:.2f} us per "
              f"particle-step), dt {r['dt']:.3g} s ({r['dt_bound']}), {r['steps']:.0f} steps for "
              f"{r['simulated_s']:.3g} s: about {r['projected_wall_h']:.2f} h", flush=True)
    write_report("paper_presets", args.out, results=results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
