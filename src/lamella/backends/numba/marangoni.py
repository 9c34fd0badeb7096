"""Numba kernel of the Marangoni pair force (re-exported by ``lamella.physics.marangoni``, which
documents the pair form): in the number-density form of multiphase SPH (Hu and Adams 2006),
a_i = -(1 / (rho V_i)) sum_j n_j (P_i / sigma_i^2 + P_j / sigma_j^2) grad_w_ij in i's tangent
plane, m/s^2, with the 2-D pressure P in N/m, sigma = h / V the particles' number density per
area and n_j = 1 for a particle (a mirror ghost: its volume over its particle's). With equal
volumes it is -(1 / rho) sum_j V_j (P_i / h_i^2 + P_j / h_j^2) grad_w_ij; across a thickness
step (particles of unequal volume at one spacing) a uniform P pushes nothing.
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
                               source_thickness, source_pressure, source_own_volumes, positions,
                               tangent1, tangent2, volumes, thickness, pressure, density,
                               support_radius, kind):
    """The pair force of the module docstring in world coordinates, (N, 3), m/s^2.

    Args:
        offsets, indices: CSR lists of sources per particle (its tangential neighbours, or its
            mirror ghosts); j = i is skipped only by its zero distance.
        source_positions (M, 3), m; source_volumes (M,), m^3; source_thickness (M,), m;
            source_pressure (M,), N/m; source_own_volumes (M,), m^3 (a ghost: its particle's
            volume): the sources' fields.
        positions (N, 3), m; tangent1, tangent2 (N, 3); volumes (N,), m^3; thickness (N,), m;
            pressure: the 2-D pressure P (N,), N/m; density: rho, kg/m^3; support_radius: m;
            kind: kernel code.
    """
    n = positions.shape[0]
    out = np.empty((n, 3))
    for i in prange(n):
        pi = pressure[i] * volumes[i] * volumes[i] / (thickness[i] * thickness[i])
        au = 0.0
        av = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            u, v, r = tangent_offset(source_positions, j, positions, tangent1, tangent2, i)
            if r <= 0.0:
                continue
            f = gradient_factor(r, support_radius, kind)  # grad_w_ij = f (u, v)
            thickness_j = source_thickness[j]
            own = source_own_volumes[j]
            c = source_volumes[j] / own * (pi + source_pressure[j] * own * own
                                            / (thickness_j * thickness_j)) * f
            au -= c * u
            av -= c * v
        scale = 1.0 / (density * volumes[i])
        for d in range(3):
            out[i, d] = (au * tangent1[i, d] + av * tangent2[i, d]) * scale
    return out
