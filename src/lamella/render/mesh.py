"""Triangle meshes of films whose vertices are the particles, and mesh writers (VTK, PLY, USD).

``film_mesh`` triangulates an oriented point set on a film's mid-surface, open sheets (disks,
hemispheres, catenoids with rims) and closed films (spheres, ellipsoids) alike:

1. Umbrellas. Each particle projects its neighbours within the support radius (whose normals
   are within ``max_normal_angle`` of its own) onto its tangent plane and computes its 2-D
   Voronoi cell there by clipping a square of half-width 2 r_c with the bisectors of the
   neighbours. Consecutive cell edges give the Delaunay triangles around the particle (its
   "umbrella"). Where further neighbours lie on a cell vertex's circle (squared distance from
   its centre within rho^2 + tol min(rho^2, r_c^2 / 4), rho the circle's radius and tol the
   ``cocircular_tolerance``), the triangulation there is ambiguous and
   the particle proposes every triangle of the cocircular set that contains it: on regular
   lattices the particles then agree whichever diagonal each of them would have picked.
2. Votes. A triangle proposed by k of its three vertices has k votes. Triangles with an edge
   longer than the support radius are discarded; the rest are oriented counter-clockwise seen
   from the side of their vertices' (summed) normals.
3. Selection. The candidates with at least ``min_votes`` (default 2) votes are accepted
   greedily, most votes first and then best-shaped first (shape quality
   4 sqrt(3) area / sum of squared edges, 1 for an equilateral triangle), a triangle being
   refused when it would use a directed edge that an accepted triangle already uses. With
   consistently oriented triangles that rule makes the mesh edge-manifold (an edge has at most
   two triangles, traversed in opposite directions) and drops the worse of two overlapping
   triangles that share an edge on the same side. Single-vote candidates then fill holes: one is
   accepted when its directed edges are free and at least two of its edges border accepted
   triangles (repeated until nothing changes). Last, boundary loops of 3 or 4 edges are closed
   (4: along the shorter diagonal) where that keeps the mesh edge-manifold.

The particles must sample the film densely enough for the support radius: a gap wider than
r_c (or a triangle that would need an edge longer than r_c) stays a hole. Quasi-uniform
particles (the samplers', a running simulation's) mesh with r_c = 3 spacings; uniformly random
points need about 5.

The result is deterministic (no randomness; ties broken by vertex indices) and consistently
oriented. All lengths are in m.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lamella._validate import as_array, positive, require_finite
from lamella.io.atomic import atomic_write_bytes
from lamella.io.vtk import write_vtp
from lamella.neighbors import build_grid, self_neighbors

if TYPE_CHECKING:
    from lamella.io.usd import UsdPointsWriter

__all__ = [
    "DEFAULT_COCIRCULAR_TOLERANCE",
    "DEFAULT_MAX_NORMAL_ANGLE",
    "add_usd_mesh",
    "film_mesh",
    "mesh_boundary_edges",
    "mesh_topology",
    "write_mesh_vtp",
    "write_ply",
]

DEFAULT_MAX_NORMAL_ANGLE = math.radians(60.0)
"""Neighbours whose normals differ by more are not meshed together, rad."""

DEFAULT_COCIRCULAR_TOLERANCE = 1e-2
"""Relative slack on a Voronoi vertex's squared circle radius within which further neighbours
count as cocircular (an ambiguous triangulation)."""

_MAX_KEYED = 2_000_000  # up to this many particles a triangle's key (a n + b) n + c fits int64
_TINY = 1e-12  # neighbours closer than this fraction of r_c (projected) are skipped


# ----------------------------------------------------------------------------------------------
# umbrellas


@njit(cache=True, parallel=True)
def _umbrellas(offsets, indices, positions, normals, radius, cos_max, tol, cap, pairs, counts):
    """For each particle i, the Delaunay triangles (i, a, b) of its projected neighbourhood,
    as neighbour pairs (a, b) with a < b in ``pairs[i, :counts[i]]``; when ``counts[i]``
    exceeds ``cap`` only the first ``cap`` are stored (the caller retries with a larger cap)."""
    n = positions.shape[0]
    half = 2.0 * radius
    slack_cap = 0.25 * radius * radius
    tiny2 = (_TINY * radius) ** 2
    for i in prange(n):
        start = offsets[i]
        stop = offsets[i + 1]
        m = stop - start
        qu = np.empty(m)
        qv = np.empty(m)
        ids = np.empty(m, dtype=np.int64)
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        if abs(nx) < 0.9:
            hx, hy, hz = 1.0, 0.0, 0.0
        else:
            hx, hy, hz = 0.0, 1.0, 0.0
        d = hx * nx + hy * ny + hz * nz
        ax, ay, az = hx - d * nx, hy - d * ny, hz - d * nz
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        ax, ay, az = ax / norm, ay / norm, az / norm
        bx, by, bz = ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax
        k = 0
        for e in range(start, stop):
            j = indices[e]
            if j == i:
                continue
            if normals[j, 0] * nx + normals[j, 1] * ny + normals[j, 2] * nz < cos_max:
                continue
            ex = positions[j, 0] - positions[i, 0]
            ey = positions[j, 1] - positions[i, 1]
            ez = positions[j, 2] - positions[i, 2]
            u = ex * ax + ey * ay + ez * az
            v = ex * bx + ey * by + ez * bz
            if u * u + v * v <= tiny2:
                continue
            qu[k] = u
            qv[k] = v
            ids[k] = j
            k += 1

        size = k + 5
        px = np.empty(size)
        py = np.empty(size)
        pl = np.empty(size, dtype=np.int64)
        ox = np.empty(size)
        oy = np.empty(size)
        ol = np.empty(size, dtype=np.int64)
        px[0], py[0] = -half, -half
        px[1], py[1] = half, -half
        px[2], py[2] = half, half
        px[3], py[3] = -half, half
        for c in range(4):
            pl[c] = -1
        count = 4
        for g in range(k):
            gu = qu[g]
            gv = qv[g]
            b = 0.5 * (gu * gu + gv * gv)
            outside = 0
            for c in range(count):
                if px[c] * gu + py[c] * gv - b > 0.0:
                    outside += 1
            if outside == 0:
                continue
            out = 0
            for c in range(count):
                c1 = c + 1 if c + 1 < count else 0
                s0 = px[c] * gu + py[c] * gv - b
                s1 = px[c1] * gu + py[c1] * gv - b
                if s0 <= 0.0:
                    ox[out] = px[c]
                    oy[out] = py[c]
                    ol[out] = pl[c]
                    out += 1
                    if s1 > 0.0:
                        t = s0 / (s0 - s1)
                        ox[out] = px[c] + t * (px[c1] - px[c])
                        oy[out] = py[c] + t * (py[c1] - py[c])
                        ol[out] = g
                        out += 1
                elif s1 <= 0.0:
                    t = s0 / (s0 - s1)
                    ox[out] = px[c] + t * (px[c1] - px[c])
                    oy[out] = py[c] + t * (py[c1] - py[c])
                    ol[out] = pl[c]
                    out += 1
            px, ox = ox, px
            py, oy = oy, py
            pl, ol = ol, pl
            count = out

        found = 0
        members = np.empty(k, dtype=np.int64)
        for c in range(count):
            la = pl[c - 1] if c > 0 else pl[count - 1]
            lb = pl[c]
            if la < 0 or lb < 0 or la == lb:
                continue
            vx = px[c]
            vy = py[c]
            rho2 = vx * vx + vy * vy
            limit = rho2 + tol * min(rho2, slack_cap)
            size_s = 0
            for g in range(k):
                if g == la or g == lb:
                    members[size_s] = g
                    size_s += 1
                    continue
                du = qu[g] - vx
                dv = qv[g] - vy
                if du * du + dv * dv <= limit:
                    members[size_s] = g
                    size_s += 1
            for s in range(size_s):
                for t in range(s + 1, size_s):
                    a = ids[members[s]]
                    b2 = ids[members[t]]
                    if a > b2:
                        a, b2 = b2, a
                    duplicate = False
                    for f in range(min(found, cap)):
                        if pairs[i, f, 0] == a and pairs[i, f, 1] == b2:
                            duplicate = True
                            break
                    if duplicate:
                        continue
                    if found < cap:
                        pairs[i, found, 0] = a
                        pairs[i, found, 1] = b2
                    found += 1
        counts[i] = found


# ----------------------------------------------------------------------------------------------
# selection


@njit(cache=True)
def _select(order, votes, forward, reverse, n_edges, min_votes):
    """Greedy acceptance in ``order``: no directed edge twice; then hole filling with the
    candidates below ``min_votes`` that border accepted triangles on >= 2 edges."""
    used = np.zeros(n_edges, dtype=np.bool_)
    keep = np.zeros(votes.shape[0], dtype=np.bool_)
    for t in order:
        if votes[t] < min_votes:
            continue
        if used[forward[t, 0]] or used[forward[t, 1]] or used[forward[t, 2]]:
            continue
        keep[t] = True
        for e in range(3):
            used[forward[t, e]] = True
    changed = True
    while changed:
        changed = False
        for t in order:
            if keep[t] or votes[t] >= min_votes:
                continue
            if used[forward[t, 0]] or used[forward[t, 1]] or used[forward[t, 2]]:
                continue
            attached = 0
            for e in range(3):
                if used[reverse[t, e]]:
                    attached += 1
            if attached < 2:
                continue
            keep[t] = True
            changed = True
            for e in range(3):
                used[forward[t, e]] = True
    return keep


def _fill_small_holes(triangles: np.ndarray, points: np.ndarray, normals: np.ndarray,
                      radius: float) -> np.ndarray:
    """Close the boundary loops of 3 or 4 edges (one or two triangles, the shorter diagonal)
    where that keeps the mesh edge-manifold, no new edge is longer than ``radius`` and the new
    triangles face the normals' side (so that the outer boundary of a small open film, which
    they would cap from behind, stays open)."""
    heads = triangles.ravel()
    tails = triangles[:, [1, 2, 0]].ravel()
    n = points.shape[0]
    open_edge = ~np.isin(tails * n + heads, heads * n + tails)
    if not open_edge.any():
        return triangles
    outgoing: dict[int, list[int]] = {}
    for u, v in zip(heads[open_edge].tolist(), tails[open_edge].tolist(), strict=True):
        outgoing.setdefault(u, []).append(v)
    edges = set((np.minimum(heads, tails) * n + np.maximum(heads, tails))[
        np.isin(heads, list(outgoing)) | np.isin(tails, list(outgoing))].tolist())
    seen: set[int] = set()
    added: list[tuple[int, int, int]] = []

    def short(a: int, b: int) -> float:
        return float(np.linalg.norm(points[a] - points[b]))

    def facing(*corners: tuple[int, int, int]) -> bool:
        for a, b, c in corners:
            face = np.cross(points[b] - points[a], points[c] - points[a])
            if float(face @ (normals[a] + normals[b] + normals[c])) <= 0.0:
                return False
        return True

    for start in sorted(outgoing):
        if start in seen or len(outgoing[start]) != 1:
            continue
        loop = [start]
        while len(loop) <= 5:
            nxt = outgoing.get(loop[-1], [])
            if len(nxt) != 1:
                loop = []
                break
            if nxt[0] == start:
                break
            loop.append(nxt[0])
        seen.update(loop)
        if len(loop) == 3:
            a, b, c = loop
            if any(set(row) == {a, b, c} for row in triangles[np.isin(triangles[:, 0], loop)]
                   .tolist()):
                continue  # the loop of a lone triangle
            if facing((a, c, b)):
                added.append((a, c, b))
        elif len(loop) == 4:
            a, b, c, d = loop
            options = sorted([(short(a, c), (a, c)), (short(b, d), (b, d))])
            for length, (p, q) in options:
                if length <= radius and min(p, q) * n + max(p, q) not in edges:
                    pair = [(a, c, b), (a, d, c)] if (p, q) == (a, c) else [(b, d, c), (b, a, d)]
                    if facing(*pair):
                        added += pair
                        break
    if not added:
        return triangles
    return np.concatenate([triangles, np.array(added, dtype=np.int64)])


def _unit_rows(normals: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(normals, axis=1)
    if length.size and length.min() <= 0.0:
        i = int(np.argmin(length))
        raise ValueError(f"normals: particle {i} has a zero normal; allowed: non-zero vectors")
    return normals / length[:, None]


def film_mesh(
    positions: np.ndarray,
    normals: np.ndarray,
    support_radius: float,
    *,
    max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE,
    cocircular_tolerance: float = DEFAULT_COCIRCULAR_TOLERANCE,
    min_votes: int = 2,
) -> np.ndarray:
    """A triangle mesh of a film whose vertices are its particles (see the module docstring).

    Args:
        positions: (N, 3) particle positions, m.
        normals: (N, 3) particle normals (normalised here; oriented: the triangles are
            counter-clockwise seen from the side they point to).
        support_radius: neighbourhood radius r_c, m: neighbours within it are triangulated
            together, and no triangle edge is longer. About 3 particle spacings (the kernel
            support radius, ``lamella.surface.SUPPORT_FACTOR`` times the spacing) works well
            for quasi-uniform particles; gaps wider than it stay holes.
        max_normal_angle: neighbours whose normals differ by more are not meshed together, rad,
            in (0, pi].
        cocircular_tolerance: relative slack of the cocircularity test, >= 0 (see the module
            docstring).
        min_votes: votes (1 to 3) a triangle needs in the first selection pass.

    Returns:
        (T, 3) int64 vertex indices into ``positions``, each row counter-clockwise seen from the
        normals' side, rows sorted; the mesh is edge-manifold and consistently oriented.

    Raises:
        ValueError: a shape, a non-finite value, a zero normal or a bad parameter (the message
            names the argument).
    """
    points = as_array("positions", positions, ndim=2, width=3)
    require_finite("positions", points)
    n = points.shape[0]
    normal = as_array("normals", normals, ndim=2, width=3, count=n)
    require_finite("normals", normal)
    normal = np.ascontiguousarray(_unit_rows(normal))
    radius = positive("support_radius", support_radius, "m")
    if not 0.0 < float(max_normal_angle) <= math.pi:
        raise ValueError(f"max_normal_angle: {max_normal_angle!r} rad; allowed: (0, pi]")
    tol = float(cocircular_tolerance)
    if not (math.isfinite(tol) and tol >= 0.0):
        raise ValueError(f"cocircular_tolerance: {cocircular_tolerance!r}; allowed: >= 0")
    if min_votes not in (1, 2, 3) or isinstance(min_votes, bool):
        raise ValueError(f"min_votes: {min_votes!r}; allowed: 1, 2 or 3")
    if n < 3:
        return np.zeros((0, 3), dtype=np.int64)

    neighbors = self_neighbors(build_grid(points, radius))
    cos_max = math.cos(float(max_normal_angle))
    cap = 16
    while True:
        pairs = np.empty((n, cap, 2), dtype=np.int64)
        counts = np.empty(n, dtype=np.int64)
        _umbrellas(neighbors.offsets, neighbors.indices, points, normal, radius, cos_max, tol,
                   cap, pairs, counts)
        if counts.max() <= cap:
            break
        cap = int(counts.max())

    owner = np.repeat(np.arange(n, dtype=np.int64), counts)
    valid = np.arange(cap)[None, :] < counts[:, None]
    proposed = np.column_stack([owner, pairs[valid]])
    if proposed.shape[0] == 0:
        return np.zeros((0, 3), dtype=np.int64)
    proposed.sort(axis=1)
    if n <= _MAX_KEYED:
        keys, votes = np.unique((proposed[:, 0] * n + proposed[:, 1]) * n + proposed[:, 2],
                                return_counts=True)
        candidates = np.column_stack([keys // (n * n), keys // n % n, keys % n])
    else:
        candidates, votes = np.unique(proposed, axis=0, return_counts=True)

    a, b, c = (points[candidates[:, k]] for k in range(3))
    lengths2 = np.column_stack([np.einsum("ij,ij->i", b - a, b - a),
                                np.einsum("ij,ij->i", c - b, c - b),
                                np.einsum("ij,ij->i", a - c, a - c)])
    face = np.cross(b - a, c - a)
    side = np.einsum("ij,ij->i", face, normal[candidates].sum(axis=1))
    good = (lengths2.max(axis=1) <= radius * radius) & (side != 0.0)
    candidates, votes = candidates[good], votes[good]
    lengths2, face, side = lengths2[good], face[good], side[good]
    flip = side < 0.0
    candidates[flip] = candidates[flip][:, [0, 2, 1]]
    quality = 2.0 * math.sqrt(3.0) * np.linalg.norm(face, axis=1) / lengths2.sum(axis=1)
    if candidates.shape[0] == 0:
        return np.zeros((0, 3), dtype=np.int64)

    order = np.lexsort((candidates[:, 2], candidates[:, 1], candidates[:, 0], -quality, -votes))
    heads = candidates
    tails = candidates[:, [1, 2, 0]]
    forward = (heads * n + tails).ravel()
    reverse = (tails * n + heads).ravel()
    keys, inverse = np.unique(np.concatenate([forward, reverse]), return_inverse=True)
    t = candidates.shape[0]
    forward_id = inverse[: 3 * t].reshape(t, 3)
    reverse_id = inverse[3 * t :].reshape(t, 3)
    keep = _select(order, votes, forward_id, reverse_id, keys.shape[0], int(min_votes))
    triangles = _fill_small_holes(candidates[keep], points, normal, radius)
    # rotate each row to start at its smallest index (orientation kept), then sort the rows
    first = np.argmin(triangles, axis=1)
    rows = np.arange(triangles.shape[0])[:, None]
    triangles = triangles[rows, (first[:, None] + np.arange(3)) % 3]
    triangles = triangles[np.lexsort((triangles[:, 2], triangles[:, 1], triangles[:, 0]))]
    return np.ascontiguousarray(triangles, dtype=np.int64)


# ----------------------------------------------------------------------------------------------
# topology


def _as_triangles(triangles: object, n_vertices: int | None = None) -> np.ndarray:
    try:
        array = np.asarray(triangles)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"triangles: cannot be read as an integer array ({exc})") from None
    if array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"triangles: shape {array.shape}; allowed: (T, 3)")
    if array.dtype.kind not in "iu":
        if array.dtype.kind == "f" and np.all(np.isfinite(array)) and np.all(
                array == np.round(array)):
            array = array.astype(np.int64)
        else:
            raise ValueError(f"triangles: dtype {array.dtype}; allowed: integer vertex indices")
    array = array.astype(np.int64)
    if array.size:
        if array.min() < 0:
            raise ValueError(f"triangles: negative vertex index {int(array.min())}")
        if n_vertices is not None and array.max() >= n_vertices:
            raise ValueError(
                f"triangles: vertex index {int(array.max())} out of range for {n_vertices} "
                "vertices"
            )
        degenerate = (array[:, 0] == array[:, 1]) | (array[:, 1] == array[:, 2]) | (
            array[:, 2] == array[:, 0])
        if degenerate.any():
            raise ValueError(
                f"triangles: row {int(np.flatnonzero(degenerate)[0])} repeats a vertex"
            )
    return array


def _edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Undirected edges (E, 2) (min, max), their face counts, for each edge the number of its
    uses in the direction min -> max, and the edge of each half-edge (3T,) (row-major)."""
    heads = triangles.ravel()
    tails = triangles[:, [1, 2, 0]].ravel()
    base = int(triangles.max()) + 1 if triangles.size else 1
    keys = np.minimum(heads, tails) * base + np.maximum(heads, tails)
    unique, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    edges = np.column_stack([unique // base, unique % base]).astype(np.int64)
    up = np.bincount(inverse, weights=heads < tails, minlength=unique.shape[0]).astype(np.int64)
    return edges, counts.astype(np.int64), up, inverse


def mesh_boundary_edges(triangles: np.ndarray) -> np.ndarray:
    """The boundary edges of a triangle mesh: those of exactly one triangle, (B, 2) int64, each
    in the direction its triangle traverses it (so a consistently oriented mesh's boundary
    loops run head to tail); rows sorted."""
    tris = _as_triangles(triangles)
    _, counts, _, inverse = _edges(tris)
    out = np.column_stack([tris.ravel(), tris[:, [1, 2, 0]].ravel()])[counts[inverse] == 1]
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def _components(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    graph = coo_matrix((np.ones(rows.shape[0]), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def mesh_topology(triangles: np.ndarray, n_vertices: int) -> dict[str, int]:
    """Counts describing a triangle mesh on ``n_vertices`` vertices.

    Returns a dict of int:
        vertices: vertices used by a triangle; unused_vertices: the others.
        edges, faces: distinct undirected edges and triangles.
        boundary_edges: edges of one triangle; non_manifold_edges: edges of more than two.
        misoriented_edges: edges of two triangles that traverse it in the same direction (0
            for a consistently oriented mesh).
        non_manifold_vertices: used vertices whose triangles form more than one fan (their
            link is not a single path or cycle).
        components: connected components of the used vertices (through edges).
        boundary_loops: connected components of the boundary edges.
        euler_characteristic: vertices - edges + faces (2 for a sphere, 1 for a disk, 0 for a
            cylinder or catenoid).

    Raises:
        ValueError: ``triangles`` is not (T, 3) integer indices below ``n_vertices``.
    """
    if isinstance(n_vertices, bool) or not isinstance(n_vertices, int | np.integer) or (
            n_vertices < 0):
        raise ValueError(f"n_vertices: {n_vertices!r}; allowed: an int >= 0")
    n = int(n_vertices)
    tris = _as_triangles(triangles, n)
    used = np.zeros(n, dtype=bool)
    used[tris.ravel()] = True
    edges, counts, up, _ = _edges(tris)
    boundary = edges[counts == 1]
    two = counts == 2
    misoriented = int(np.count_nonzero(two & (up != 1)))

    if tris.shape[0]:
        labels = _components(n, edges[:, 0], edges[:, 1])
        components = int(np.unique(labels[used]).size)
        # fans: nodes are (vertex, neighbour) corners; each triangle links its two edges at
        # each of its corners
        heads = tris.ravel()
        tails = tris[:, [1, 2, 0]].ravel()
        prevs = tris[:, [2, 0, 1]].ravel()
        nodes, inverse = np.unique(np.concatenate([heads * n + tails, heads * n + prevs]),
                                   return_inverse=True)
        m = heads.shape[0]
        fan = _components(nodes.shape[0], inverse[:m], inverse[m:])
        vertex_fans = np.unique(nodes // n * (nodes.shape[0] + 1) + fan) // (nodes.shape[0] + 1)
        fans_per_vertex = np.bincount(vertex_fans, minlength=n)
        non_manifold_vertices = int(np.count_nonzero(fans_per_vertex > 1))
    else:
        components = 0
        non_manifold_vertices = 0
    if boundary.shape[0]:
        labels = _components(n, boundary[:, 0], boundary[:, 1])
        loops = int(np.unique(labels[np.unique(boundary)]).size)
    else:
        loops = 0
    v = int(np.count_nonzero(used))
    return {
        "vertices": v,
        "unused_vertices": n - v,
        "edges": int(edges.shape[0]),
        "faces": int(tris.shape[0]),
        "boundary_edges": int(boundary.shape[0]),
        "non_manifold_edges": int(np.count_nonzero(counts > 2)),
        "misoriented_edges": misoriented,
        "non_manifold_vertices": non_manifold_vertices,
        "components": components,
        "boundary_loops": loops,
        "euler_characteristic": v - int(edges.shape[0]) + int(tris.shape[0]),
    }


# ----------------------------------------------------------------------------------------------
# writers

_PLY_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-.]*")
_PLY_RESERVED = ("x", "y", "z", "nx", "ny", "nz")


def _mesh_arrays(positions: object, triangles: object) -> tuple[np.ndarray, np.ndarray]:
    points = as_array("positions", positions, ndim=2, width=3)
    require_finite("positions", points)
    return points, _as_triangles(triangles, points.shape[0])


def write_mesh_vtp(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    triangles: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    field_data: Mapping[str, object] | None = None,
) -> None:
    """Write a triangle mesh as a VTK XML PolyData file (``.vtp``) for ParaView, atomically:
    the triangles as ``<Polys>`` (no vertex cells) and per-vertex ``point_data``.

    Args:
        path: the file (replaced atomically if it exists).
        positions: (N, 3) vertex positions, m (Float64).
        triangles: (T, 3) vertex indices (``film_mesh``).
        point_data: per-vertex arrays, (N,) or (N, k), e.g. thickness in m (as ``write_vtp``).
        field_data: per-file values (as ``lamella.io.vtk.write_vtp``).

    Raises:
        ValueError: a shape, dtype, index or name is wrong (the message names the argument).
        OSError: the file cannot be written.
    """
    points, tris = _mesh_arrays(positions, triangles)
    write_vtp(path, points, point_data or {}, field_data, polys=tris, verts=False)


def write_ply(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    triangles: np.ndarray,
    scalars: Mapping[str, np.ndarray] | None = None,
    *,
    normals: np.ndarray | None = None,
) -> None:
    """Write a triangle mesh as a binary little-endian PLY file (Blender, MeshLab), atomically.

    Each vertex has the float (float32) properties x, y, z (m), then nx, ny, nz when
    ``normals`` are given, then one float property per scalar, in the order given; each face
    is a ``list uchar int vertex_indices`` of 3 indices.

    Args:
        path: the file (replaced atomically if it exists).
        positions: (N, 3) vertex positions, m.
        triangles: (T, 3) vertex indices, counter-clockwise seen from the front.
        scalars: per-vertex (N,) values by property name (letters, digits, _, -, .; not
            starting with a digit; not x, y, z, nx, ny, nz), e.g. ``{"thickness": h}`` in m.
        normals: optional (N, 3) vertex normals (normalised here).

    Raises:
        ValueError: a shape, value, index or name is wrong (the message names the argument).
        OSError: the file cannot be written.
    """
    points, tris = _mesh_arrays(positions, triangles)
    n = points.shape[0]
    columns: list[tuple[str, np.ndarray]] = [(name, points[:, k]) for k, name in
                                             enumerate("xyz")]
    if normals is not None:
        normal = as_array("normals", normals, ndim=2, width=3, count=n)
        require_finite("normals", normal)
        normal = _unit_rows(normal)
        columns += [(name, normal[:, k]) for k, name in enumerate(("nx", "ny", "nz"))]
    for name, values in (scalars or {}).items():
        where = f"scalars[{name!r}]"
        if not isinstance(name, str) or not _PLY_NAME.fullmatch(name):
            raise ValueError(
                f"{where}: the name must be letters, digits, _, - or . (not starting with a "
                "digit)"
            )
        if name in _PLY_RESERVED:
            raise ValueError(f"{where}: the name is reserved for the vertex position or normal")
        array = as_array(where, values, ndim=1, count=n)
        require_finite(where, array)
        columns.append((name, array))
    single = np.empty(n, dtype=[(name, "<f4") for name, _ in columns])
    with np.errstate(over="ignore"):
        for k, (name, values) in enumerate(columns):
            single[name] = values
            if not np.all(np.isfinite(single[name])):
                where = "positions" if k < 3 else (
                    "normals" if name in _PLY_RESERVED else f"scalars[{name!r}]")
                raise ValueError(f"{where}: values that are not finite in float32")
    if n > np.iinfo(np.int32).max:
        raise ValueError(f"positions: {n} vertices; a PLY int index holds at most 2^31 - 1")
    faces = np.empty(tris.shape[0], dtype=[("count", "u1"), ("index", "<i4", (3,))])
    faces["count"] = 3
    faces["index"] = tris
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by lamella (positions in m)",
        f"element vertex {n}",
        *[f"property float {name}" for name, _ in columns],
        f"element face {tris.shape[0]}",
        "property list uchar int vertex_indices",
        "end_header",
        "",
    ]
    data = "\n".join(header).encode("ascii") + single.tobytes() + faces.tobytes()
    atomic_write_bytes(path, data)


def add_usd_mesh(
    target: UsdPointsWriter | str | os.PathLike[str],
    frame: int,
    positions: np.ndarray,
    triangles: np.ndarray,
    primvars: Mapping[str, np.ndarray] | None = None,
    *,
    normals: np.ndarray | None = None,
    frames_per_second: float | None = None,
) -> None:
    """Add a film mesh frame to a USD file (``UsdPointsWriter.add_mesh``: a time-sampled
    ``UsdGeom.Mesh`` at ``/film/surface``).

    Args:
        target: an open ``UsdPointsWriter`` (the caller saves it), or the path of a ``.usdc``
            file: an existing file is resumed, the frame added and the file saved; a new one is
            created (then ``frames_per_second`` is required).
        frame: the frame number (time code).
        positions: (N, 3) vertex positions, m.
        triangles: (T, 3) vertex indices (``film_mesh``).
        primvars: per-vertex (N,) or (N, k) arrays by name (e.g. thickness in m).
        normals: optional (N, 3) vertex normals.
        frames_per_second: frame rate of a new file, 1/s (an existing file keeps its own).

    Raises:
        ValueError: bad input or file (the message names the argument or file).
        OSError: the file cannot be written.
    """
    from lamella.io.usd import UsdPointsWriter

    if isinstance(target, UsdPointsWriter):
        target.add_mesh(frame, positions, triangles, dict(primvars or {}), normals)
        return
    try:
        file = Path(target)
    except TypeError:
        raise ValueError(
            f"target: {type(target).__name__}; allowed: a UsdPointsWriter or a path"
        ) from None
    if file.is_file():
        from pxr import Sdf, Tf

        try:
            fps = float(Sdf.Layer.OpenAsAnonymous(str(file)).timeCodesPerSecond)
        except (Tf.ErrorException, AttributeError):
            fps = 1.0  # unreadable: UsdPointsWriter names the file in its error
        writer = UsdPointsWriter(file, fps, resume=True)
    else:
        if frames_per_second is None:
            raise ValueError(
                f"frames_per_second: required to create the new file {file} (frames/s)"
            )
        writer = UsdPointsWriter(file, frames_per_second)
    writer.add_mesh(frame, positions, triangles, dict(primvars or {}), normals)
    writer.save()
