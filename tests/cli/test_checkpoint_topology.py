"""Checkpoints of a changed topology: droplets, a particle count other than the scene's, other
gases, the wire mask; the in-memory snapshot of Ctrl-C; a checkpoint that cannot fit."""

import dataclasses

import numpy as np
import pytest

import lamella.runner as runner
from lamella.droplets import DropletState
from lamella.io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation
from lamella.state import FilmState

FILM_ARRAYS = [f.name for f in dataclasses.fields(FilmState)
               if f.name not in ("rims", "spacing", "next_id")]

BUBBLE = {"output.frame_time": 5e-4, "geometry.spacing": 1.25e-3}  # 800 particles, one gas
CATENOID = {"output.frame_time": 2e-4, "geometry.spacing": 1.2e-3}  # 484 particles, 106 on wires


def without(state: FilmState, drop: np.ndarray) -> FilmState:
    """``state`` without the particles at the indices ``drop`` (the rest in their order)."""
    keep = np.ones(state.count, dtype=bool)
    keep[drop] = False
    return FilmState(**{name: getattr(state, name)[keep] for name in FILM_ARRAYS},
                     rims=state.rims, spacing=state.spacing, next_id=state.next_id)


def droplets(m: int) -> DropletState:
    rng = np.random.default_rng(m)
    return DropletState(rng.normal(scale=0.02, size=(m, 3)), rng.normal(size=(m, 3)),
                        rng.uniform(1e-13, 1e-11, m), rng.uniform(0.0, 1e-15, m))


def changed(sim, every: int, gases=None, drops: DropletState | None = None):
    """What a topology change does to ``sim``'s state: every ``every``-th free particle
    removed (its fields to be measured again), then ``gases`` (a function of the new particle
    count, default: none) and ``drops`` (default: as they were); the state is restored into
    ``sim`` and returned."""
    state = sim.snapshot()
    state.film = without(state.film, np.flatnonzero(sim.workspace.free)[::every])
    state.fields = None
    state.gases = [] if gases is None else gases(state.film.count)
    if drops is not None:
        state.droplets = drops
    sim.restore(state)
    return state


def assert_same(a, b) -> None:
    for name in FILM_ARRAYS:
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name
    for name in ("positions", "velocities", "volumes", "surfactant_amount"):
        assert np.array_equal(getattr(a.droplets, name), getattr(b.droplets, name)), name
    assert len(a.gas) == len(b.gas)
    for g, h in zip(a.gas, b.gas, strict=True):
        assert np.array_equal(g.particles, h.particles)
        assert (g.pressure_excess, g.volume, g.constant) == (h.pressure_excess, h.volume,
                                                             h.constant)
    assert np.array_equal(a.workspace.wire, b.workspace.wire)
    assert (a.time, a.steps, a.dt, a.events) == (b.time, b.steps, b.dt, b.events)


def test_changed_particle_count_gases_and_droplets_round_trip(tmp_path):
    scene = load_scene("oscillating_bubble", BUBBLE)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    sim.advance(2e-4)
    initial = sim.state.count
    gas = sim.gas[0]
    changed(sim, 40, lambda n: [
        dataclasses.replace(gas, particles=np.arange(n), triangles=None),
        dataclasses.replace(gas, particles=np.arange(0, n, 2), triangles=None, volume=1e-9)],
        droplets(7))
    n = sim.state.count
    assert n < initial
    sim.events["film_to_droplet"] = 7
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, sim.sim_state, 3, digest)

    fresh = build_simulation(scene)
    assert fresh.state.count == initial and len(fresh.gas) == 1
    state, frame = load_checkpoint(path, fresh.model, digest)
    assert frame == 3
    fresh.restore(state)
    assert_same(sim, fresh)
    assert fresh.state.count == n and fresh.workspace.areas.shape == (n,)

    changed(sim, 1000, drops=DropletState.empty())  # the gas released, the drops merged back
    save_checkpoint(path, sim.sim_state, 4, digest)
    fresh.restore(load_checkpoint(path, fresh.model, digest)[0])
    assert fresh.gas == [] and fresh.droplets.count == 0


def test_wires_keep_moving_after_loading_a_changed_film(tmp_path):
    """A film with moving wires and fewer free particles: the loaded simulation continues
    exactly as the one that was saved."""
    scene = load_scene("catenoid", CATENOID)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    sim.advance(2e-4)
    changed(sim, 25, drops=droplets(3))
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, sim.sim_state, 1, digest)
    fresh = build_simulation(scene)
    fresh.restore(load_checkpoint(path, fresh.model, digest)[0])
    wire = fresh.workspace.wire
    assert np.count_nonzero(wire) == 106 and wire.size == sim.state.count
    assert_same(sim, fresh)
    sim.advance(2e-4)
    fresh.advance(2e-4)
    assert_same(sim, fresh)
    rings = np.abs(fresh.state.positions[fresh.workspace.wire, 2])
    speed = abs(scene.boundaries.wires[1].motion.velocity[2])
    # each ring pulled away from the middle at its wire speed
    assert np.allclose(rings, 0.5 * scene.geometry.separation + speed * fresh.time, rtol=1e-9)


def test_snapshot_restores_a_changed_film_and_its_droplets():
    sim = build_simulation(load_scene("oscillating_bubble", BUBBLE))
    gas = sim.gas[0]
    changed(sim, 30, lambda n: [dataclasses.replace(gas, particles=np.arange(n), triangles=None)],
            droplets(4))
    snap = sim.snapshot()
    saved = build_simulation(load_scene("oscillating_bubble", BUBBLE))
    saved.restore(sim.snapshot())
    sim.advance(2e-4)  # what the interrupted frame did after the snapshot
    sim.droplets.positions[:] = 0.0
    sim.gas[0].particles[:] = 0
    sim.restore(snap)
    assert_same(saved, sim)


def test_a_checkpoint_with_other_wires_is_refused(tmp_path):
    scene = load_scene("catenoid", CATENOID)
    digest = runner.scene_hash(scene)
    sim = build_simulation(scene)
    state = sim.snapshot()
    state.film = without(state.film, np.flatnonzero(sim.workspace.wire)[:2])
    state.fields = None
    path = tmp_path / "checkpoint.npz"
    save_checkpoint(path, state, 0, digest)
    fresh = build_simulation(scene)
    with pytest.raises(CheckpointError, match=r"104 wire particles .*the scene has 106"):
        load_checkpoint(path, fresh.model, digest)
    with pytest.raises(ValueError, match=r"104 wire particles .*the model has 106"):
        fresh.restore(state)
