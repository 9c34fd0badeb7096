"""#10: conservation of liquid volume, surfactant and momentum (1e-12 relative)."""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS, THICKNESS, soap_bubble

from lamella import PointSurface, sample
from lamella.solver import Simulation
from lamella.topology.params import TopologyParameters

pytestmark = pytest.mark.slow


def free_flat_film(seed=11):
    """A jittered square film with no frame (its edge is free), random in-plane velocities and
    uneven surfactant: every term acts, nothing external.

    The free edge retracts under its tension, sheds droplets and merges collapsed pairs: the
    sums run over film and droplets, and the droplets feel no air (drag would be an external
    force)."""
    state = sample.square(0.01, 2.5e-4, THICKNESS, seed=seed, jitter=0.2)
    state.flags[:] = 0
    state.rims = ()
    rng = np.random.default_rng(seed)
    state.velocities[:, :2] = 0.05 * rng.standard_normal((state.count, 2))
    concentration = GAMMA0 * (1 + 0.2 * np.sin(300 * state.positions[:, 0]))
    state.surfactant_amount = concentration * PointSurface(state).areas
    return state


def test_free_flat_film_conserves_volume_surfactant_and_momentum():
    state = free_flat_film()
    sim = Simulation(state, PARAMS.replace(surface_diffusivity=1e-4),
                     topology=TopologyParameters(air_viscosity=0.0))
    mass = PARAMS.density * state.volumes
    start = sim.diagnostics()
    momentum0 = start["momentum"]
    scale = float(np.sum(mass * np.linalg.norm(state.velocities, axis=1)))
    worst = 0.0
    for _ in range(20):  # the frameless film has retracted by a third of its width
        sim.step()
        worst = max(worst, float(np.abs(sim.diagnostics()["momentum"] - momentum0).max()) / scale)
    end = sim.diagnostics()
    events = end["events"]
    assert events["merged"] > 0 and events["film_to_droplet"] > 0  # transitions took place
    volume_error = abs((end["liquid_volume"] + end["droplet_volume"])
                       / start["liquid_volume"] - 1)
    surfactant_error = abs((end["surfactant_amount"] + end["droplet_surfactant_amount"])
                           / start["surfactant_amount"] - 1)
    advected = float(np.sum(sim.state.volumes * sim.state.thickness / sim.workspace.thickness))
    advected_error = abs(advected / end["liquid_volume"] - 1)
    print(f"\nfree film, {end['steps']} steps: liquid volume {volume_error:.1e}, volume of the "
          f"advected thickness {advected_error:.1e}, surfactant {surfactant_error:.1e} (moved by "
          f"diffusion, merges and shedding), momentum {worst:.1e} of "
          f"sum m|v| (band 1e-12); events {events}")
    assert volume_error < 1e-12
    assert advected_error < 1e-12
    assert surfactant_error < 1e-12
    assert worst < 1e-12


def test_bubble_conserves_volume_and_surfactant():
    state = soap_bubble(seed=3, jitter=0.2)
    state.surfactant_amount *= 1 + 0.3 * state.positions[:, 2] / 0.01
    sim = Simulation(state, PARAMS.replace(surface_diffusivity=1e-6), enclosed="all")
    start = sim.diagnostics()
    for _ in range(200):
        sim.step()
    end = sim.diagnostics()
    print(f"\nbubble, {end['steps']} steps: liquid volume "
          f"{abs(end['liquid_volume'] / start['liquid_volume'] - 1):.1e}, surfactant "
          f"{abs(end['surfactant_amount'] / start['surfactant_amount'] - 1):.1e}")
    assert abs(end["liquid_volume"] / start["liquid_volume"] - 1) < 1e-12
    assert abs(end["surfactant_amount"] / start["surfactant_amount"] - 1) < 1e-12
