"""The SPH thickness's fixed-support bias (issue #12, item 8): h_SPH / h - 1 of sampled films at
rest, by sampling and resolution (docs/design/dynamics.md, Thickness bias).

    python benchmarks/thickness_bias.py --out benchmarks/results/thickness_bias.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from lamella import Simulation, sample
from lamella.physics.surfactant import with_concentration

THICKNESS, CONCENTRATION = 5e-7, 4.1e-6  # m, mol/m^2

CASES = {
    "sphere R/dx 15": lambda: sample.sphere(0.01, 0.01 / 15, THICKNESS),
    "sphere R/dx 25": lambda: sample.sphere(0.01, 0.01 / 25, THICKNESS),
    "sphere R/dx 40": lambda: sample.sphere(0.01, 0.01 / 40, THICKNESS),
    "sphere R/dx 25, jitter 0.2 dx": lambda: sample.sphere(0.01, 0.01 / 25, THICKNESS, seed=1,
                                                          jitter=0.2),
    "square lattice": lambda: sample.square(0.01, 2e-4, THICKNESS),
    "square lattice, jitter 0.2 dx": lambda: sample.square(0.01, 2e-4, THICKNESS, seed=1,
                                                          jitter=0.2),
    "disk rings": lambda: sample.disk(0.005, 1e-4, THICKNESS),
}


def bias(name: str) -> dict:
    """Median, mean and spread of h_SPH / h - 1 over the particles away from any wire."""
    sim = Simulation(with_concentration(CASES[name](), CONCENTRATION))
    x = sim.state.positions
    if name.startswith("sphere"):
        inner = np.ones(sim.state.count, dtype=bool)
    elif name.startswith("disk"):
        inner = np.linalg.norm(x[:, :2], axis=1) < 0.0035
    else:
        inner = np.all(np.abs(x[:, :2]) < 0.0035, axis=1)
    r = sim.workspace.thickness[inner] / THICKNESS - 1.0
    return {"case": name, "particles": int(inner.sum()), "median": float(np.median(r)),
            "mean": float(r.mean()), "std": float(r.std())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    records = []
    for name in CASES:
        records.append(bias(name))
        r = records[-1]
        print(f"{name}: median {r['median']:+.2%}, mean {r['mean']:+.2%}, spread {r['std']:.2%}")
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(records, handle, indent=1)


if __name__ == "__main__":
    main()
