"""Film <-> droplet transitions, conserving liquid volume, surfactant and momentum exactly.

- ``to_droplets``: film particles become droplets one to one (the same volume, surfactant,
  position and velocity), so sums and momentum are unchanged to round-off.
- ``capture_droplets``: a droplet whose centre comes within its radius plus ``capture`` x the
  spacing of a film particle with a full film neighbourhood (edge weight 0), and that is not
  moving away from that particle's plane, merges into it: volumes and surfactant add, the
  velocity becomes the momentum-conserving mean, the particle stays where it is;
- ``drip``: a film particle thicker than a limit keeps the limit and sheds the excess liquid as
  a droplet with its velocity (the film keeps the surfactant, which lives on the interfaces).

The criteria that select particles live in ``Simulation`` (solver.py), which orders them;
docs/design/topology.md lists them with their measurements.

Units: positions in m, velocities in m/s, volumes in m^3, surfactant in mol, thickness in m.
The Numba kernel ``neighbourhood_stats`` lives in ``lamella.backends.numba.transitions`` and
is re-exported here.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from lamella.backends.numba.transitions import neighbourhood_stats
from lamella.droplets import DropletState
from lamella.state import FilmState

__all__ = ["capture_droplets", "drip", "neighbourhood_stats", "select_particles", "to_droplets"]

_FIELDS = ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
           "surfactant_amount", "flags")


def select_particles(state: FilmState, keep: np.ndarray) -> FilmState:
    """The film particles where the boolean mask ``keep`` is true (rims, spacing, ids and the
    id counter kept)."""
    return FilmState(**{name: getattr(state, name)[keep] for name in _FIELDS},
                     rims=state.rims, spacing=state.spacing, ids=state.ids[keep],
                     next_id=state.next_id)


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
    host = hosts[nearest]
    # touching, and not moving away from the host's plane (a drop just shed is not re-caught)
    side = np.einsum("ij,ij->i", drops.positions - state.positions[host], state.normals[host])
    closing = np.einsum("ij,ij->i", drops.velocities - state.velocities[host],
                        state.normals[host]) * np.sign(side)
    caught = (distance < radii + capture * spacing) & (closing < 0.0)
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




def drip(state: FilmState, drops: DropletState, thickness: np.ndarray, limit: np.ndarray,
         shed: np.ndarray) -> tuple[FilmState, DropletState]:
    """The particles where ``shed`` is true keep the volume of the thickness ``limit`` (m) over
    their area V / ``thickness`` and shed the rest as one droplet each, at their position and
    with their velocity (volume and momentum exact); the film keeps the surfactant."""
    idx = np.flatnonzero(shed)
    if idx.size == 0:
        return state, drops
    state = state.copy()
    keep = state.volumes[idx] * limit[idx] / thickness[idx]
    excess = state.volumes[idx] - keep
    drops = drops.append(state.positions[idx], state.velocities[idx], excess,
                         np.zeros(idx.size))
    state.thickness[idx] *= keep / state.volumes[idx]
    state.volumes[idx] = keep
    return state, drops
