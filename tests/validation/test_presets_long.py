"""Every preset runs to twice its default length (issue #12): no blow-up, liquid volume and
surfactant of film + droplets exact (1e-12), no gas held by a film with a free edge (a hole),
and the bubble at rest at its Laplace pressure 2 <gamma kappa> (0.5 %). The same check at any
length from the command line, with a JSON record:

    python tests/validation/test_presets_long.py --factor 5 --out results.json

(the issue #12 note quotes the 5x run)."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import pytest

from lamella.scene import load_scene, preset_names
from lamella.scene.builders import build_simulation

pytestmark = pytest.mark.slow


def run_preset(name: str, factor: float) -> dict:
    """Run preset ``name`` for ``factor`` times its frames x frame time; the measured record."""
    scene = load_scene(name)
    sim = build_simulation(scene)
    before = sim.diagnostics()
    start = time.perf_counter()
    held_open = False  # a film with a free edge (a hole) that still holds its gas, at a frame
    for _ in range(round(factor * scene.output.frames)):
        sim.advance(scene.output.frame_time)
        held_open |= any(bool((sim.workspace.edge_weight[g.particles] > 0.5).any())
                         for g in sim.gas)
    wall = time.perf_counter() - start
    after = sim.diagnostics()
    record = {"preset": name, "factor": factor, "time": sim.time, "steps": sim.steps,
              "particles": sim.state.count, "droplets": sim.droplets.count, "wall_s": wall,
              "max_speed": after["max_speed"]}
    for key in ("liquid_volume", "surfactant_amount"):
        droplet = "droplet_" + key.replace("liquid_", "")
        total0, total1 = before[key] + before[droplet], after[key] + after[droplet]
        record[f"{key}_error"] = abs(total1 - total0) / total0 if total0 else abs(total1)
    record["gas_held_by_an_open_film"] = held_open
    if sim.gas and not sim.film_gone:
        ws, idx = sim.workspace, sim.gas[0].particles
        area = ws.areas[idx]
        laplace = float(np.sum(2 * ws.surface_tension[idx] * ws.mean_curvature[idx] * area)
                        / area.sum())
        record["gas_pressure_over_laplace"] = sim.gas[0].pressure_excess / laplace
    return record


@pytest.mark.parametrize("name", preset_names())
def test_preset_runs_to_twice_its_length(name):
    record = run_preset(name, 2.0)
    print(f"\n{name} x2: {record['steps']} steps to {record['time'] * 1e3:.1f} ms in "
          f"{record['wall_s']:.0f} s, {record['particles']} particles, {record['droplets']} "
          f"droplets, max speed {record['max_speed']:.3g} m/s; volume error "
          f"{record['liquid_volume_error']:.1e}, surfactant error "
          f"{record['surfactant_amount_error']:.1e} (band 1e-12)"
          + (f"; gas pressure / 2 <gamma kappa> = {record['gas_pressure_over_laplace']:.4f}"
             if "gas_pressure_over_laplace" in record else ""))
    assert record["liquid_volume_error"] <= 1e-12
    assert record["surfactant_amount_error"] <= 1e-12
    assert not record["gas_held_by_an_open_film"]  # a hole (a free edge) lets the gas out
    if name == "validation_bubble_at_rest":
        assert abs(record["gas_pressure_over_laplace"] - 1.0) < 0.005


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--factor", type=float, default=5.0, help="times the default length")
    parser.add_argument("--out", help="JSON file of the records")
    parser.add_argument("presets", nargs="*", help="presets (default: all)")
    args = parser.parse_args(argv)
    records = []
    for name in args.presets or preset_names():
        try:
            records.append(run_preset(name, args.factor))
        except Exception as exc:  # a record of every failure
            records.append({"preset": name, "factor": args.factor, "error": repr(exc)})
        print(json.dumps(records[-1]), flush=True)
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(records, handle, indent=1)
    return 1 if any("error" in r for r in records) else 0


if __name__ == "__main__":
    sys.exit(main())
