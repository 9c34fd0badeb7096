"""Neighbour search: a uniform cell grid filled by a counting sort, radius queries into
compressed sparse rows (CSR), and the tangential filter of codimensional SPH.

The grid's cells have the edge length of the search radius, so a query visits at most the 27 cells
around its own, and skips those whose box lies farther than the radius. Only occupied cells exist:
an open-addressing hash table of 2^k >= 2 N slots maps cell coordinates to cells, so memory stays
O(N) however far apart the points are. Lists include the query point itself
(distance 0) when it belongs to the searched set: the self term is part of SPH sums like the
thickness; operators skip j = i themselves. Rows are in index order, so a list does not depend
on the grid that found it: ``NeighborCache`` (a Verlet list with a skin, reused across steps)
gives the very lists a fresh search gives.

Units: positions and radii in m. The Numba kernels (the counting sort, the queries, the
tangential filter) live in ``lamella.backends.numba.neighbors``; this module validates and wraps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lamella._validate import as_array, positive, require_finite
from lamella.backends.numba.fields import largest_distance2
from lamella.backends.numba.neighbors import (
    cell_coordinates,
    query_points,
    query_self,
    sort_into_cells,
    subset_csr,
    tangential_filter_csr,
    within_radius_csr,
)

__all__ = ["DEFAULT_SKIN", "CellGrid", "NeighborCache", "NeighborList", "build_grid",
           "query_radius", "radius_neighbors", "self_neighbors", "tangential_filter"]

DEFAULT_SKIN = 0.2
"""``NeighborCache``'s skin, a fraction of the search radius (measured in
``docs/design/architecture.md``, Neighbour lists)."""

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
    cells = cell_coordinates(points, origin, 1.0 / cell_size)
    table_keys, table_cell, cell_keys, start, order = sort_into_cells(cells, table - 1)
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


def self_neighbors(grid: CellGrid, radius: float | None = None) -> NeighborList:
    """Neighbours within ``radius`` (m, default the cell size) of every grid point among the
    grid points (each its own neighbour), rows in the points' original order."""
    radius = _check_radius(grid, radius)
    if grid.order.shape[0] == 0:
        return NeighborList(np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int32))
    offsets, indices = query_self(radius, grid.origin, grid.cell_size, grid.mask,
                                   grid.table_keys, grid.table_cell, grid.cell_keys,
                                   grid.cell_start, grid.sorted_positions, grid.order)
    return NeighborList(offsets, indices)


class NeighborCache:
    """Self-neighbour lists reused across steps: a Verlet list with a skin.

    The candidates are searched once within (1 + ``skin``) x the radius; each call filters them
    to the radius at the current positions. Until some particle has moved more than half the
    skin (skin x radius / 2, m) since the search, every pair now within the radius was within
    radius + skin then, so the filtered lists are exactly a fresh search's (rows in index order,
    distances computed alike). Particles are known by their ``ids``: when some have gone (a
    conversion to droplets) the candidates of the others are kept, renumbered; a particle that
    was not there at the search (an inserted one), a particle moved too far or another radius
    make a new search. ``searches``, ``subsets`` and ``reuses`` count the three cases.

    Args:
        skin: the skin as a fraction of the radius, >= 0 (0: search at every call).
    """

    def __init__(self, skin: float = DEFAULT_SKIN) -> None:
        if not (np.isfinite(skin) and skin >= 0.0):
            raise ValueError(f"skin: {skin!r}; allowed: a finite fraction of the radius >= 0")
        self.skin = float(skin)
        self.searches = self.subsets = self.reuses = 0
        self._radius = 0.0
        self._ids = np.zeros(0, dtype=np.int64)
        self._reference = np.zeros((0, 3))
        self._candidates: NeighborList | None = None

    def neighbors(self, points: np.ndarray, ids: np.ndarray, radius: float) -> NeighborList:
        """The neighbours within ``radius`` (m) of every point among ``points`` (N, 3), m (each
        its own neighbour), as ``self_neighbors(build_grid(points, radius))`` gives them;
        ``ids`` (N,) name the points (an id is one particle)."""
        points = as_array("points", points, ndim=2, width=3)
        ids = np.asarray(ids, dtype=np.int64)
        radius = positive("radius", radius, "m")
        if self.skin > 0.0 and self._candidates is not None and radius == self._radius:
            origin = self._origin(ids)
            if origin is not None and self._moved(points, origin) <= \
                    0.5 * self.skin * radius * (1.0 - 1e-9):  # a margin of 1e-9 for rounding
                if origin.size != self._ids.size or (origin != np.arange(origin.size)).any():
                    renumber = np.full(self._ids.size, -1, dtype=np.int64)
                    renumber[origin] = np.arange(origin.size)
                    offsets, indices = subset_csr(self._candidates.offsets,
                                                  self._candidates.indices, origin, renumber)
                    self._candidates = NeighborList(offsets, indices)
                    self._reference = self._reference[origin]
                    self._ids = ids.copy()
                    self.subsets += 1
                else:
                    self.reuses += 1
                offsets, indices = within_radius_csr(self._candidates.offsets,
                                                     self._candidates.indices, points, radius)
                return NeighborList(offsets, indices)
        self.searches += 1
        if self.skin == 0.0:
            return self_neighbors(build_grid(points, radius))
        self._candidates = self_neighbors(build_grid(points, radius * (1.0 + self.skin)))
        self._radius, self._ids, self._reference = radius, ids.copy(), points.copy()
        offsets, indices = within_radius_csr(self._candidates.offsets, self._candidates.indices,
                                             points, radius)
        return NeighborList(offsets, indices)

    def _origin(self, ids: np.ndarray) -> np.ndarray | None:
        """For each of ``ids``, its index among the searched particles; None if one is new."""
        if ids.shape == self._ids.shape and np.array_equal(ids, self._ids):
            return np.arange(ids.size)
        if ids.size > self._ids.size:
            return None
        order = np.argsort(self._ids, kind="stable")
        at = np.minimum(np.searchsorted(self._ids, ids, sorter=order), self._ids.size - 1)
        origin = order[at]
        return origin if np.array_equal(self._ids[origin], ids) else None

    def _moved(self, points: np.ndarray, origin: np.ndarray) -> float:
        """The largest distance of a point from where it was at the search, m."""
        return math.sqrt(largest_distance2(points, self._reference, origin))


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
    offsets, indices = query_points(queries, radius, grid.origin, grid.cell_size, grid.mask,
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
    offsets, indices = tangential_filter_csr(neighbors.offsets, neighbors.indices, positions,
                                          normals, radius, float(np.cos(max_normal_angle)))
    return NeighborList(offsets, indices)
