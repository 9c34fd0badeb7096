"""Neighbour search: a uniform cell grid filled by a counting sort, radius queries into
compressed sparse rows (CSR), and the tangential filter of codimensional SPH.

The grid's cells have the edge length of the search radius, so a query visits at most the 27 cells
around its own, and skips those whose box lies farther than the radius. Only occupied cells exist:
an open-addressing hash table of 2^k >= 2 N slots maps cell coordinates to cells, so memory stays
O(N) however far apart the points are. Lists include the query point itself
(distance 0) when it belongs to the searched set: the self term is part of SPH sums like the
thickness; operators skip j = i themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from lamella._validate import as_array, positive, require_finite

__all__ = ["CellGrid", "NeighborList", "build_grid", "query_radius", "radius_neighbors",
           "self_neighbors", "tangential_filter"]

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
    """Points counting-sorted by cell, with an open-addressing hash table from cell coordinates to
    cells.

    ``order[k]`` is the point stored at sorted slot k; the points of cell c occupy slots
    ``cell_start[c]:cell_start[c + 1]``. Table slot s holds cell ``table_cell[s]`` (-1: empty)
    with integer coordinates ``table_keys[s]``.
    """

    origin: np.ndarray  # (3,) m
    cell_size: float  # m
    mask: int  # table size - 1 (a power of two minus one)
    table_keys: np.ndarray  # (table, 3) int64
    table_cell: np.ndarray  # (table,) int32
    cell_keys: np.ndarray  # (cells, 3) int64, the integer coordinates of each cell
    cell_start: np.ndarray  # (cells + 1,) int64
    order: np.ndarray  # (N,) int32
    sorted_positions: np.ndarray  # (N, 3) float64, m


@njit(cache=True, inline="always")
def _hash(cx: int, cy: int, cz: int, mask: int) -> int:
    return ((cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791)) & mask


@njit(cache=True, inline="always")
def _find(cx: int, cy: int, cz: int, mask: int, table_keys: np.ndarray,
          table_cell: np.ndarray) -> int:
    """The table slot of cell (cx, cy, cz), or of the empty slot where it would go."""
    slot = _hash(cx, cy, cz, mask)
    while table_cell[slot] >= 0 and (table_keys[slot, 0] != cx or table_keys[slot, 1] != cy
                                     or table_keys[slot, 2] != cz):
        slot = (slot + 1) & mask
    return slot


@njit(cache=True, parallel=True)
def _cells(points: np.ndarray, origin: np.ndarray, inv_cell: float) -> np.ndarray:
    n = points.shape[0]
    cells = np.empty((n, 3), dtype=np.int64)
    for i in prange(n):
        for d in range(3):
            cells[i, d] = int(np.floor((points[i, d] - origin[d]) * inv_cell))
    return cells


@njit(cache=True)
def _sort_into_cells(cells: np.ndarray, mask: int):
    n = cells.shape[0]
    table_keys = np.empty((mask + 1, 3), dtype=np.int64)
    table_cell = np.full(mask + 1, -1, dtype=np.int32)
    cell_of = np.empty(n, dtype=np.int32)
    cell_keys = np.empty((n, 3), dtype=np.int64)
    count = 0
    for i in range(n):
        slot = _find(cells[i, 0], cells[i, 1], cells[i, 2], mask, table_keys, table_cell)
        if table_cell[slot] < 0:
            table_cell[slot] = count
            for d in range(3):
                table_keys[slot, d] = cells[i, d]
                cell_keys[count, d] = cells[i, d]
            count += 1
        cell_of[i] = table_cell[slot]
    start = np.zeros(count + 1, dtype=np.int64)
    for i in range(n):
        start[cell_of[i] + 1] += 1
    for c in range(count):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int32)
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    return table_keys, table_cell, cell_keys[:count].copy(), start, order


def build_grid(points: np.ndarray, cell_size: float) -> CellGrid:
    """Counting-sort ``points`` (N, 3), m, into cells of edge ``cell_size`` (m)."""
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
    table_keys, table_cell, cell_keys, start, order = _sort_into_cells(cells, table - 1)
    return CellGrid(
        origin=origin,
        cell_size=cell_size,
        mask=table - 1,
        table_keys=table_keys,
        table_cell=table_cell,
        cell_keys=cell_keys,
        cell_start=start,
        order=order,
        sorted_positions=np.ascontiguousarray(points[order]),
    )


@njit(cache=True, inline="always")
def _stencil(cx, cy, cz, mask, table_keys, table_cell, cells):
    """The cells (or -1) of the 27 cells around (cx, cy, cz), into ``cells`` (27,)."""
    m = 0
    for dx in range(-1, 2):
        for dy in range(-1, 2):
            for dz in range(-1, 2):
                slot = _find(cx + dx, cy + dy, cz + dz, mask, table_keys, table_cell)
                cells[m] = table_cell[slot]
                m += 1


@njit(cache=True, inline="always")
def _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start, sorted_positions, order, out, write):
    """Count (and with ``write``, store) the points within the radius of q among the 27 stencil
    cells, skipping cells whose box lies farther than the radius; (fx, fy, fz) is q's offset
    from its own cell's lower corner, m."""
    found = 0
    m = 0
    for dx in range(-1, 2):
        ax = fx if dx < 0 else (cell_size - fx if dx > 0 else 0.0)
        for dy in range(-1, 2):
            ay = fy if dy < 0 else (cell_size - fy if dy > 0 else 0.0)
            axy = ax * ax + ay * ay
            for dz in range(-1, 2):
                cell = cells[m]
                m += 1
                if cell < 0:
                    continue
                az = fz if dz < 0 else (cell_size - fz if dz > 0 else 0.0)
                if axy + az * az > r2:
                    continue
                for k in range(cell_start[cell], cell_start[cell + 1]):
                    ex = sorted_positions[k, 0] - q[0]
                    ey = sorted_positions[k, 1] - q[1]
                    ez = sorted_positions[k, 2] - q[2]
                    if ex * ex + ey * ey + ez * ez <= r2:
                        if write:
                            out[found] = order[k]
                        found += 1
    return found


