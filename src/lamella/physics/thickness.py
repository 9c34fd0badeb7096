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

__all__ = ["advect_thickness", "match_volume", "projected_density", "xsph_velocity"]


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


def advect_thickness(advected: np.ndarray, measured: np.ndarray, divergence: np.ndarray,
                     dt: float, blend_rate: float) -> np.ndarray:
    """The advected thickness after one step, m: Dh/Dt = -h div_s(u) integrated exactly over the
    step (h e^(-dt div u), always positive), then relaxed towards the thickness from the
    particle distribution at ``blend_rate`` (1/s).

    Args:
        advected: h_hat (N,), m. measured: h from sum V W (N,), m. divergence: div_s(u) (N,),
        1/s. dt: s. blend_rate: 1/s.
    """
    out = advected * np.exp(-dt * divergence)
    out += min(1.0, dt * blend_rate) * (measured - out)
    return out


def match_volume(advected: np.ndarray, measured: np.ndarray, volumes: np.ndarray) -> np.ndarray:
    """``advected`` scaled so that sum_i A_i h_i = sum_i V_i with A_i = V_i / measured_i: the
    liquid volume the advected thickness describes stays the particles' volume exactly."""
    return advected * (volumes.sum() / (volumes * advected / measured).sum())


@njit(cache=True, parallel=True)
def xsph_velocity(offsets, indices, positions, normals, volumes, thickness, velocities,
                  factor, support_radius, kind):
    """XSPH-smoothed velocities v_i + factor sum_j (2 V_j / (h_i + h_j)) W_ij (v_j - v_i), m/s.

    The pair weight V_i V_j W_ij / (h_i + h_j) is symmetric, so sum_i m_i (smoothed - v_i) = 0
    on a flat film: the smoothing moves particles without moving the film's centre of mass.
    """
    n = positions.shape[0]
    out = velocities.copy()
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            ex = positions[j, 0] - positions[i, 0]
            ey = positions[j, 1] - positions[i, 1]
            ez = positions[j, 2] - positions[i, 2]
            e_n = ex * normals[i, 0] + ey * normals[i, 1] + ez * normals[i, 2]
            r = math.sqrt(max(0.0, ex * ex + ey * ey + ez * ez - e_n * e_n))
            w = factor * 2.0 * volumes[j] / (thickness[i] + thickness[j]) * \
                kernel_value(kind, 2, r, support_radius)
            for d in range(3):
                out[i, d] += w * (velocities[j, d] - velocities[i, d])
    return out
