"""Film <-> droplet transitions, conserving liquid volume, surfactant and momentum exactly.

- ``to_droplets``: film particles become droplets one to one (the same volume, surfactant,
  position and velocity), so sums and momentum are unchanged to round-off.
- ``capture_droplets``: a droplet whose centre comes within its radius plus ``capture`` x the
  spacing of a film particle with a full film neighbourhood (edge weight 0) merges into the
  nearest such particle: volumes and surfactant add, the velocity becomes the
  momentum-conserving mean, the particle stays where it is.

The criteria that select particles live in ``Simulation`` (solver.py), which orders them;
docs/design/topology.md lists them with their measurements.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from lamella.droplets import DropletState
from lamella.state import FilmState

__all__ = ["capture_droplets", "select_particles", "to_droplets"]

_FIELDS = ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
           "surfactant_amount", "flags")


def select_particles(state: FilmState, keep: np.ndarray) -> FilmState:
    """The film particles where the boolean mask ``keep`` is true (rims and spacing kept)."""
    return FilmState(**{name: getattr(state, name)[keep] for name in _FIELDS},
                     rims=state.rims, spacing=state.spacing)


def to_droplets(state: FilmState, drops: DropletState, convert: np.ndarray
                ) -> tuple[FilmState, DropletState, np.ndarray]:
    """Turn the particles where ``convert`` is true into droplets appended to ``drops``;
    returns the film, the droplets and for each remaining particle its old index."""
    keep = ~convert
    drops = drops.append(state.positions[convert], state.velocities[convert],
                         state.volumes[convert], state.surfactant_amount[convert])
    return select_particles(state, keep), drops, np.flatnonzero(keep)


def capture_droplets(state: FilmState, drops: DropletState, interior: np.ndarray,
                     spacing: float, capture: float) -> tuple[FilmState, DropletState, int]:
    """Merge the droplets that touch the film into it (see the module docstring); returns the
    film (same particles, changed volumes, surfactant and velocities), the droplets left and
    the number captured.

    Args: interior (N,) bool: film particles that may take a droplet (full neighbourhood,
    free); spacing: m; capture: the contact distance beyond the droplet radius, in spacings.
    """
    hosts = np.flatnonzero(interior)
    if drops.count == 0 or hosts.size == 0:
        return state, drops, 0
    radii = drops.radii
    distance, nearest = cKDTree(state.positions[hosts]).query(drops.positions)
    caught = distance < radii + capture * spacing
    if not caught.any():
        return state, drops, 0
    state = state.copy()
    target = hosts[nearest[caught]]
    volume = drops.volumes[caught]
    momentum = np.zeros((state.count, 3))
    np.add.at(momentum, target, volume[:, None] * drops.velocities[caught])
    added = np.bincount(target, volume, state.count)
    total = state.volumes + added
    touched = added > 0.0
    state.velocities[touched] = ((state.volumes[touched, None] * state.velocities[touched]
                                  + momentum[touched]) / total[touched, None])
    # the host's area stays: its advected thickness grows with its volume
    state.thickness[touched] *= total[touched] / state.volumes[touched]
    state.volumes = total
    state.surfactant_amount = state.surfactant_amount + np.bincount(
        target, drops.surfactant_amount[caught], state.count)
    return state, drops.select(~caught), int(caught.sum())



def closing_holes(state: FilmState, offsets: np.ndarray, indices: np.ndarray,
                  edge: np.ndarray, free: np.ndarray, size: float, speed: float
                  ) -> list[np.ndarray]:
    """The connected groups of edge particles (edge weight > 1/2, free, at least 5) that bound
    a hole smaller than ``size`` (m: every particle within it of the group's centre) and close
    faster than ``speed`` (m/s: their mean velocity towards the centre, relative to the group's
    mean): holes that the kernel cannot resolve and that the film's motion is shutting (a
    collapsing catenoid's neck once it has pinched)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    members = np.flatnonzero((edge > 0.5) & free)
    if members.size < 5:
        return []
    slot = np.full(state.count, -1)
    slot[members] = np.arange(members.size)
    rows = np.repeat(np.arange(state.count), np.diff(offsets))
    pick = (slot[rows] >= 0) & (slot[indices] >= 0)
    graph = coo_matrix((np.ones(int(pick.sum())), (slot[rows[pick]], slot[indices[pick]])),
                       shape=(members.size, members.size))
    count, label = connected_components(graph, directed=False)
    groups = []
    for k in range(count):
        idx = members[label == k]
        if idx.size < 5:
            continue
        weight = state.volumes[idx] / state.volumes[idx].sum()
        offset = state.positions[idx] - weight @ state.positions[idx]
        radius = np.linalg.norm(offset, axis=1)
        if radius.max() >= size or radius.min() <= 0.0:
            continue
        relative = state.velocities[idx] - weight @ state.velocities[idx]
        if -np.mean(np.einsum("ij,ij->i", relative, offset) / radius) > speed:
            groups.append(idx)
    return groups


def close_hole(state: FilmState, loop: np.ndarray, inside: np.ndarray) -> FilmState:
    """Close the hole bounded by the edge particles ``loop``: they move onto a disc spanning it
    (a sunflower pattern over the loop's plane, radius the loop's mean radius less half a
    spacing), with the loop's mass-weighted mean velocity and the disc's normal, oriented away
    from ``inside`` (a point of the film beyond the loop). Volumes and surfactant stay with
    their particles and the momentum is unchanged; the film's tension then flattens the cap."""
    state = state.copy()
    volume = state.volumes[loop]
    weight = volume / volume.sum()
    centre = weight @ state.positions[loop]
    offset = state.positions[loop] - centre
    _, vectors = np.linalg.eigh(offset.T @ offset)
    normal = vectors[:, 0]
    if normal @ (centre - inside) < 0.0:
        normal = -normal
    u = vectors[:, 2] - (vectors[:, 2] @ normal) * normal
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    spacing = state.spacing if state.spacing else float(np.sqrt(np.mean(volume
                                                                          / state.thickness[loop])))
    radius = max(float(np.linalg.norm(offset, axis=1).mean()) - 0.5 * spacing, 0.5 * spacing)
    k = np.arange(loop.size) + 0.5
    r = radius * np.sqrt(k / loop.size)
    angle = np.pi * (3.0 - np.sqrt(5.0)) * k
    state.positions[loop] = centre + (r * np.cos(angle))[:, None] * u + \
        (r * np.sin(angle))[:, None] * v
    state.velocities[loop] = weight @ state.velocities[loop]
    state.normals[loop] = normal
    state.tangent1[loop] = u
    return state
