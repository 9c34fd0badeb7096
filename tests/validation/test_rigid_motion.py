"""A spinning, translating bubble with its gas keeps its angular momentum (issue #12, item 5):
the viscous stress and the regulariser vanish for rigid motions. Before, the componentwise
Laplace-Beltrami of the velocity took angular momentum out at 2 nu / R^2 (0.020 /s here;
measured 0.025 /s)."""

import numpy as np
import pytest
from conftest import soap_bubble

from lamella import Simulation

pytestmark = pytest.mark.slow

RADIUS, STEPS = 0.0085, 1000  # m: a radius no preset uses
OMEGA, DRIFT = np.array([0.0, 0.0, 20.0]), np.array([0.1, 0.0, 0.0])  # 1/s, m/s


def angular_momentum(sim):
    m = sim.state.volumes[:, None]
    centre = (m * sim.state.positions).sum(axis=0) / m.sum()
    return np.cross(sim.state.positions - centre, m * sim.state.velocities).sum(axis=0)


def test_spinning_bubble_keeps_its_angular_momentum():
    state = soap_bubble(radius=RADIUS, spacing=RADIUS / 15)
    state.velocities[:] = DRIFT + np.cross(OMEGA, state.positions)
    sim = Simulation(state, enclosed="all")
    before = angular_momentum(sim)[2]
    for _ in range(STEPS):
        sim.step()
    rate = (angular_momentum(sim)[2] / before - 1.0) / sim.time
    viscous = 2 * sim.params.viscosity / sim.params.density / RADIUS**2
    print(f"\nspinning bubble R = {RADIUS * 1e3:.1f} mm, {STEPS} steps ({sim.time * 1e3:.1f} ms): "
          f"angular momentum changes at {rate:+.2e} /s; a componentwise Laplacian would take "
          f"-2 nu / R^2 = {-viscous:.3g} /s (band |rate| < 5 % of that)")
    assert abs(rate) < 0.05 * viscous
