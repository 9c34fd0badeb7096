"""Numba kernels of the free film edges (wrapped by ``lamella.topology.edges``, which documents
the method): the area-weighted first moment and coverage of each particle's support, and
Monaghan's artificial viscosity in the edge band (m/s^2).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lamella.backends.numba.kernels import kernel_value
from lamella.backends.numba.pairs import gradient_factor, tangent_offset

__all__ = ["dilated_max", "edge_moments", "shock_viscosity_acceleration"]


@njit(cache=True, parallel=True)
def edge_moments(offsets, indices, source_positions, source_volumes, source_thickness,
                 positions, tangent1, tangent2, support_radius, kind):
    """Raw sums over each particle's sources (CSR rows): (N, 3) sum_j A_j W_ij (x_j - x_i)_t,
    m^3 (the area-weighted first moment, world frame), and (N,) the coverage
    sum_j A_j W_ij, -.

    Args: offsets, indices: CSR source lists; source_positions (M, 3), m; source_volumes (M,),
    m^3; source_thickness (M,), m (A_j = V_j / thickness_j); positions (N, 3), m; tangent1, tangent2
    (N, 3); support_radius, m; kind: kernel code.
    """
    n = positions.shape[0]
    moment = np.empty((n, 3))
    coverage = np.empty(n)
    for i in prange(n):
        mu = 0.0
        mv = 0.0
        c = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            u, v, r = tangent_offset(source_positions, j, positions, tangent1, tangent2, i)
            aw = source_volumes[j] / source_thickness[j] * kernel_value(kind, 2, r,
                                                                         support_radius)
            c += aw
            mu += aw * u
            mv += aw * v
        coverage[i] = c
        for d in range(3):
            moment[i, d] = mu * tangent1[i, d] + mv * tangent2[i, d]
    return moment, coverage


@njit(cache=True, parallel=True)
def shock_viscosity_acceleration(offsets, indices, positions, velocities, tangent1, tangent2,
                                 volumes, thickness, weight, signal_speed, alpha,
                                 smoothing_length, support_radius, kind):
    """Monaghan's artificial viscosity between approaching pairs, scaled by the pairs' mean
    edge weight, (N, 3) tangential accelerations, m/s^2 (symmetric: momentum-conserving).

        a_i = sum_j (w_i + w_j)/2 V_j alpha c_ij mu_ij / thickness_ij grad_w_ij,
        mu_ij = l (v_ij . x_ij) / (r^2 + 0.01 l^2) < 0,

    c_ij and thickness_ij the pair means of ``signal_speed`` (m/s) and ``thickness`` (m), l the
    smoothing length (m); volumes (N,) m^3, weight (N,) the edge weight w, alpha
    dimensionless, support_radius r_c in m, kind the kernel code.
    """
    n = positions.shape[0]
    out = np.empty((n, 3))
    ell2 = smoothing_length * smoothing_length
    for i in prange(n):
        if weight[i] <= 0.0:
            has = False
            for k in range(offsets[i], offsets[i + 1]):
                if weight[indices[k]] > 0.0:
                    has = True
                    break
            if not has:
                out[i, 0] = out[i, 1] = out[i, 2] = 0.0
                continue
        ax = 0.0
        ay = 0.0
        az = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            wij = 0.5 * (weight[i] + weight[j])
            if wij <= 0.0 or j == i:
                continue
            # (u, v) = x_j - x_i and (du, dv) = v_j - v_i in i's tangent frame: their product
            # v_ij . x_ij is the same for both signs (i - j or j - i, exact negations)
            u, v, r = tangent_offset(positions, j, positions, tangent1, tangent2, i)
            r2 = u * u + v * v
            if r2 <= 0.0:
                continue
            du, dv, _ = tangent_offset(velocities, j, velocities, tangent1, tangent2, i)
            approach = du * u + dv * v
            if approach >= 0.0:
                continue
            mu = smoothing_length * approach / (r2 + 0.01 * ell2)
            c = 0.5 * (signal_speed[i] + signal_speed[j])
            thickness_ij = 0.5 * (thickness[i] + thickness[j])
            f = gradient_factor(r, support_radius, kind)  # grad_w_ij = f (u, v)
            s = wij * volumes[j] * alpha * c * mu / thickness_ij * f
            gu = u * s
            gv = v * s
            ax += gu * tangent1[i, 0] + gv * tangent2[i, 0]
            ay += gu * tangent1[i, 1] + gv * tangent2[i, 1]
            az += gu * tangent1[i, 2] + gv * tangent2[i, 2]
        out[i, 0] = ax
        out[i, 1] = ay
        out[i, 2] = az
    return out


@njit(cache=True, parallel=True)
def dilated_max(offsets, indices, weight):
    """(N,) the largest ``weight`` (N,) over each particle's CSR neighbour list and itself."""
    n = offsets.shape[0] - 1
    out = np.empty(n)
    for i in prange(n):
        most = weight[i]
        for k in range(offsets[i], offsets[i + 1]):
            most = max(most, weight[indices[k]])
        out[i] = most
    return out
