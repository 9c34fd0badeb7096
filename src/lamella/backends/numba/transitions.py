"""Numba kernel of the film <-> droplet transitions (wrapped by ``lamella.topology.transitions``,
which documents them): per-particle neighbourhood statistics (free neighbours, nearest-neighbour
distance in m).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lamella.backends.numba.pairs import offset

__all__ = ["neighbourhood_stats"]


@njit(cache=True, parallel=True)
def neighbourhood_stats(offsets, indices, positions, free):
    """Per particle: the number of free particles among its neighbours (itself included when
    free), and the distance to its nearest other neighbour, m (inf without one)."""
    n = offsets.size - 1
    count = np.empty(n, dtype=np.int64)
    nearest = np.empty(n)
    for i in prange(n):
        c = 0
        best = np.inf
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if free[j]:
                c += 1
            if j != i:
                ex, ey, ez = offset(positions, j, positions, i)
                d = ex * ex + ey * ey + ez * ez
                if d < best:
                    best = d
        count[i] = c
        nearest[i] = np.sqrt(best)
    return count, nearest
