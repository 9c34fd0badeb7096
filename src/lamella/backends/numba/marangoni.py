"""Numba kernel of the Marangoni pair force (re-exported by ``lamella.physics.marangoni``, which
documents the pair form): a_i = -(1 / rho) sum_j V_j (P_i / thickness_i^2 +
P_j / thickness_j^2) grad_w_ij in i's tangent plane, m/s^2, with the 2-D pressure P in N/m.
The Marangoni term (``lamella.terms.marangoni``) passes P = 2 (gamma_max - gamma) + p_b, with
gamma_max the film's largest tension of the step; the free-edge closure passes P = 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from lamella.backends.numba.pairs import gradient_factor, tangent_offset

__all__ = ["pair_pressure_acceleration"]


@njit(cache=True, parallel=True)
def pair_pressure_acceleration(offsets, indices, source_positions, source_volumes,
                               source_thickness, source_pressure, positions, tangent1, tangent2,
                               thickness, pressure, density, support_radius, kind):
    """-(1/rho) sum_j V_j (P_i / thickness_i^2 + P_j / thickness_j^2) grad_w_ij in world
    coordinates, (N, 3), m/s^2.

    Args:
        offsets, indices: CSR lists of sources per particle (its tangential neighbours, or its
            mirror ghosts); j = i is skipped only by its zero distance.
        source_positions (M, 3), m; source_volumes (M,), m^3; source_thickness (M,), m;
            source_pressure (M,), N/m: the sources' fields.
        positions (N, 3), m; tangent1, tangent2 (N, 3); thickness (N,), m; pressure: the 2-D
            pressure P (N,), N/m; density: rho, kg/m^3; support_radius: m; kind: kernel code.
    """
    n = positions.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        pi = pressure[i] / (thickness[i] * thickness[i])
        au = 0.0
        av = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            u, v, r = tangent_offset(source_positions, j, positions, tangent1, tangent2, i)
            if r <= 0.0:
                continue
            f = gradient_factor(r, support_radius, kind)  # grad_w_ij = f (u, v)
            thickness_j = source_thickness[j]
            c = source_volumes[j] * (pi + source_pressure[j] / (thickness_j * thickness_j)) * f
            au -= c * u
            av -= c * v
        for d in range(3):
            out[i, d] = (au * tangent1[i, d] + av * tangent2[i, d]) / density
    return out
