"""Triangle meshes of films whose vertices are the particles: ``film_mesh`` (the mesher) and
``mesh_topology`` / ``mesh_boundary_edges`` (checks). The writers of these meshes live in
``lamella.io`` (``write_mesh_vtp`` in ``lamella.io.vtk``, ``write_ply`` in ``lamella.io.ply``,
``add_usd_mesh`` in ``lamella.io.usd``); the Numba kernels in ``lamella.backends.numba.mesh``.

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

import numpy as np

from lamella._validate import as_array, as_triangles, positive, require_finite, unit_normals
from lamella.backends.numba.mesh import select_triangles, umbrellas
from lamella.neighbors import build_grid, self_neighbors

__all__ = [
    "AREA_SUPPORT_FACTOR",
    "DEFAULT_COCIRCULAR_TOLERANCE",
    "DEFAULT_MAX_NORMAL_ANGLE",
    "drop_floaters",
    "film_mesh",
    "mesh_boundary_edges",
    "mesh_support_radius",
    "mesh_topology",
    "run_mesh",
]

DEFAULT_MAX_NORMAL_ANGLE = math.radians(60.0)
"""Neighbours whose normals differ by more are not meshed together, rad."""

DEFAULT_COCIRCULAR_TOLERANCE = 1e-2
"""Relative slack on a Voronoi vertex's squared circle radius within which further neighbours
count as cocircular (an ambiguous triangulation)."""

_MAX_KEYED = 2_000_000  # up to this many particles a triangle's key (a n + b) n + c fits int64

AREA_SUPPORT_FACTOR = 3.0
"""A run folder's mesh support radius per sqrt(median particle area) (``mesh_support_radius``):
about 3 particle spacings."""


def mesh_support_radius(areas: np.ndarray) -> float:
    """The support radius of a frame's mesh in a run folder, m: ``AREA_SUPPORT_FACTOR``
    sqrt(median of the particle areas ``areas``, m^2)."""
    return AREA_SUPPORT_FACTOR * math.sqrt(float(np.median(areas)))


FLOATER_TRIANGLES = 8
"""A connected piece of a run folder's mesh with fewer triangles than this, and under 1 % of
the mesh, is a floater (``drop_floaters``): a few particles of a burst's rim, meshed apart."""


def drop_floaters(triangles: np.ndarray, count: int, max_triangles: int = FLOATER_TRIANGLES,
                  max_fraction: float = 0.01) -> np.ndarray:
    """``triangles`` (T, 3) on ``count`` vertices without their floaters: the connected pieces
    (triangles joined by a shared vertex) of fewer than ``max_triangles`` triangles that are
    also under ``max_fraction`` of all (so a mesh of a few small patches keeps them); the
    order of the others is kept."""
    t = len(triangles)
    if t == 0:
        return triangles
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rows = np.repeat(np.arange(t), 3)
    incidence = coo_matrix((np.ones(3 * t), (rows, triangles.ravel())), shape=(t, count)).tocsr()
    _, labels = connected_components(incidence @ incidence.T, directed=False)
    sizes = np.bincount(labels)
    small = (sizes < max_triangles) & (sizes < max_fraction * t)
    return triangles[~small[labels]]


def run_mesh(positions: np.ndarray, normals: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """A run folder's film mesh of a frame (the files' surfaces, the Cycles renders):
    ``film_mesh`` at ``mesh_support_radius(areas)`` without its floaters (``drop_floaters``)."""
    triangles = film_mesh(positions, normals, mesh_support_radius(areas))
    return drop_floaters(triangles, len(positions))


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
    normal = np.ascontiguousarray(unit_normals("normals", normal))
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
        umbrellas(neighbors.offsets, neighbors.indices, points, normal, radius, cos_max, tol,
                  cap, pairs, counts)
        if counts.max() <= cap:
            break
        cap = int(counts.max())

    owner = np.repeat(np.arange(n, dtype=np.int64), counts)
    valid = np.arange(cap)[None, :] < counts[:, None]
    proposed = np.column_stack([owner, pairs[valid]])
    del owner, valid, pairs, neighbors  # the peak memory of a large mesh is in what follows
    if proposed.shape[0] == 0:
        return np.zeros((0, 3), dtype=np.int64)
    proposed.sort(axis=1)
    if n <= _MAX_KEYED:
        keys, votes = np.unique((proposed[:, 0] * n + proposed[:, 1]) * n + proposed[:, 2],
                                return_counts=True)
        candidates = np.column_stack([keys // (n * n), keys // n % n, keys % n])
    else:
        candidates, votes = np.unique(proposed, axis=0, return_counts=True)
    del proposed

    a, b, c = (points[candidates[:, k]] for k in range(3))
    lengths2 = np.column_stack([np.einsum("ij,ij->i", b - a, b - a),
                                np.einsum("ij,ij->i", c - b, c - b),
                                np.einsum("ij,ij->i", a - c, a - c)])
    face = np.cross(b - a, c - a)
    del b, c
    side = np.einsum("ij,ij->i", face, normal[candidates].sum(axis=1))
    good = (lengths2.max(axis=1) <= radius * radius) & (side != 0.0)
    candidates, votes = candidates[good], votes[good]
    lengths2, face, side = lengths2[good], face[good], side[good]
    del a, good
    flip = side < 0.0
    candidates[flip] = candidates[flip][:, [0, 2, 1]]
    quality = 2.0 * math.sqrt(3.0) * np.linalg.norm(face, axis=1) / lengths2.sum(axis=1)
    del face, lengths2, side, flip
    if candidates.shape[0] == 0:
        return np.zeros((0, 3), dtype=np.int64)

    order = np.lexsort((candidates[:, 2], candidates[:, 1], candidates[:, 0], -quality, -votes))
    heads = candidates
    tails = candidates[:, [1, 2, 0]]
    forward = (heads * n + tails).ravel()
    reverse = (tails * n + heads).ravel()
    keys, inverse = np.unique(np.concatenate([forward, reverse]), return_inverse=True)
    del heads, tails, forward, reverse, quality
    t = candidates.shape[0]
    forward_id = inverse[: 3 * t].reshape(t, 3)
    reverse_id = inverse[3 * t :].reshape(t, 3)
    keep = select_triangles(order, votes, forward_id, reverse_id, keys.shape[0], int(min_votes))
    triangles = _fill_small_holes(candidates[keep], points, normal, radius)
    # rotate each row to start at its smallest index (orientation kept), then sort the rows
    first = np.argmin(triangles, axis=1)
    rows = np.arange(triangles.shape[0])[:, None]
    triangles = triangles[rows, (first[:, None] + np.arange(3)) % 3]
    triangles = triangles[np.lexsort((triangles[:, 2], triangles[:, 1], triangles[:, 0]))]
    return np.ascontiguousarray(triangles, dtype=np.int64)


# ----------------------------------------------------------------------------------------------
# topology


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
    tris = as_triangles("triangles", triangles)
    _, counts, _, inverse = _edges(tris)
    out = np.column_stack([tris.ravel(), tris[:, [1, 2, 0]].ravel()])[counts[inverse] == 1]
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def _components(n: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    from scipy.sparse import coo_matrix  # SciPy only when a mesh is checked
    from scipy.sparse.csgraph import connected_components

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
    tris = as_triangles("triangles", triangles, n)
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


