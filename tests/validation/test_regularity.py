"""Particle regularity over long runs (PHYSICS.md 3d): a disordered flat film returns to order and
an oscillating bubble does not cluster, over 5000 steps at the default Courant number. (The bubble
at rest is in test_bubble_at_rest.py.)"""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS, THICKNESS, l2_amplitude, soap_bubble
from scipy.spatial import cKDTree

from lamella import sample
from lamella.physics.surfactant import with_concentration
from lamella.solver import Simulation
from lamella.state import ParticleFlag

pytestmark = pytest.mark.slow

STEPS = 5000


def min_pair_distance(positions):
    return float(cKDTree(positions).query(positions, 2)[0][:, 1].min())


def test_jittered_flat_film_stays_regular():
    side, spacing = 0.01, 2.5e-4
    state = with_concentration(sample.square(side, spacing, THICKNESS, seed=5, jitter=0.2),
                               GAMMA0)
    sim = Simulation(state, PARAMS)
    free = ~state.has_flag(ParticleFlag.RIM)
    spread0 = float(np.std(sim.workspace.thickness[free]) / np.mean(sim.workspace.thickness))
    closest, spreads, speeds = [], [], []
    for step in range(STEPS):
        sim.step()
        if step % 100 == 99:
            h = sim.workspace.thickness[free]
            closest.append(min_pair_distance(sim.state.positions) / spacing)
            spreads.append(float(np.std(h) / np.mean(h)))
            speeds.append(sim.diagnostics()["max_speed"])
    quarter = len(speeds) // 4
    print(f"\njittered flat film (0.2 dx), N = {state.count}, {STEPS} steps, "
          f"{sim.time * 1e3:.1f} ms, dt by {sim.dt_bound}: min pair distance "
          f"{min_pair_distance(state.positions) / spacing:.2f} -> min over the run "
          f"{min(closest):.2f} dx (band >= 0.5), thickness spread {spread0:.2%} -> "
          f"{spreads[-1]:.2%}, max speed first quarter {max(speeds[:quarter]):.3g} m/s, last "
          f"quarter {max(speeds[-quarter:]):.3g} m/s")
    assert min(closest) >= 0.5
    assert max(spreads[-quarter:]) <= spread0
    assert max(speeds[-quarter:]) < max(speeds[:quarter])


def test_oscillating_bubble_does_not_cluster():
    state = soap_bubble()
    radius, spacing = 0.01, state.spacing
    z = state.positions[:, 2] / radius
    state.positions *= (1 + 0.02 * 0.5 * (3 * z * z - 1))[:, None]  # 2 % l = 2 displacement
    sim = Simulation(state, PARAMS, enclosed="all")
    closest, amplitudes = [], []
    for step in range(STEPS):
        sim.step()
        amplitudes.append(abs(l2_amplitude(sim.state.positions)[1]))
        if step % 100 == 99:
            closest.append(min_pair_distance(sim.state.positions) / spacing)
    window = STEPS // 10
    kept = max(amplitudes[-window:]) / max(amplitudes[:window])
    print(f"\noscillating bubble (l = 2, 2 %), N = {state.count}, {STEPS} steps, "
          f"{sim.time * 1e3:.1f} ms, dt by {sim.dt_bound}: min pair distance over the run "
          f"{min(closest):.2f} dx (band >= 0.5); l = 2 envelope kept {kept:.0%}")
    assert min(closest) >= 0.5
    assert 0.5 < kept < 1.5  # neither damped away nor growing
