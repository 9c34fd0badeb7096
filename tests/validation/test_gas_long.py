"""The enclosed gas holds its pressure over a long run (issue #12, item 3): a ringing bubble with
air, 10^4 steps, on a radius and resolution no preset uses. Before, the gas volume came from the
SPH areas, whose sum drifts as the particles rearrange (2.5e-5), and the excess pressure of the
oscillating_bubble preset fell 2.1 % by 0.3 s; the volume now comes from the film's mesh
(``physics.gas``)."""

import numpy as np
import pytest
from conftest import PARAMS, soap_bubble

from lamella import Simulation
from lamella.physics.air import bubble_added_mass

pytestmark = pytest.mark.slow

RADIUS, STEPS = 0.008, 10_000  # m


def test_ringing_bubble_with_air_holds_its_gas_pressure():
    state = soap_bubble(radius=RADIUS, spacing=RADIUS / 10)
    z = state.positions[:, 2] / RADIUS
    state.positions *= (1 + 0.02 * 0.5 * (3 * z * z - 1))[:, None]  # 2 % l = 2 displacement
    params = PARAMS.replace(air_added_mass=bubble_added_mass(RADIUS))
    sim = Simulation(state, params, enclosed="all")
    start = sim.gas[0].pressure_excess
    pressures, laplace, model = [], [], []
    for step in range(STEPS):
        sim.step()
        if step % 100 == 99:
            x = sim.state.positions
            radius = np.linalg.norm(x - x.mean(axis=0), axis=1).mean()
            pressures.append(sim.gas[0].pressure_excess)
            ws = sim.workspace
            laplace.append(4.0 * float(ws.surface_tension.mean()) / radius)
            model.append(float(np.sum(2 * ws.surface_tension * ws.mean_curvature * ws.areas)
                               / ws.areas.sum()))
    pressures, laplace = np.array(pressures), np.array(laplace)
    late = pressures[len(pressures) // 2:]
    drift = late.mean() / start - 1.0
    print(f"\nringing bubble R = {RADIUS * 1e3:.0f} mm with air, N = {state.count}, {STEPS} steps "
          f"({sim.time:.3f} s): excess pressure {start:.4f} Pa at the start, second half "
          f"{late.min():.4f}-{late.max():.4f} Pa (mean {drift:+.3%}; band 0.5 % over the whole "
          f"run); at the end against 2 <gamma kappa> {pressures[-1] / model[-1] - 1:+.3%}, "
          f"against 4 gamma / R at the mean radius {pressures[-1] / laplace[-1] - 1:+.3%} (the "
          f"curvature fit and thickness biases, docs/design/dynamics.md)")
    assert np.abs(pressures / start - 1.0).max() < 0.005
