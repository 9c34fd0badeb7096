"""#4: a soap bubble with enclosed gas at rest: Laplace pressure 4 gamma / R, radius steady, and
the particles stay at rest and regular."""

import numpy as np
import pytest
from conftest import BUBBLE_RADIUS, BUBBLE_SPACING, PARAMS, TENSION, THICKNESS, soap_bubble
from scipy.spatial import cKDTree

from lamella.physics.gas import ATMOSPHERE, EnclosedGas
from lamella.solver import Simulation

pytestmark = pytest.mark.slow


def test_bubble_at_rest_laplace_pressure_and_radius():
    radius = BUBBLE_RADIUS
    state = soap_bubble()
    laplace = 4.0 * TENSION / radius
    # the gas is set from the analytic sphere, not from the particles: the film has to find the
    # balance of tension and pressure itself
    gas = EnclosedGas(np.arange(state.count), ATMOSPHERE,
                      constant=(ATMOSPHERE + laplace) * 4.0 / 3.0 * np.pi * radius**3)
    sim = Simulation(state, PARAMS, enclosed=[gas])
    sim.relax(0.02, damping_time=2e-3)  # removes the sampled lattice's spurious motion
    start = np.linalg.norm(sim.state.positions - sim.state.positions.mean(axis=0), axis=1).mean()
    speeds, radii, pressures = [], [], []
    for _ in range(2000):
        sim.step()
        d = sim.diagnostics()
        speeds.append(d["max_speed"])
        pressures.append(d["gas_pressure_excess"][0])
        radii.append(np.linalg.norm(sim.state.positions - sim.state.positions.mean(axis=0),
                                    axis=1).mean())
    d = sim.diagnostics()
    pressure = float(np.mean(pressures[-500:]))
    mean_radius = float(np.mean(radii[-500:]))
    laplace_here = 4.0 * TENSION / mean_radius  # the film sets its radius and pressure together
    flexural = np.sqrt(2 * TENSION / (PARAMS.density * THICKNESS))
    pairs = cKDTree(sim.state.positions).query(sim.state.positions, 2)[0][:, 1]
    print(f"\nbubble R = {radius} m, N = {state.count}, {d['steps']} steps, "
          f"{d['time'] * 1e3:.1f} ms: p_in - p_out = {pressure:.4f} Pa, expected 4 gamma/R = "
          f"{laplace_here:.4f} Pa at the measured radius ({pressure / laplace_here - 1:+.2%}; "
          f"band 2%), {laplace:.4f} Pa at the nominal one; mean radius "
          f"{mean_radius * 1e3:.4f} mm ({mean_radius / radius - 1:+.3%}), drift over the run "
          f"{radii[-1] / start - 1:+.3%} (band 0.5%); max speed {max(speeds):.3g} m/s = "
          f"{max(speeds) / flexural:.2%} of the flexural speed; min pair distance "
          f"{pairs.min() / BUBBLE_SPACING:.2f} dx")
    assert abs(pressure / laplace_here - 1) < 0.02
    assert abs(pressure / laplace - 1) < 0.02
    assert abs(mean_radius / radius - 1) < 0.005
    assert abs(radii[-1] / start - 1) < 0.005
    # at rest: spurious motion stays a small fraction of the film's wave speed, and does not
    # grow without bound (the second half is no faster than twice the first)
    assert max(speeds) < 0.02 * flexural
    assert max(speeds[1000:]) < 2.0 * max(speeds[:1000]) + 1e-3
    assert pairs.min() > 0.5 * BUBBLE_SPACING
