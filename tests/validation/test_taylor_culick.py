"""#8 Taylor-Culick: a hole opened in a flat film (a scene rupture of radius 4 dx at t = 0)
retracts at v = sqrt(2 gamma / (rho h)) once its rim has formed, with viscosity on, at two
thicknesses, from a lattice and from a disordered start (0.2 dx jitter). The speed is the slope
of the hole radius (the film particle nearest the hole's centre) between 8 and 18 dx, a
straight-line fit. Liquid volume and surfactant of film + droplets are conserved to 1e-12
across the rupture, the droplets shed by the rim and the merges of collapsed pairs."""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS

from lamella import Simulation, sample, with_concentration
from lamella.topology.params import Rupture

pytestmark = pytest.mark.slow

RADIUS, SPACING = 0.01, 3e-4  # m


def retraction(thickness, jitter):
    """(measured hole speed, rim-band speed, expected speed) in m/s, and the simulation."""
    state = with_concentration(sample.disk(RADIUS, SPACING, thickness, seed=1, jitter=jitter),
                               GAMMA0)
    sim = Simulation(state, PARAMS, ruptures=[Rupture(0.0, (0.0, 0.0, 0.0), 4 * SPACING)])
    volume = sim.diagnostics()["liquid_volume"]
    amount = sim.diagnostics()["surfactant_amount"]
    gamma = float(sim.workspace.surface_tension.mean())
    expected = np.sqrt(2.0 * gamma / (PARAMS.density * thickness))
    times, hole, band = [], [], []
    while not hole or hole[-1] < 20 * SPACING:
        sim.step()
        r = np.hypot(sim.state.positions[:, 0], sim.state.positions[:, 1])
        weight = sim.workspace.edge_weight
        times.append(sim.time)
        hole.append(r.min())
        band.append(np.sum(weight * r) / weight.sum())
        assert sim.steps < 300, "the hole stopped growing"
    times, hole, band = map(np.array, (times, hole, band))
    fit = (hole > 8 * SPACING) & (hole < 18 * SPACING)
    assert fit.sum() >= 5
    d = sim.diagnostics()
    total_volume = d["liquid_volume"] + d["droplet_volume"]
    total_amount = d["surfactant_amount"] + d["droplet_surfactant_amount"]
    assert abs(total_volume - volume) <= 1e-12 * volume
    assert abs(total_amount - amount) <= 1e-12 * amount
    return (np.polyfit(times[fit], hole[fit], 1)[0], np.polyfit(times[fit], band[fit], 1)[0],
            expected, sim)


OUTRUNS = pytest.mark.xfail(strict=True, reason=(
    "issue #12 item 4, open: the rim outruns v_TC, 1.12 (500 nm, lattice) and 1.11 (1 um) at "
    "Courant 0.8, 1.12-1.14 for all three cases converged in dt (Courant 0.2), before and after "
    "the leapfrog kick (the symplectic Euler kick of a shrinking dt under-integrated the "
    "tension, 1.08-1.10, and so passed). The rim's compressed particles read a surfactant "
    "concentration above 4 Gamma0, go slack (gamma <= 0) and are shed as droplets: 419 of 437 "
    "conversions, 87 % of the swept liquid by 20 dx (docs/design/dynamics.md)."))


@pytest.mark.parametrize(("thickness", "jitter"), [
    pytest.param(5e-7, 0.0, marks=OUTRUNS), (5e-7, 0.2), pytest.param(1e-6, 0.2, marks=OUTRUNS)])
def test_rim_retracts_at_the_taylor_culick_speed(thickness, jitter):
    speed, band_speed, expected, sim = retraction(thickness, jitter)
    events = sim.diagnostics()["events"]
    print(f"\nTaylor-Culick h = {thickness * 1e9:.0f} nm, jitter {jitter} dx: hole "
          f"{speed:.3f} m/s, rim band {band_speed:.3f} m/s, expected {expected:.3f} m/s "
          f"(ratio {speed / expected:.3f}, band {band_speed / expected:.3f}); droplets "
          f"{sim.droplets.count}, events {events}")
    assert events["ruptures"] == 1 and events["ruptured_particles"] > 0
    assert abs(speed / expected - 1.0) <= 0.10
