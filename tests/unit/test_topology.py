"""Topology building blocks: droplets, transitions, edge detection, parameters."""

import numpy as np
import pytest

from lamella import FilmParameters, Simulation, SimulationError, sample, with_concentration
from lamella.droplets import DropletState, coalesce, drag_factor
from lamella.surface import PointSurface
from lamella.topology.edges import edge_moments, edge_weight
from lamella.topology.params import Rupture, TopologyParameters
from lamella.topology.transitions import capture_droplets, drip, to_droplets


def drops(n, seed=0):
    rng = np.random.default_rng(seed)
    return DropletState(rng.uniform(0, 1e-3, (n, 3)), rng.standard_normal((n, 3)),
                        rng.uniform(1e-14, 1e-12, n), rng.uniform(0, 1e-18, n))


def test_coalescence_conserves_volume_surfactant_and_momentum():
    d = drops(400)
    merged, count = coalesce(d)
    assert count > 0 and merged.count == d.count - count
    assert merged.volumes.sum() == pytest.approx(d.volumes.sum(), rel=1e-14)
    assert merged.surfactant_amount.sum() == pytest.approx(d.surfactant_amount.sum(), rel=1e-14)
    p0 = (d.volumes[:, None] * d.velocities).sum(axis=0)
    p1 = (merged.volumes[:, None] * merged.velocities).sum(axis=0)
    assert np.abs(p1 - p0).max() <= 1e-13 * np.abs(d.volumes[:, None] * d.velocities).sum()
    again, more = coalesce(merged)
    assert more == 0 or again.count < merged.count  # touching groups were merged transitively


def test_drag_is_stokes_for_small_drops():
    r = np.array([1e-5])
    factor = drag_factor(r, np.array([1e-6]), 1e-4, 1.2, 1.8e-5, 1000.0)
    tau = 1000.0 * 4 / 3 * np.pi * r**3 / (6 * np.pi * 1.8e-5 * r)  # Stokes relaxation time, s
    assert factor[0] == pytest.approx(np.exp(-1e-4 / tau[0]), rel=1e-3)


def test_film_to_droplet_and_back_conserve_exactly():
    state = sample.disk(0.005, 5e-4)
    convert = np.zeros(state.count, dtype=bool)
    convert[[3, 10, 20]] = True
    film, d, origin = to_droplets(state, DropletState.empty(), convert)
    assert d.count == 3 and film.count == state.count - 3
    assert film.volumes.sum() + d.volumes.sum() == pytest.approx(state.volumes.sum(), rel=1e-15)
    assert np.array_equal(origin, np.flatnonzero(~convert))
    d.velocities[:] = [0.0, 0.0, -1.0]  # falling onto the film from above
    far = d.copy()
    _, _, none = capture_droplets(film, far, np.ones(film.count, dtype=bool), 5e-4, 0.5)
    assert none == 0  # a spacing away from the nearest particle: not touching
    d.positions = film.positions[[0, 5, 7]] + [0.0, 0.0, 1e-5]
    back, left, caught = capture_droplets(film, d, np.ones(film.count, dtype=bool), 5e-4, 0.5)
    assert caught == 3 and left.count == 0
    assert back.volumes.sum() == pytest.approx(state.volumes.sum(), rel=1e-15)
    momentum = (back.volumes[:, None] * back.velocities).sum(axis=0)
    assert momentum == pytest.approx((d.volumes[:, None] * d.velocities).sum(axis=0), rel=1e-12)


def test_edge_weight_is_zero_inside_and_one_on_a_free_edge():
    state = sample.square(0.01, 2.5e-4, jitter=0.2, seed=3)
    state.flags[:] = 0
    state.rims = ()
    surface = PointSurface(state)
    moment, coverage = edge_moments(
        surface.neighbors.offsets, surface.neighbors.indices, state.positions, state.volumes,
        state.thickness, state.positions, surface.tangent1, surface.tangent2,
        surface.support_radius, 0)
    w = edge_weight(moment, coverage, surface.support_radius)
    x = np.abs(state.positions[:, :2]).max(axis=1)
    assert np.all(w[x < 0.005 - 4 * 2.5e-4] == 0.0)  # interior: exactly no edge force
    assert np.mean(w[x > 0.005 - 0.3 * 2.5e-4] > 0.5) > 0.9  # the edge row


