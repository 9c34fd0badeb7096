"""Step cost of this tree against another commit, side by side on one machine.

Each tree's own ``benchmarks/bench_step.py --one N`` runs in turn (the other commit extracted with
``git archive`` into a temporary folder and put first on PYTHONPATH), alternating which tree goes
first from round to round, so that a machine that slows down or speeds up during the comparison
weighs on both alike. Prints and writes (``--out``, JSON) the median us per particle-step of each
tree and size, and their ratio.

    python benchmarks/bench_compare.py 2dd466e --sizes 10000 100000 --rounds 3 --threads 1
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def one(tree: Path, count: int, steps: int, env: dict) -> float:
    """us per particle-step of ``tree``'s bench_step.py at ``count`` particles."""
    out = subprocess.run([sys.executable, str(tree / "benchmarks" / "bench_step.py"), "--one",
                          str(count), "--steps", str(steps)], env=env, cwd=tempfile.gettempdir(),
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])["us_per_particle_step"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("base", help="the commit to compare with (e.g. 2dd466e)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--rounds", type=int, default=3, help="runs per tree and order")
    parser.add_argument("--steps", type=int, default=9)
    parser.add_argument("--threads", type=int, default=1, help="NUMBA_NUM_THREADS")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        base = Path(folder)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.base],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
        env = {**os.environ, "NUMBA_NUM_THREADS": str(args.threads)}
        trees = {"base": (base, {**env, "PYTHONPATH": str(base / "src")}),
                 "this": (ROOT, {**env, "PYTHONPATH": str(ROOT / "src")})}
        times: dict[str, dict[int, list[float]]] = {t: {n: [] for n in args.sizes} for t in trees}
        for round_ in range(2 * args.rounds):
            order = list(trees) if round_ % 2 == 0 else list(reversed(trees))
            for count in args.sizes:
                for name in order:
                    tree, tree_env = trees[name]
                    times[name][count].append(one(tree, count, args.steps, tree_env))
    rows = []
    for count in args.sizes:
        before = statistics.median(times["base"][count])
        after = statistics.median(times["this"][count])
        rows.append({"particles": count, "base_us": before, "this_us": after,
                     "ratio": after / before, "runs": {k: times[k][count] for k in trees}})
        print(f"N={count}: {args.base} {before:.3f} us, this tree {after:.3f} us per "
              f"particle-step (median of {2 * args.rounds}); ratio {after / before:.3f}")
    if args.out:
        args.out.write_text(json.dumps({"base": args.base, "threads": args.threads,
                                        "steps": args.steps, "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
