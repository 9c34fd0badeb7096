"""Numba kernels of the film thickness and the XSPH smoothing (re-exported by
``lamella.physics.thickness``, which documents the thickness): the projected-density sum
thickness_i = sum_j V_j W(|P_i (x_i - x_j)|) (m) and the XSPH velocities (m/s,
``xsph_velocity`` below; used by ``lamella.stages.integrate`` when ``FilmParameters.xsph`` > 0).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.backends.numba.kernels import kernel_value
from lamella.backends.numba.pairs import projected_distance2

__all__ = ["projected_density", "xsph_velocity"]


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
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            r2 = max(0.0, projected_distance2(source_positions, j, positions, normals, i))
            total += source_volumes[j] * kernel_value(kind, 2, math.sqrt(r2), support_radius)
        out[i] = total
    return out


@njit(cache=True, parallel=True)
def xsph_velocity(offsets, indices, positions, normals, volumes, thickness, velocities,
                  factor, support_radius, kind):
    """XSPH-smoothed velocities (N, 3), m/s:
    v_i + factor sum_j (2 V_j / (thickness_i + thickness_j)) W_ij (v_j - v_i), with W_ij the 2-D
    kernel (1/m^2) of the projected distance.

    With m_i = rho V_i, the mass-weighted pair weight 2 rho V_i V_j W_ij /
    (thickness_i + thickness_j) is symmetric, so sum_i m_i (smoothed - v_i) = 0 on a flat film
    (where W_ij = W_ji): the smoothing moves particles without moving the film's centre of mass.

    Args: offsets, indices: tangential CSR lists; positions (N, 3), m; normals (N, 3);
    volumes (N,), m^3; thickness (N,), m; velocities (N, 3), m/s; factor: dimensionless;
    support_radius: r_c, m; kind: kernel code.
    """
    n = positions.shape[0]
    out = velocities.copy()
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            r = math.sqrt(max(0.0, projected_distance2(positions, j, positions, normals, i)))
            w = factor * 2.0 * volumes[j] / (thickness[i] + thickness[j]) * \
                kernel_value(kind, 2, r, support_radius)
            for d in range(3):
                out[i, d] += w * (velocities[j, d] - velocities[i, d])
    return out
