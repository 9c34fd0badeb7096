"""The step's median time with 1 and 2 Numba threads, spinning (OMP_WAIT_POLICY=ACTIVE) or
sleeping (PASSIVE, lamella's default) OpenMP workers, on a quiet machine and with ``--load`` busy
processes beside it (issue #13, item 2; docs/design/runs.md, Threads). Each case runs in its own
process, because the OpenMP runtime reads the policy once. JSON lines to stdout and ``--out``.

    python benchmarks/threads_under_load.py --scene oscillating_bubble --load 2
    python benchmarks/threads_under_load.py --sizes 300 1000 3000 --steps 60
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CASE = """
import json, statistics, sys, time
if sys.argv[1].isdigit():  # a bubble of that many particles with its gas (bench_step's)
    sys.path.insert(0, sys.argv[3])
    from bench_step import bubble
    from lamella.params import FilmParameters
    from lamella.solver import Simulation
    sim = Simulation(bubble(int(sys.argv[1])), FilmParameters(), enclosed="all")
else:
    from lamella.scene import load_scene
    from lamella.scene.builders import prepare_simulation
    sim = prepare_simulation(load_scene(sys.argv[1]))
for _ in range(10):
    sim.step()
times = []
for _ in range(int(sys.argv[2])):
    start = time.perf_counter()
    sim.step()
    times.append(time.perf_counter() - start)
print(json.dumps({"particles": sim.state.count, "median_ms": 1e3 * statistics.median(times)}))
"""


def case(scene: str, steps: int, threads: int, policy: str) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), OMP_WAIT_POLICY=policy)
    done = subprocess.run([sys.executable, "-c", CASE, scene, str(steps),
                           os.path.dirname(os.path.abspath(__file__))], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="oscillating_bubble")
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--load", type=int, default=2, help="busy processes beside the runs")
    parser.add_argument("--sizes", type=int, nargs="*", help="instead: 1 against 2 threads "
                        "(passive) on a quiet machine for bubbles of these particle counts")
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    records = []
    if args.sizes:
        for count in args.sizes:
            for threads in (1, 2):
                record = {"bubble_particles": count, "threads": threads,
                          **case(str(count), args.steps, threads, "PASSIVE")}
                print(json.dumps(record), flush=True)
                records.append(record)
        if args.out:
            with open(args.out, "w") as handle:
                json.dump(records, handle, indent=1)
        return
    for load in (0, args.load):
        busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                for _ in range(load)]
        try:
            for threads, policy in ((1, "PASSIVE"), (2, "ACTIVE"), (2, "PASSIVE")):
                record = {"scene": args.scene, "load": load, "threads": threads,
                          "wait_policy": policy, **case(args.scene, args.steps, threads, policy)}
                print(json.dumps(record), flush=True)
                records.append(record)
        finally:
            for process in busy:
                process.kill()
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(records, handle, indent=1)


if __name__ == "__main__":
    main()
