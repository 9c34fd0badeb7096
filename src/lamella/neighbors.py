"""Neighbour search: a hashed uniform cell grid filled by a counting sort, radius queries into
compressed sparse rows (CSR), and the tangential filter of codimensional SPH.

The grid's cells have the edge length of the search radius, so a query visits the 27 cells around
its own. Cells are hashed into a table of 2^k >= 2 N buckets, so memory stays O(N) however far
apart the points are; a bucket may hold several cells, and a query accepts only the points whose
own cell is the one it visits, so no pair is found twice. Lists include the query point itself
(distance 0) when it belongs to the searched set: the self term is part of SPH sums like the
thickness; operators skip j = i themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from lamella._validate import as_array, positive, require_finite

__all__ = ["CellGrid", "NeighborList", "build_grid", "query_radius", "radius_neighbors",
           "tangential_filter"]

_MAX_CELLS_PER_AXIS = 1e15  # beyond this, float64 cell coordinates lose integer precision


@dataclass(frozen=True, eq=False)
class NeighborList:
    """Neighbours in CSR form: the neighbours of query i are
    ``indices[offsets[i]:offsets[i + 1]]`` (indices into the searched point set)."""

    offsets: np.ndarray  # (N + 1,) int64
    indices: np.ndarray  # (nnz,) int32

    @property
    def counts(self) -> np.ndarray:
        """Number of neighbours of each query point, (N,) int64."""
        return np.diff(self.offsets)

    def __len__(self) -> int:
        return int(self.offsets.shape[0] - 1)

    def row(self, i: int) -> np.ndarray:
        """The neighbours of query point i."""
        return self.indices[self.offsets[i] : self.offsets[i + 1]]


@dataclass(frozen=True, eq=False)
class CellGrid:
    """Points counting-sorted by hashed cell.

    ``order[k]`` is the point stored at sorted slot k; the points of bucket b occupy slots
    ``bucket_start[b]:bucket_start[b + 1]``. ``sorted_positions`` and ``sorted_cells`` are the
    positions (m) and integer cell coordinates in sorted order.
    """

    origin: np.ndarray  # (3,) m
    cell_size: float  # m
    mask: int  # table size - 1 (a power of two minus one)
    order: np.ndarray  # (N,) int32
    bucket_start: np.ndarray  # (table + 1,) int64
    sorted_positions: np.ndarray  # (N, 3) float64
    sorted_cells: np.ndarray  # (N, 3) int64


@njit(cache=True, inline="always")
def _hash(cx: int, cy: int, cz: int, mask: int) -> int:
    return ((cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791)) & mask


@njit(cache=True)
def _cells(points: np.ndarray, origin: np.ndarray, inv_cell: float) -> np.ndarray:
    n = points.shape[0]
    cells = np.empty((n, 3), dtype=np.int64)
    for i in prange(n):
        for d in range(3):
            cells[i, d] = int(np.floor((points[i, d] - origin[d]) * inv_cell))
    return cells


@njit(cache=True)
def _counting_sort(cells: np.ndarray, mask: int) -> tuple[np.ndarray, np.ndarray]:
    n = cells.shape[0]
    start = np.zeros(mask + 2, dtype=np.int64)
    bucket = np.empty(n, dtype=np.int64)
    for i in range(n):
        b = _hash(cells[i, 0], cells[i, 1], cells[i, 2], mask)
        bucket[i] = b
        start[b + 1] += 1
    for b in range(mask + 1):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int32)
    for i in range(n):
        b = bucket[i]
        order[fill[b]] = i
        fill[b] += 1
    return order, start


def build_grid(points: np.ndarray, cell_size: float) -> CellGrid:
    """Counting-sort ``points`` (N, 3), m, into hashed cells of edge ``cell_size`` (m)."""
    points = as_array("points", points, ndim=2, width=3)
    require_finite("points", points)
    cell_size = positive("cell_size", cell_size, "m")
    n = points.shape[0]
    origin = points.min(axis=0) if n else np.zeros(3)
    if n:
        extent = float((points.max(axis=0) - origin).max())
        if extent / cell_size > _MAX_CELLS_PER_AXIS:
            raise ValueError(
                f"radius: {cell_size!r} m is too small for points spread over {extent:.3g} m; "
                f"allowed: radius > extent / {_MAX_CELLS_PER_AXIS:.0e}"
            )
    table = 1 << max(1, int(np.ceil(np.log2(max(2 * n, 2)))))
    cells = _cells(points, origin, 1.0 / cell_size)
    order, start = _counting_sort(cells, table - 1)
    return CellGrid(
        origin=origin,
        cell_size=cell_size,
        mask=table - 1,
        order=order,
        bucket_start=start,
        sorted_positions=np.ascontiguousarray(points[order]),
        sorted_cells=np.ascontiguousarray(cells[order]),
    )


@njit(cache=True, inline="always")
def _scan(
    q: np.ndarray,
    cq: np.ndarray,
    r2: float,
    mask: int,
    bucket_start: np.ndarray,
    sorted_positions: np.ndarray,
    sorted_cells: np.ndarray,
    order: np.ndarray,
    out: np.ndarray,
    write: bool,
) -> int:
    found = 0
    for dx in range(-1, 2):
        cx = cq[0] + dx
        for dy in range(-1, 2):
            cy = cq[1] + dy
            for dz in range(-1, 2):
                cz = cq[2] + dz
                b = _hash(cx, cy, cz, mask)
                for k in range(bucket_start[b], bucket_start[b + 1]):
                    if sorted_cells[k, 0] != cx or sorted_cells[k, 1] != cy or \
                            sorted_cells[k, 2] != cz:
                        continue
                    ex = sorted_positions[k, 0] - q[0]
                    ey = sorted_positions[k, 1] - q[1]
                    ez = sorted_positions[k, 2] - q[2]
                    if ex * ex + ey * ey + ez * ez <= r2:
                        if write:
                            out[found] = order[k]
                        found += 1
    return found


@njit(cache=True, parallel=True)
def _query(
    queries: np.ndarray,
    query_cells: np.ndarray,
    radius: float,
    mask: int,
    bucket_start: np.ndarray,
    sorted_positions: np.ndarray,
    sorted_cells: np.ndarray,
    order: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    n = queries.shape[0]
    r2 = radius * radius
    counts = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    for i in prange(n):
        counts[i + 1] = _scan(queries[i], query_cells[i], r2, mask, bucket_start,
                              sorted_positions, sorted_cells, order, dummy, False)
    offsets = np.cumsum(counts)
    indices = np.empty(offsets[n], dtype=np.int32)
    for i in prange(n):
        _scan(queries[i], query_cells[i], r2, mask, bucket_start, sorted_positions,
              sorted_cells, order, indices[offsets[i]:offsets[i + 1]], True)
    return offsets, indices


def query_radius(grid: CellGrid, queries: np.ndarray, radius: float | None = None) -> NeighborList:
    """All grid points within ``radius`` (m, default and at most the grid's cell size) of each
    query point (M, 3), m: distance <= radius, like ``scipy.spatial.cKDTree.query_ball_point``."""
    queries = as_array("queries", queries, ndim=2, width=3)
    require_finite("queries", queries)
    radius = grid.cell_size if radius is None else positive("radius", radius, "m")
    if radius > grid.cell_size:
        raise ValueError(
            f"radius: {radius!r} m exceeds the grid's cell size {grid.cell_size!r} m; "
            "allowed: radius <= cell size (build the grid with a larger cell)"
        )
    if grid.order.shape[0] == 0 or queries.shape[0] == 0:
        return NeighborList(np.zeros(queries.shape[0] + 1, dtype=np.int64),
                            np.zeros(0, dtype=np.int32))
    query_cells = _cells(queries, grid.origin, 1.0 / grid.cell_size)
    offsets, indices = _query(queries, query_cells, radius, grid.mask, grid.bucket_start,
                              grid.sorted_positions, grid.sorted_cells, grid.order)
    return NeighborList(offsets, indices)


def radius_neighbors(
    points: np.ndarray, radius: float, queries: np.ndarray | None = None
) -> NeighborList:
    """Neighbours within ``radius`` (m) among ``points`` (N, 3) of each query (default: the
    points themselves, each then its own neighbour)."""
    radius = positive("radius", radius, "m")
    grid = build_grid(points, radius)
    return query_radius(grid, grid_points(grid) if queries is None else queries, radius)


def grid_points(grid: CellGrid) -> np.ndarray:
    """The grid's points in their original order, (N, 3), m."""
    points = np.empty_like(grid.sorted_positions)
    points[grid.order] = grid.sorted_positions
    return points


@njit(cache=True, inline="always")
def _keep(i: int, j: int, positions: np.ndarray, normals: np.ndarray, r2: float,
          cos_max: float) -> bool:
    if i == j:
        return True
    if normals[i, 0] * normals[j, 0] + normals[i, 1] * normals[j, 1] + \
            normals[i, 2] * normals[j, 2] < cos_max:
        return False
    ex = positions[j, 0] - positions[i, 0]
    ey = positions[j, 1] - positions[i, 1]
    ez = positions[j, 2] - positions[i, 2]
    e_n = ex * normals[i, 0] + ey * normals[i, 1] + ez * normals[i, 2]
    return ex * ex + ey * ey + ez * ez - e_n * e_n < r2


@njit(cache=True, parallel=True)
def _tangential_filter(offsets: np.ndarray, indices: np.ndarray, positions: np.ndarray,
                       normals: np.ndarray, radius: float, cos_max: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    n = offsets.shape[0] - 1
    r2 = radius * radius
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in prange(n):
        c = 0
        for k in range(offsets[i], offsets[i + 1]):
            if _keep(i, indices[k], positions, normals, r2, cos_max):
                c += 1
        counts[i + 1] = c
    new_offsets = np.cumsum(counts)
    new_indices = np.empty(new_offsets[n], dtype=np.int32)
    for i in prange(n):
        c = new_offsets[i]
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if _keep(i, j, positions, normals, r2, cos_max):
                new_indices[c] = j
                c += 1
    return new_offsets, new_indices


def tangential_filter(
    neighbors: NeighborList,
    positions: np.ndarray,
    normals: np.ndarray,
    radius: float,
    max_normal_angle: float,
) -> NeighborList:
    """The tangential neighbours: j stays a neighbour of i if n_i . n_j >= cos(max_normal_angle)
    and the projection of x_j - x_i on i's tangent plane is shorter than ``radius`` (m).

    Args:
        neighbors: candidate lists of a self-search on ``positions`` (N, 3), m.
        normals: (N, 3) unit normals.
        radius: projected-distance cut, m (the kernel support radius).
        max_normal_angle: largest angle between the normals of neighbours, radians, in (0, pi].
    """
    positions = as_array("positions", positions, ndim=2, width=3)
    normals = as_array("normals", normals, ndim=2, width=3, count=positions.shape[0])
    if len(neighbors) != positions.shape[0]:
        raise ValueError(f"neighbors: {len(neighbors)} rows for {positions.shape[0]} positions")
    radius = positive("radius", radius, "m")
    if not 0.0 < max_normal_angle <= np.pi:
        raise ValueError(f"max_normal_angle: {max_normal_angle!r} rad; allowed: (0, pi]")
    offsets, indices = _tangential_filter(neighbors.offsets, neighbors.indices, positions,
                                          normals, radius, float(np.cos(max_normal_angle)))
    return NeighborList(offsets, indices)