@njit(cache=True, parallel=True)
def _query_self(radius, origin, cell_size, mask, table_keys, table_cell, cell_keys, cell_start,
                sorted_positions, order):
    """CSR neighbours of every grid point among the grid points, cell by cell: the 27 stencil
    cells are looked up once per cell."""
    n = order.shape[0]
    r2 = radius * radius
    counts = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    cell_count = cell_start.shape[0] - 1
    for write in (False, True):
        if write:
            offsets = np.cumsum(counts)
            indices = np.empty(offsets[n], dtype=np.int32)
        else:
            offsets = counts
            indices = dummy
        for c in prange(cell_count):
            cells = np.empty(27, dtype=np.int32)
            cx, cy, cz = cell_keys[c, 0], cell_keys[c, 1], cell_keys[c, 2]
            _stencil(cx, cy, cz, mask, table_keys, table_cell, cells)
            for k in range(cell_start[c], cell_start[c + 1]):
                q = sorted_positions[k]
                fx = q[0] - origin[0] - cx * cell_size
                fy = q[1] - origin[1] - cy * cell_size
                fz = q[2] - origin[2] - cz * cell_size
                i = order[k]
                if write:
                    _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start, sorted_positions,
                          order, indices[offsets[i]:offsets[i + 1]], True)
                else:
                    counts[i + 1] = _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start,
                                          sorted_positions, order, dummy, False)
    return offsets, indices


