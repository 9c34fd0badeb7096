"""Film thickness from the particle distribution (the paper's key idea).

    h_i = sum_j V_j W(|P_i (x_i - x_j)|)      (m; V_j in m^3, the 2-D kernel W in 1/m^2)

over i's tangential neighbours, the self term j = i included, with P_i the projector on i's tangent
plane. The area of particle i is A_i = V_i / h_i (m^2). Near a rim the sum lacks the support the
wire cuts off (measured -25 %); mirror ghosts (``lamella.boundary.mirror_ghosts``) add it back.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.kernels import kernel_value

__all__ = ["projected_density"]


@njit(cache=True, parallel=True)
def projected_density(offsets, indices, source_positions, source_volumes, positions, normals,
                      support_radius, kind):
    """sum_j V_j W(|P_i (x_i - x_j)|) for each query i, m, over CSR rows into the sources.

    Args:
        offsets, indices: CSR lists of sources per query (a tangential list of the particles
            themselves, or a radius search into ghosts).
        source_positions (M, 3), m; source_volumes (M,), m^3.
        positions (N, 3), m; normals (N, 3): the queries and their tangent planes.
        support_radius: r_c, m. kind: kernel code.
    """
    n = positions.shape[0]
    out = np.zeros(n)
    for i in prange(n):
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            ex = source_positions[j, 0] - positions[i, 0]
            ey = source_positions[j, 1] - positions[i, 1]
            ez = source_positions[j, 2] - positions[i, 2]
            e_n = ex * nx + ey * ny + ez * nz
            r2 = max(0.0, ex * ex + ey * ey + ez * ez - e_n * e_n)
            total += source_volumes[j] * kernel_value(kind, 2, math.sqrt(r2), support_radius)
        out[i] = total
    return out
