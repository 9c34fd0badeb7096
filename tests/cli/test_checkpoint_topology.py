"""Checkpoints of a changed topology: droplets, a particle count other than the scene's, other
gases, the wire mask; the in-memory snapshot of Ctrl-C; a checkpoint that cannot fit."""

import dataclasses

import numpy as np
import pytest

import lamella.runner as runner
from lamella.droplets import DropletState
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation
from lamella.state import FilmState, ParticleFlag

BUBBLE = {"output.frame_time": 5e-4, "geometry.spacing": 1.25e-3}  # 800 particles, one gas
CATENOID = {"output.frame_time": 2e-4, "geometry.spacing": 1.2e-3}  # 484 particles, 106 on wires


def without(state: FilmState, drop: np.ndarray) -> FilmState:
    """``state`` without the particles at the indices ``drop`` (the rest in their order)."""
    keep = np.ones(state.count, dtype=bool)
    keep[drop] = False
    return FilmState(**{name: getattr(state, name)[keep] for name in runner._STATE_FIELDS},
                     rims=state.rims, spacing=state.spacing)


def droplets(m: int) -> DropletState:
    rng = np.random.default_rng(m)
    return DropletState(rng.normal(scale=0.02, size=(m, 3)), rng.normal(size=(m, 3)),
                        rng.uniform(1e-13, 1e-11, m), rng.uniform(0.0, 1e-15, m))


def remove_free(sim, every: int) -> None:
    """What a topology change does to ``sim``: every ``every``-th free particle removed."""
    free = np.flatnonzero(~sim._wire)
    sim.state = without(sim.state, free[::every])
    sim._wire = sim.state.has_flag(ParticleFlag.RIM) | sim.state.has_flag(ParticleFlag.FIXED)
    sim._surface = sim._geometry(sim.state, sim.steps)


def assert_same(a, b) -> None:
    for name in runner._STATE_FIELDS:
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name
    for name in ("positions", "velocities", "volumes", "surfactant_amount"):
        assert np.array_equal(getattr(a.droplets, name), getattr(b.droplets, name)), name
    assert len(a.gas) == len(b.gas)
    for g, h in zip(a.gas, b.gas, strict=True):
        assert np.array_equal(g.particles, h.particles)
        assert (g.pressure_excess, g.volume, g.constant) == (h.pressure_excess, h.volume,
                                                             h.constant)
    assert np.array_equal(a._wire, b._wire)
    assert (a.time, a.steps, a.dt, a.events) == (b.time, b.steps, b.dt, b.events)


def test_changed_particle_count_gases_and_droplets_round_trip(tmp_path):
    scene = load_scene("oscillating_bubble", BUBBLE)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    sim.advance(2e-4)
    initial = sim.state.count
    remove_free(sim, 40)
    n = sim.state.count
    assert n < initial
    sim.gas = [dataclasses.replace(sim.gas[0], particles=np.arange(n)),
               dataclasses.replace(sim.gas[0], particles=np.arange(0, n, 2), volume=1e-9)]
    sim.droplets = droplets(7)
    sim.events["film_to_droplet"] = 7
    path = tmp_path / "checkpoint.npz"
    runner.save_checkpoint(path, sim, 3, digest)

    fresh = build_simulation(scene)
    assert fresh.state.count == initial and len(fresh.gas) == 1
    assert runner.load_checkpoint(path, fresh, digest) == 3
    assert_same(sim, fresh)
    assert fresh.state.count == n and fresh._fields["areas"].shape == (n,)

    sim.gas, sim.droplets = [], DropletState.empty()  # the gas released, the drops merged back
    runner.save_checkpoint(path, sim, 4, digest)
    runner.load_checkpoint(path, fresh, digest)
    assert fresh.gas == [] and fresh.droplets.count == 0


def test_wires_keep_moving_after_loading_a_changed_film(tmp_path):
    """A film with moving wires and fewer free particles: the loaded simulation continues
    exactly as the one that was saved."""
    scene = load_scene("catenoid", CATENOID)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    sim.advance(2e-4)
    remove_free(sim, 25)
    sim.droplets = droplets(3)
    path = tmp_path / "checkpoint.npz"
    runner.save_checkpoint(path, sim, 1, digest)
    fresh = build_simulation(scene)
    runner.load_checkpoint(path, fresh, digest)
    assert np.count_nonzero(fresh._wire) == 106 and fresh._wire.size == sim.state.count
    assert_same(sim, fresh)
    sim.advance(2e-4)
    fresh.advance(2e-4)
    assert_same(sim, fresh)
    rings = np.abs(fresh.state.positions[fresh._wire, 2])
    speed = abs(scene.boundaries.wires[1].motion.velocity[2])
    # each ring pulled away from the middle at its wire speed
    assert np.allclose(rings, 0.5 * scene.geometry.separation + speed * fresh.time, rtol=1e-9)


def test_snapshot_restores_a_changed_film_and_its_droplets():
    sim = build_simulation(load_scene("oscillating_bubble", BUBBLE))
    remove_free(sim, 30)
    sim.gas = [dataclasses.replace(sim.gas[0], particles=np.arange(sim.state.count))]
    sim.droplets = droplets(4)
    snap = runner._snapshot(sim)
    saved = build_simulation(load_scene("oscillating_bubble", BUBBLE))
    runner._restore_snapshot(saved, runner._snapshot(sim))
    sim.advance(2e-4)  # what the interrupted frame did after the snapshot
    sim.droplets.positions[:] = 0.0
    sim.gas[0].particles[:] = 0
    runner._restore_snapshot(sim, snap)
    assert_same(saved, sim)


def test_a_checkpoint_with_other_wires_is_refused(tmp_path):
    scene = load_scene("catenoid", CATENOID)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    wire = np.flatnonzero(sim._wire)
    sim.state = without(sim.state, wire[:2])
    path = tmp_path / "checkpoint.npz"
    runner.save_checkpoint(path, sim, 0, digest)
    fresh = build_simulation(scene)
    before = fresh.state.positions.copy()
    with pytest.raises(runner.CheckpointError, match=r"104 wire particles .*the scene has 106"):
        runner.load_checkpoint(path, fresh, digest)
    assert np.array_equal(fresh.state.positions, before)  # untouched
