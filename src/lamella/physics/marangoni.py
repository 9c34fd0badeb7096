"""Marangoni force: the tangential acceleration 2 grad_s(gamma) / (rho h) of a film whose two
interfaces pull with the tension gamma each.

Written as the gradient of a 2-D pressure P = 2 (gamma0 - gamma) + p_b (N/m), a = -grad_s(P) /
(rho h), which is the same force since gamma0 and the background pressure p_b are constants, in
the symmetric, momentum-conserving SPH pair form:

    a_i = -(1 / rho) sum_j V_j (P_i / h_i^2 + P_j / h_j^2) grad_w_ij      (projected on i's plane)

Near a wire the rims' mirror ghosts take part as sources with the fields of the particles they
mirror, so that the film pushes on its mirror image as on more film (no net push into the wire).

P >= p_b > 0 for both equations of state, so the pair force is repulsive and the particles stay
regular: the tensile instability of the uniform tension (a negative pressure -2 gamma0) never
enters, and p_b (``FilmParameters.background_pressure``) keeps a film without surfactant regular
too (PHYSICS.md 3d measured this form against hyperviscosity, XSPH and shifting).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.kernels import kernel_gradient

__all__ = ["pair_pressure_acceleration"]


@njit(cache=True, parallel=True)
def pair_pressure_acceleration(offsets, indices, source_positions, source_volumes,
                               source_thickness, source_pressure, positions, tangent1, tangent2,
                               thickness, pressure, density, support_radius, kind):
    """-(1/rho) sum_j V_j (P_i/h_i^2 + P_j/h_j^2) grad_w_ij in world coordinates, (N, 3), m/s^2.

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
            ex = source_positions[j, 0] - positions[i, 0]
            ey = source_positions[j, 1] - positions[i, 1]
            ez = source_positions[j, 2] - positions[i, 2]
            u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
            v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
            r = math.sqrt(u * u + v * v)
            if r <= 0.0:
                continue
            f = -kernel_gradient(kind, 2, r, support_radius) / r  # grad_w_ij = f (u, v)
            hj = source_thickness[j]
            c = source_volumes[j] * (pi + source_pressure[j] / (hj * hj)) * f
            au -= c * u
            av -= c * v
        for d in range(3):
            out[i, d] = (au * tangent1[i, d] + av * tangent2[i, d]) / density
    return out
