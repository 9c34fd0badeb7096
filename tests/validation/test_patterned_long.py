"""A patterned film over a long run (issue #15): a bubble started from thickness noise and seeded
vortices, on a radius, thickness and resolution no preset uses, for 10^4 steps. The initial
conditions must not break what the physics keeps: liquid and surfactant exact, every particle
keeping its id, the gas at its pressure, no blow-up. Its kinetic energy is not asserted: it
grows (here 30x in 0.54 s), and so does that of the same bubble started uniform and at rest
(170x in 3000 steps, measured): the scheme's energy drift of issue #12 item 2, not these
initial conditions."""

import numpy as np
import pytest

from lamella.scene import load_scene
from lamella.scene.builders import build_simulation

pytestmark = pytest.mark.slow

RADIUS, STEPS = 0.007, 10_000  # m


def test_a_noisy_swirling_bubble_keeps_liquid_ids_and_pressure_for_10k_steps():
    scene = load_scene("oscillating_bubble", {
        "geometry.radius": RADIUS, "geometry.spacing": RADIUS / 9,
        "geometry.perturbation": {"kind": "none"}, "film.thickness": 7e-7,
        "film.thickness_noise": {"amplitude": 0.4, "correlation_length": 2e-3, "seed": 11},
        "film.random_vortices": {"count": 8, "radius": 1.6e-3, "circulation": 1e-4,
                                 "seed": 11}})
    sim = build_simulation(scene)
    start = sim.diagnostics()
    ids = np.sort(sim.state.ids)
    speed0 = float(np.linalg.norm(sim.state.velocities, axis=1).max())
    pressures = []
    for step in range(STEPS):
        sim.step()
        if step % 500 == 499:
            pressures.append(sim.gas[0].pressure_excess)
    end = sim.diagnostics()
    speed = float(np.linalg.norm(sim.state.velocities, axis=1).max())
    drift = max(abs(p / start["gas_pressure_excess"][0] - 1.0) for p in pressures)
    print(f"{sim.state.count} particles, {STEPS} steps, t = {sim.time:.4f} s: liquid "
          f"{end['liquid_volume'] / start['liquid_volume'] - 1:+.1e}, surfactant "
          f"{end['surfactant_amount'] / start['surfactant_amount'] - 1:+.1e}, gas pressure "
          f"drift at most {drift:.2e} (band 5e-3), max speed {speed0:.2e} -> {speed:.2e} m/s, "
          f"kinetic energy {start['kinetic_energy']:.2e} -> {end['kinetic_energy']:.2e} J, "
          f"thickness {end['min_thickness']:.2e}-{end['max_thickness']:.2e} m")
    assert end["liquid_volume"] == pytest.approx(start["liquid_volume"], rel=1e-12)
    assert end["surfactant_amount"] == pytest.approx(start["surfactant_amount"], rel=1e-12)
    assert end["droplet_count"] == 0
    np.testing.assert_array_equal(np.sort(sim.state.ids), ids)
    assert drift < 5e-3
    assert speed < 1.0  # m/s: a blow-up guard (a rim retracts at ~10 m/s; this film at rest)
