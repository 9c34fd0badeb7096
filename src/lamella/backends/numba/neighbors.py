"""Numba kernels of the neighbour search (wrapped by ``lamella.neighbors``, which documents
it): cell coordinates and the counting sort into an open-addressing hash table of cells, radius
queries into compressed sparse rows (CSR; counted, then filled), and the tangential filter.

Units: positions, radii and cell sizes in m; normals are unit vectors.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lamella.backends.numba.pairs import projected_distance2

__all__ = ["cell_coordinates", "query_points", "query_self", "sort_into_cells",
           "subset_csr", "tangential_filter_csr", "within_radius_csr"]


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
def cell_coordinates(points: np.ndarray, origin: np.ndarray, inv_cell: float) -> np.ndarray:
    """Integer cell coordinates (N, 3) int64 of ``points`` (N, 3), m, in cells of edge
    1 / ``inv_cell`` (m) from ``origin`` (3,), m."""
    n = points.shape[0]
    cells = np.empty((n, 3), dtype=np.int64)
    for i in prange(n):
        for d in range(3):
            cells[i, d] = int(np.floor((points[i, d] - origin[d]) * inv_cell))
    return cells


@njit(cache=True)
def sort_into_cells(cells: np.ndarray, mask: int):
    """Counting sort of points by their cell coordinates ``cells`` (N, 3) into a hash table of
    ``mask + 1`` slots: table_keys, table_cell, cell_keys, cell_start and order of
    ``lamella.neighbors.CellGrid``."""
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
def query_self(radius, origin, cell_size, mask, table_keys, table_cell, cell_keys, cell_start,
               sorted_positions, order):
    """CSR neighbours of every grid point among the grid points, cell by cell: the 27 stencil
    cells are looked up once per cell."""
    n = order.shape[0]
    r2 = radius * radius
    counts = np.empty(n + 1, dtype=np.int64)  # every entry set below: np.zeros would be
    counts[0] = 0  # a parallel region of its own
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
                    row = indices[offsets[i]:offsets[i + 1]]
                    _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start, sorted_positions,
                          order, row, True)
                    _sort_row(row)
                else:
                    counts[i + 1] = _scan(q, fx, fy, fz, cells, cell_size, r2, cell_start,
                                          sorted_positions, order, dummy, False)
    return offsets, indices


@njit(cache=True, inline="always")
def _sort_row(row: np.ndarray) -> None:
    """Insertion sort of one neighbour row (a few dozen indices) in place: rows in index order
    do not depend on the grid the search used."""
    for a in range(1, row.shape[0]):
        value = row[a]
        b = a - 1
        while b >= 0 and row[b] > value:
            row[b + 1] = row[b]
            b -= 1
        row[b + 1] = value


@njit(cache=True, parallel=True)
def within_radius_csr(offsets: np.ndarray, indices: np.ndarray, positions: np.ndarray,
                      radius: float) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists (offsets, indices) of the candidates j with |x_j - x_i| <= ``radius`` (m), in
    the candidates' order; the distance is computed as ``query_self`` computes it."""
    n = offsets.shape[0] - 1
    r2 = radius * radius
    counts = np.empty(n + 1, dtype=np.int64)  # every entry set below: np.zeros would be
    counts[0] = 0  # a parallel region of its own
    for write in (False, True):
        if write:
            new_offsets = np.cumsum(counts)
            new_indices = np.empty(new_offsets[n], dtype=np.int32)
        else:
            new_offsets = counts
            new_indices = np.empty(0, dtype=np.int32)
        for i in prange(n):
            c = new_offsets[i] if write else 0
            for k in range(offsets[i], offsets[i + 1]):
                j = indices[k]
                ex = positions[j, 0] - positions[i, 0]
                ey = positions[j, 1] - positions[i, 1]
                ez = positions[j, 2] - positions[i, 2]
                if ex * ex + ey * ey + ez * ez <= r2:
                    if write:
                        new_indices[c] = j
                    c += 1
            if not write:
                counts[i + 1] = c
    return new_offsets, new_indices


@njit(cache=True, parallel=True)
def query_points(queries, radius, origin, cell_size, mask, table_keys, table_cell, cell_start,
                 sorted_positions, order):
    """CSR neighbours (offsets, indices) among the grid points of the query points (M, 3), m,
    within ``radius`` (m)."""
    n = queries.shape[0]
    r2 = radius * radius
    inv_cell = 1.0 / cell_size
    counts = np.empty(n + 1, dtype=np.int64)  # every entry set below: np.zeros would be
    counts[0] = 0  # a parallel region of its own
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


@njit(cache=True, inline="always")
def _keep(i: int, j: int, positions: np.ndarray, normals: np.ndarray, r2: float,
          cos_max: float) -> bool:
    if i == j:
        return True
    if normals[i, 0] * normals[j, 0] + normals[i, 1] * normals[j, 1] + \
            normals[i, 2] * normals[j, 2] < cos_max:
        return False
    return projected_distance2(positions, j, positions, normals, i) <= r2


@njit(cache=True, parallel=True)
def tangential_filter_csr(offsets: np.ndarray, indices: np.ndarray, positions: np.ndarray,
                          normals: np.ndarray, radius: float, cos_max: float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists (offsets, indices) of the candidates j that ``_keep``: j = i, or
    n_i . n_j >= ``cos_max`` and |P_i (x_j - x_i)| <= ``radius`` (m)."""
    n = offsets.shape[0] - 1
    r2 = radius * radius
    counts = np.empty(n + 1, dtype=np.int64)  # every entry set below: np.zeros would be
    counts[0] = 0  # a parallel region of its own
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


@njit(cache=True, parallel=True)
def subset_csr(offsets: np.ndarray, indices: np.ndarray, origin: np.ndarray,
               renumber: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The CSR lists of a subset of the points: new point k is old point ``origin[k]``, old
    point j is new point ``renumber[j]`` (-1: gone); rows in (new) index order."""
    n = origin.shape[0]
    counts = np.empty(n + 1, dtype=np.int64)  # every entry set below: np.zeros would be
    counts[0] = 0  # a parallel region of its own
    for k in prange(n):
        c = 0
        for q in range(offsets[origin[k]], offsets[origin[k] + 1]):
            if renumber[indices[q]] >= 0:
                c += 1
        counts[k + 1] = c
    new_offsets = np.cumsum(counts)
    new_indices = np.empty(new_offsets[n], dtype=np.int32)
    for k in prange(n):
        c = new_offsets[k]
        for q in range(offsets[origin[k]], offsets[origin[k] + 1]):
            j = renumber[indices[q]]
            if j >= 0:
                new_indices[c] = j
                c += 1
        _sort_row(new_indices[new_offsets[k]:new_offsets[k + 1]])
    return new_offsets, new_indices