@njit(cache=True, parallel=True)
def _query(queries, radius, origin, cell_size, mask, table_keys, table_cell, cell_start,
           sorted_positions, order):
    """CSR neighbours among the grid points of arbitrary query points."""
    n = queries.shape[0]
    r2 = radius * radius
    inv_cell = 1.0 / cell_size
    counts = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    for write in (False, True):
        if write:
            offsets = np.cumsum(counts)
            indices = np.empty(offsets[n], dtype=np.int32)
        else:
            offsets = counts
            indices = dummy
        for i in prange(n):
            cells = np.empty(27, dtype=np.int32)
            q = queries[i]
            cx = int(np.floor((q[0] - origin[0]) * inv_cell))
            cy = int(np.floor((q[1] - origin[1]) * inv_cell))
            cz = int(np.floor((q[2] - origin[2]) * inv_cell))
            _stencil(cx, cy, cz, mask, table_keys, table_cell, cells)
            fx = q[0] - origin[0] - cx * cell_size
            fy = q[1] - origin[1] - cy * cell_size
            fz = q[2] - origin[2] - cz * cell_size
            if write:
                _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start, sorted_positions, order,
                      indices[offsets[i]:offsets[i + 1]], True)
            else:
                counts[i + 1] = _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start,
                                      sorted_positions, order, dummy, False)
    return offsets, indices


def self_neighbors(grid: CellGrid, radius: float | None = None) -> NeighborList:
    """Neighbours within ``radius`` (m, default the cell size) of every grid point among the
    grid points (each its own neighbour), rows in the points' original order."""
    radius = _check_radius(grid, radius)
    if grid.order.shape[0] == 0:
        return NeighborList(np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int32))
    offsets, indices = _query_self(radius, grid.origin, grid.cell_size, grid.mask,
                                   grid.table_keys, grid.table_cell, grid.cell_keys,
                                   grid.cell_start, grid.sorted_positions, grid.order)
    return NeighborList(offsets, indices)


def _check_radius(grid: CellGrid, radius: float | None) -> float:
    radius = grid.cell_size if radius is None else positive("radius", radius, "m")
    if radius > grid.cell_size:
        raise ValueError(
            f"radius: {radius!r} m exceeds the grid's cell size {grid.cell_size!r} m; "
            "allowed: radius <= cell size (build the grid with a larger cell)"
        )
    return radius


def query_radius(grid: CellGrid, queries: np.ndarray, radius: float | None = None) -> NeighborList:
    """All grid points within ``radius`` (m, default and at most the grid's cell size) of each
    query point (M, 3), m: distance <= radius, like ``scipy.spatial.cKDTree.query_ball_point``."""
    queries = as_array("queries", queries, ndim=2, width=3)
    require_finite("queries", queries)
    radius = _check_radius(grid, radius)
    m = queries.shape[0]
    if grid.order.shape[0] == 0 or m == 0:
        return NeighborList(np.zeros(m + 1, dtype=np.int64), np.zeros(0, dtype=np.int32))
    extent = float(np.abs(queries - grid.origin).max())
    if extent / grid.cell_size > _MAX_CELLS_PER_AXIS:
        raise ValueError(f"queries: a query lies {extent:.3g} m from the points, too far for "
                         f"cells of {grid.cell_size!r} m")
    offsets, indices = _query(queries, radius, grid.origin, grid.cell_size, grid.mask,
                              grid.table_keys, grid.table_cell, grid.cell_start,
                              grid.sorted_positions, grid.order)
    return NeighborList(offsets, indices)


def radius_neighbors(
    points: np.ndarray, radius: float, queries: np.ndarray | None = None
) -> NeighborList:
    """Neighbours within ``radius`` (m) among ``points`` (N, 3) of each query (default: the
    points themselves, each then its own neighbour)."""
    radius = positive("radius", radius, "m")
    grid = build_grid(points, radius)
    return self_neighbors(grid) if queries is None else query_radius(grid, queries)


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
    return ex * ex + ey * ey + ez * ez - e_n * e_n <= r2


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
    and the projection of x_j - x_i on i's tangent plane is no longer than ``radius`` (m).

    With candidates from a 3-D search of the same radius the projected test always passes (a
    projection is never longer), so the lists stay symmetric (j lists i when i lists j): pair
    sums over them conserve what they exchange exactly.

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
