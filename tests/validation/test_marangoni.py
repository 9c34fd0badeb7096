"""#7: Marangoni start-up. A flat film at rest with a surfactant gradient accelerates towards
high tension with a = 2 grad(gamma) / (rho h) before viscosity or inertia act."""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS, THICKNESS

from lamella import PointSurface, sample
from lamella.physics.surfactant import GAS_CONSTANT
from lamella.solver import Simulation

pytestmark = pytest.mark.slow


def test_marangoni_start_up_acceleration_and_direction():
    side, spacing = 0.01, 2.5e-4  # m
    state = sample.square(side, spacing, THICKNESS)
    slope = -0.1 * GAMMA0 / side  # mol/m^3: 10 % less surfactant per cm along +x
    concentration = GAMMA0 + slope * state.positions[:, 0]
    state.surfactant_amount = concentration * PointSurface(state).areas
    rt = GAS_CONSTANT * PARAMS.temperature
    tension_gradient = -rt * slope  # N/m^2 (linear law): tension rises along +x
    expected = 2.0 * tension_gradient / (PARAMS.density * THICKNESS)
    sim = Simulation(state, PARAMS.replace(surface_diffusivity=0.0))
    dt = sim.step()
    acceleration = sim.state.velocities / dt
    x, y = state.positions[:, 0], state.positions[:, 1]
    interior = np.maximum(np.abs(x), np.abs(y)) < side / 2 - 2 * sim.support_radius
    ax = float(np.median(acceleration[interior, 0]))
    spread = float(np.percentile(np.abs(acceleration[interior, 0] / expected - 1), 95))
    sideways = float(np.abs(acceleration[interior, 1:]).max() / abs(expected))
    print(f"\nMarangoni start-up, grad gamma = {tension_gradient:.4f} N/m^2, h = {THICKNESS} m: "
          f"a_x = {ax:.2f} m/s^2, expected 2 grad(gamma)/(rho h) = {expected:.2f} m/s^2 "
          f"({ax / expected - 1:+.2%}; band 5%), p95 deviation {spread:.2%}, sideways "
          f"{sideways:.1e} of it")
    assert expected > 0.0 and ax > 0.0  # towards high tension (low surfactant)
    assert abs(ax / expected - 1) < 0.05
    assert spread < 0.05
    assert sideways < 0.05
