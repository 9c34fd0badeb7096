"""#8 Taylor-Culick: a hole opened in a flat film (a scene rupture of radius 4 dx at t = 0)
retracts at v = sqrt(2 gamma / (rho h)) once its rim has formed, with viscosity on, at two
thicknesses, from a lattice and from a disordered start (0.2 dx jitter). The rim's position is
the mass-weighted mean radius of the liquid moving outward faster than v_TC / 2 (film and
droplets: the rim, 3-4 spacings wide), its speed the slope of a straight line fitted while the
hole (the film particle nearest the centre) is between 8 and 18 dx; a rim that gathers the film
from rest approaches v_TC from below. The outward momentum of film and droplets is the impulse
of the film's tension, the integral of 2 gamma 2 pi r_rim dt (issue #12 item 4). Liquid volume
and surfactant of film + droplets are conserved to 1e-12 across the rupture, the droplets shed
and the merges of collapsed pairs."""

import functools

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS

from lamella import Simulation, sample, with_concentration
from lamella.topology.params import Rupture

pytestmark = pytest.mark.slow

RADIUS, SPACING = 0.01, 3e-4  # m


def outward(positions, vectors):
    """The in-plane outward component of ``vectors`` at ``positions`` (about the z axis)."""
    r = np.hypot(positions[:, 0], positions[:, 1])
    return (vectors[:, 0] * positions[:, 0] + vectors[:, 1] * positions[:, 1]) / r


def rim_radius(sim, v_tc):
    """Mass-weighted mean radius of the film and droplet liquid moving outward faster than
    v_TC / 2, m (nan before anything moves)."""
    r, v = [], []
    for positions, velocities, volumes in ((sim.state.positions, sim.state.velocities,
                                            sim.state.volumes),
                                           (sim.droplets.positions, sim.droplets.velocities,
                                            sim.droplets.volumes)):
        if len(volumes):
            moving = outward(positions, velocities) > 0.5 * v_tc
            r.append(np.hypot(positions[moving, 0], positions[moving, 1]))
            v.append(volumes[moving])
    r, v = np.concatenate(r), np.concatenate(v)
    return float(np.sum(v * r) / v.sum()) if v.sum() > 0.0 else np.nan


@functools.cache
def retraction(thickness, jitter):
    """(rim speed, hole speed, expected speed) in m/s, momentum over impulse, and the
    simulation."""
    state = with_concentration(sample.disk(RADIUS, SPACING, thickness, seed=1, jitter=jitter),
                               GAMMA0)
    sim = Simulation(state, PARAMS, ruptures=[Rupture(0.0, (0.0, 0.0, 0.0), 4 * SPACING)])
    volume = sim.diagnostics()["liquid_volume"]
    amount = sim.diagnostics()["surfactant_amount"]
    gamma = float(sim.workspace.surface_tension.mean())
    expected = np.sqrt(2.0 * gamma / (PARAMS.density * thickness))
    times, hole, rim, impulse = [], [], [], 0.0
    while not hole or hole[-1] < 20 * SPACING:
        before = rim_radius(sim, expected) if sim.steps else 4 * SPACING
        dt = sim.step()
        times.append(sim.time)
        hole.append(np.hypot(sim.state.positions[:, 0], sim.state.positions[:, 1]).min())
        rim.append(rim_radius(sim, expected))
        impulse += 2.0 * gamma * 2.0 * np.pi * (before if np.isfinite(before) else hole[-1]) * dt
        assert sim.steps < 300, "the hole stopped growing"
    times, hole, rim = map(np.array, (times, hole, rim))
    fit = (hole > 8 * SPACING) & (hole < 18 * SPACING)
    assert fit.sum() >= 5
    d = sim.diagnostics()
    total_volume = d["liquid_volume"] + d["droplet_volume"]
    total_amount = d["surfactant_amount"] + d["droplet_surfactant_amount"]
    assert abs(total_volume - volume) <= 1e-12 * volume
    assert abs(total_amount - amount) <= 1e-12 * amount
    momentum = PARAMS.density * (
        np.sum(sim.state.volumes * outward(sim.state.positions, sim.state.velocities))
        + np.sum(sim.droplets.volumes * outward(sim.droplets.positions, sim.droplets.velocities)))
    return (np.polyfit(times[fit], rim[fit], 1)[0], np.polyfit(times[fit], hole[fit], 1)[0],
            expected, momentum / impulse, sim)


CASES = [(5e-7, 0.0), (5e-7, 0.2), (1e-6, 0.2)]
JITTERED_MOMENTUM = pytest.mark.xfail(strict=True, reason=(
    "issue #12 item 4, open: on a 0.2 dx jittered film the rim carries 6-7 % more momentum "
    "than the tension's impulse (1.9 % on the lattice) and runs at 1.036 v_TC "
    "(docs/design/dynamics.md)"))


@pytest.mark.parametrize(("thickness", "jitter"), CASES)
def test_rim_retracts_at_the_taylor_culick_speed(thickness, jitter):
    speed, hole_speed, expected, _, sim = retraction(thickness, jitter)
    events = sim.diagnostics()["events"]
    print(f"\nTaylor-Culick h = {thickness * 1e9:.0f} nm, jitter {jitter} dx: rim "
          f"{speed:.3f} m/s, expected {expected:.3f} m/s (ratio {speed / expected:.3f}, band "
          f"0.95-1.05; innermost particle {hole_speed / expected:.3f}); droplets "
          f"{sim.droplets.count}, events {events}")
    assert events["ruptures"] == 1 and events["ruptured_particles"] > 0
    assert abs(speed / expected - 1.0) <= 0.05


@pytest.mark.parametrize(("thickness", "jitter"), [
    CASES[0], pytest.param(*CASES[1], marks=JITTERED_MOMENTUM),
    pytest.param(*CASES[2], marks=JITTERED_MOMENTUM)])
def test_rim_momentum_is_the_impulse_of_the_film_tension(thickness, jitter):
    balance = retraction(thickness, jitter)[3]
    print(f"\nTaylor-Culick h = {thickness * 1e9:.0f} nm, jitter {jitter} dx: outward momentum / "
          f"impulse of 2 gamma over the rim's perimeter {balance:.3f} (band 0.98-1.02)")
    assert abs(balance - 1.0) <= 0.02