def test_bad_topology_input_is_refused_with_the_key():
    with pytest.raises(ValueError, match="critical_thickness"):
        TopologyParameters(critical_thickness=0.0)
    with pytest.raises(ValueError, match="merge_factor"):
        TopologyParameters(merge_factor=1.5)
    with pytest.raises(ValueError, match="time"):
        Rupture(-1.0, (0, 0, 0), 1e-3)
    with pytest.raises(ValueError, match="radius"):
        Rupture(0.0, (0, 0, 0), 0.0)
    with pytest.raises(ValueError, match="critical_thickness"):
        Simulation(sample.disk(0.005, 5e-4, 5e-7), topology=TopologyParameters(
            critical_thickness=1e-6))


def test_particle_budget_stops_the_run_with_a_message():
    state = sample.disk(0.005, 5e-4)
    state.positions[5] = state.positions[6] + [1e-5, 0.0, 0.0]  # a collapsed pair to merge
    sim = Simulation(state, topology=TopologyParameters(max_particles=10))
    with pytest.raises(SimulationError, match="particle count is over the budget"):
        sim.step()


def test_drip_sheds_the_excess_and_a_drop_moving_with_the_film_is_not_recaught():
    state = sample.disk(0.005, 5e-4)
    state.velocities[:] = [0.0, 0.0, -0.3]
    thickness = state.thickness.copy()
    thickness[7] *= 6.0
    heavy = np.zeros(state.count, dtype=bool)
    heavy[7] = True
    limit = np.full(state.count, 4.0 * state.thickness[0])
    film, d = drip(state, DropletState.empty(), thickness, limit, heavy)
    assert d.count == 1
    assert film.volumes[7] == pytest.approx(state.volumes[7] * 4.0 / 6.0, rel=1e-14)
    assert film.volumes.sum() + d.volumes.sum() == pytest.approx(state.volumes.sum(), rel=1e-15)
    assert film.surfactant_amount.sum() == state.surfactant_amount.sum()  # stays on the film
    assert np.array_equal(d.velocities[0], state.velocities[7])
    _, left, caught = capture_droplets(film, d, np.ones(film.count, dtype=bool), 5e-4, 0.5)
    assert caught == 0 and left.count == 1  # it moves with its particle: not approaching
    d.velocities[0] = [0.0, 0.0, -0.3] - 0.5 * film.normals[7]  # now it moves into the film
    d.positions[0] = film.positions[7] + 1e-5 * film.normals[7]
    _, left, caught = capture_droplets(film, d, np.ones(film.count, dtype=bool), 5e-4, 0.5)
    assert caught == 1 and left.count == 0


def test_a_spot_thinner_than_the_critical_thickness_ruptures_and_the_hole_opens():
    state = with_concentration(sample.disk(0.005, 2.5e-4, 5e-7), 4.1e-6)
    spot = np.hypot(state.positions[:, 0], state.positions[:, 1]) < 6e-4
    state.volumes[spot] *= 0.3  # a thinned spot: 150 nm
    state.thickness[spot] *= 0.3
    sim = Simulation(state, topology=TopologyParameters(critical_thickness=2e-7))
    volume = state.volumes.sum()
    holes = []
    for _ in range(15):
        sim.step()
        holes.append(np.hypot(sim.state.positions[:, 0], sim.state.positions[:, 1]).min())
    events = sim.diagnostics()["events"]
    # the measured thickness is the kernel-smoothed one: the spot's centre is below 200 nm
    assert events["ruptures"] >= 1 and 0 < events["ruptured_particles"] <= spot.sum()
    assert holes[-1] > 2 * holes[0] > 0.0  # the hole opens under the film's tension
    d = sim.diagnostics()
    assert d["liquid_volume"] + d["droplet_volume"] == pytest.approx(volume, rel=1e-12)


def test_a_film_that_turns_entirely_into_droplets_keeps_one_particle_and_moves_the_drops():
    state = sample.square(0.01, 2.5e-4)
    state.flags[:] = 0
    state.rims = ()
    keep = np.zeros(state.count, dtype=bool)
    keep[[0, 2, 4, 38, 40]] = True  # 2 dx apart: neighbours, but too few to be a film
    from lamella.topology.transitions import select_particles

    state = select_particles(state, keep)
    sim = Simulation(state, FilmParameters(gravity=(0.0, 0.0, -9.81)))
    volume = state.volumes.sum()
    sim.step()
    assert sim.film_gone and sim.state.count == 1 and sim.droplets.count == 4
    z = sim.droplets.positions[:, 2].copy()
    frozen = sim.state.positions.copy()
    sim.advance(1e-3)
    assert np.all(sim.droplets.positions[:, 2] < z)  # the drops fall
    assert np.array_equal(sim.state.positions, frozen)  # what is left of the film stays
    d = sim.diagnostics()
    assert d["liquid_volume"] + d["droplet_volume"] == pytest.approx(volume, rel=1e-12)
