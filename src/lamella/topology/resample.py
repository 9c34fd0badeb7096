"""Resampling a film: insert particles where it stretches, merge them where it is compressed,
conserving liquid volume, surfactant amount and momentum exactly (to round-off).

- split: a free particle whose area A_i exceeds (``split_factor`` x spacing)^2 becomes two, each
  with half its volume and surfactant and its velocity, at x_i +- (sqrt(A_i) / 4) t, t its first
  tangent turned by a fixed angle per particle (so that repeated splits do not line up);
- merge: free particles closer than ``merge_factor`` x spacing are paired greedily (closest
  first, each particle in one pair at most) and each pair becomes one particle at its centre of
  mass with the summed volume and surfactant and the momentum-conserving velocity
  (V_i v_i + V_j v_j) / (V_i + V_j).

Wire particles (RIM or FIXED) are never changed. This is a library function; the solver does
not call it yet (the topology issue wires it in, with the rims' replenishment).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from lamella.state import FilmState, ParticleFlag, orthogonal_tangent

__all__ = ["ResampleBudgetError", "Resampled", "resample"]

_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))  # the turn between successive split directions, rad


class ResampleBudgetError(ValueError):
    """Resampling would exceed the particle budget."""


@dataclass(frozen=True)
class Resampled:
    """The resampled state, the event counts, and for each new particle the old particle it
    comes from (-1 for a merged pair's particle, whose parents are in ``merged_pairs``)."""

    state: FilmState
    inserted: int
    merged: int
    origin: np.ndarray  # (N_new,) int64
    merged_pairs: np.ndarray  # (merged, 2) int64, old indices


def resample(state: FilmState, areas: np.ndarray, spacing: float, *, split_factor: float = 1.6,
             merge_factor: float = 0.4, max_particles: int | None = None) -> Resampled:
    """Split stretched and merge crowded free particles of ``state``.

    Args:
        state: the film.
        areas: (N,) film area of each particle, m^2 (the measured A_i = V_i / h_i).
        spacing: the target particle spacing, m.
        split_factor: split where sqrt(A_i) > split_factor x spacing (> 1).
        merge_factor: merge pairs closer than merge_factor x spacing (in (0, 1)).
        max_particles: ResampleBudgetError if the result would hold more particles.
    """
    if not spacing > 0.0:
        raise ValueError(f"spacing: {spacing!r}; allowed: > 0 m")
    if not split_factor > 1.0:
        raise ValueError(f"split_factor: {split_factor!r}; allowed: > 1")
    if not 0.0 < merge_factor < 1.0:
        raise ValueError(f"merge_factor: {merge_factor!r}; allowed: in (0, 1)")
    areas = np.asarray(areas, dtype=np.float64)
    if areas.shape != (state.count,) or not np.all(areas > 0):
        raise ValueError(f"areas: shape {areas.shape}; allowed: ({state.count},) values > 0 m^2")
    free = ~(state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED))
    pairs = _merge_pairs(state.positions, free, merge_factor * spacing)
    in_pair = np.zeros(state.count, dtype=bool)
    in_pair[pairs.ravel()] = True
    split = free & ~in_pair & (areas > (split_factor * spacing) ** 2)
    keep = ~in_pair & ~split
    count = int(keep.sum()) + len(pairs) + 2 * int(split.sum())
    if max_particles is not None and count > max_particles:
        raise ResampleBudgetError(f"resampling would make {count} particles, above the budget "
                                  f"of {max_particles}; coarsen the scene or raise the budget")
    # kept particles, unchanged
    fields = {name: getattr(state, name)[keep] for name in
              ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
               "surfactant_amount", "flags")}
    origin = [np.flatnonzero(keep)]
    # merged pairs: centre of mass, summed volume and surfactant, momentum-conserving velocity
    i, j = pairs[:, 0], pairs[:, 1]
    vi, vj = state.volumes[i], state.volumes[j]
    volume = vi + vj
    wi, wj = (vi / volume)[:, None], (vj / volume)[:, None]
    normal = _unit(vi[:, None] * state.normals[i] + vj[:, None] * state.normals[j])
    merged = {
        "positions": wi * state.positions[i] + wj * state.positions[j],
        "velocities": (vi[:, None] * state.velocities[i] + vj[:, None] * state.velocities[j])
        / volume[:, None],
        "normals": normal,
        "tangent1": _tangent(state.tangent1[i], normal),
        "volumes": volume,
        "thickness": volume / (vi / state.thickness[i] + vj / state.thickness[j]),
        "surfactant_amount": state.surfactant_amount[i] + state.surfactant_amount[j],
        "flags": np.zeros(len(pairs), dtype=np.uint32),
    }
    origin.append(np.full(len(pairs), -1))
    # split particles: two halves along a turned tangent
    s = np.flatnonzero(split)
    angle = _GOLDEN * s
    direction = (np.cos(angle)[:, None] * state.tangent1[s]
                 + np.sin(angle)[:, None] * np.cross(state.normals[s], state.tangent1[s]))
    offset = 0.25 * np.sqrt(areas[s])[:, None] * direction
    halves = {
        "positions": np.concatenate([state.positions[s] + offset, state.positions[s] - offset]),
        "volumes": np.tile(0.5 * state.volumes[s], 2),
        "surfactant_amount": np.tile(0.5 * state.surfactant_amount[s], 2),
    }
    for name in ("velocities", "normals", "tangent1", "thickness", "flags"):
        halves[name] = np.concatenate([getattr(state, name)[s]] * 2)
    origin.append(np.concatenate([s, s]))
    # ids: kept particles theirs, a merged pair its first one's, a split particle's first half
    # its own and its second half a fresh one
    fresh = state.next_id + np.arange(len(s), dtype=np.int64)
    ids = np.concatenate([state.ids[keep], state.ids[i], state.ids[s], fresh])
    new = FilmState(**{name: np.concatenate([fields[name], merged[name], halves[name]])
                       for name in fields}, rims=state.rims, spacing=state.spacing, ids=ids,
                    next_id=state.next_id + len(s))
    return Resampled(new, inserted=int(split.sum()), merged=len(pairs),
                     origin=np.concatenate(origin).astype(np.int64), merged_pairs=pairs)


def _merge_pairs(positions: np.ndarray, free: np.ndarray, distance: float) -> np.ndarray:
    """Disjoint pairs of free particles closer than ``distance``, closest first."""
    idx = np.flatnonzero(free)
    if idx.size < 2:
        return np.zeros((0, 2), dtype=np.int64)
    candidates = cKDTree(positions[idx]).query_pairs(distance, output_type="ndarray")
    if candidates.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    gaps = np.linalg.norm(positions[idx[candidates[:, 0]]] - positions[idx[candidates[:, 1]]],
                          axis=1)
    taken = np.zeros(idx.size, dtype=bool)
    chosen = []
    for a, b in candidates[np.lexsort((candidates[:, 1], candidates[:, 0], gaps))]:
        if not taken[a] and not taken[b]:
            taken[a] = taken[b] = True
            chosen.append((idx[a], idx[b]))
    return np.array(chosen, dtype=np.int64).reshape(-1, 2)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1)[:, None]


def _tangent(previous: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``previous`` projected on the planes of ``normals``, another tangent where it is
    (nearly) the normal itself."""
    t = previous - np.einsum("ij,ij->i", previous, normals)[:, None] * normals
    length = np.linalg.norm(t, axis=1)
    bad = length < 1e-6
    t[bad] = orthogonal_tangent(normals[bad])
    length[bad] = 1.0
    return t / length[:, None]
