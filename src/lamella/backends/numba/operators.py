"""Numba kernels of the surface differential operators (wrapped by ``lamella.operators``,
which documents the forms): gradient, divergence and Laplace-Beltrami in each particle's tangent
frame, and the conservative pair Laplacian (``pair_weights``, ``pair_exchange``).

Notation: (u, v) = x_ij~, the offset x_j - x_i in i's frame (m, ``pairs.tangent_offset``);
F_ij = -(dW/dr) / r (1/m^4, ``pairs.gradient_factor``); A_j = V_j / thickness_j (m^2, ``areas``);
``support_radius`` r_c in m. The form is an integer code (``DIFFERENCE``, ``CORRECTED``, ...).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.backends.numba.geometry import (
    CHUNK,
    MIN_FIT_NEIGHBORS,
    cholesky_in_place,
    cholesky_solve,
    fit_matrix,
)
from lamella.backends.numba.pairs import gradient_factor, offset, tangent_offset

__all__ = ["BROOKSHAW", "CORRECTED", "DIFFERENCE", "FIT", "PAPER", "SYMMETRIC", "central_exchange",
           "divergence", "exchange_rate", "gradient", "laplacian", "pair_exchange",
           "pair_weights", "shift_exchange", "upwind_exchange"]

DIFFERENCE, CORRECTED, SYMMETRIC, FIT, BROOKSHAW, PAPER = range(6)
_SINGULAR = 1e-10  # det(M) below this times trace(M)^2: no renormalisation


@njit(cache=True, inline="always")
def _pair(i, j, positions, tangent1, tangent2, support_radius, kind):
    """(u, v) of x_j - x_i in i's frame, m, and F_ij = -(dW/dr)/r, 1/m^4 (0 at r = 0)."""
    u, v, r = tangent_offset(positions, j, positions, tangent1, tangent2, i)
    return u, v, gradient_factor(r, support_radius, kind)


@njit(cache=True, inline="always")
def _renormalisation(i, offsets, indices, positions, tangent1, tangent2, areas,
                     support_radius, kind):
    """L_i = [sum_j A_j grad_w_ij (x) x_ij~]^-1 as (l00, l01, l10, l11), and whether it exists.
    grad_w_ij = F_ij (u, v), so the matrix is symmetric."""
    m00 = m01 = m11 = 0.0
    for k in range(offsets[i], offsets[i + 1]):
        j = indices[k]
        if j == i:
            continue
        u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
        af = areas[j] * f
        m00 += af * u * u
        m01 += af * u * v
        m11 += af * v * v
    return _inverse(m00, m01, m11)


@njit(cache=True, inline="always")
def _inverse(m00, m01, m11):
    """The inverse of the symmetric [[m00, m01], [m01, m11]] as (l00, l01, l10, l11), and
    whether it exists (the identity where it is near singular)."""
    det = m00 * m11 - m01 * m01
    trace = m00 + m11
    if not det > _SINGULAR * trace * trace:
        return 1.0, 0.0, 0.0, 1.0, False
    inv = 1.0 / det
    return m11 * inv, -m01 * inv, -m01 * inv, m00 * inv, True


@njit(cache=True, inline="always")
def _gradient_one(form, i, offsets, indices, positions, tangent1, tangent2, areas, thickness,
                  support_radius, kind, values, out):
    """Gradient of every component of ``values`` at particle i into ``out`` (m, 2)."""
    m = values.shape[1]
    out[:, :] = 0.0
    for k in range(offsets[i], offsets[i + 1]):
        j = indices[k]
        if j == i:
            continue
        u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
        for c in range(m):
            if form == SYMMETRIC:
                weight = areas[j] * (values[i, c] * thickness[j] / thickness[i]
                                     + values[j, c] * thickness[i] / thickness[j])
            else:
                weight = areas[j] * (values[j, c] - values[i, c])
            out[c, 0] += weight * f * u
            out[c, 1] += weight * f * v
    if form == CORRECTED:
        l00, l01, l10, l11, _ = _renormalisation(i, offsets, indices, positions, tangent1,
                                                 tangent2, areas, support_radius, kind)
        for c in range(m):
            gx = out[c, 0]
            gy = out[c, 1]
            out[c, 0] = l00 * gx + l01 * gy
            out[c, 1] = l10 * gx + l11 * gy


@njit(cache=True, parallel=True)
def gradient(form, offsets, indices, positions, tangent1, tangent2, areas, thickness,
             support_radius, kind, values):
    """Surface gradient (N, m, 2) in tangent coordinates of ``values`` (N, m), units of f / m,
    in the form ``form`` (DIFFERENCE, CORRECTED or SYMMETRIC); ``areas`` (N,) m^2,
    ``thickness`` (N,) m (read by the symmetric form only)."""
    n, m = values.shape
    out = np.empty((n, m, 2))
    for i in prange(n):
        _gradient_one(form, i, offsets, indices, positions, tangent1, tangent2, areas, thickness,
                      support_radius, kind, values, out[i])
    return out


@njit(cache=True, parallel=True)
def divergence(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
               kind, vectors):
    """Surface divergence (N,) of the vector field ``vectors`` (N, 3), units of u / m, in the
    form ``form`` (PAPER or CORRECTED); ``areas`` (N,) m^2."""
    n = positions.shape[0]
    out = np.empty(n)
    for i in prange(n):
        d00 = d01 = d10 = d11 = 0.0  # sum_j A_j grad_w_ij (x) u_ij~
        m00 = m01 = m11 = 0.0  # sum_j A_j grad_w_ij (x) x_ij~ (``_renormalisation``'s)
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
            du = vectors[j, 0] - vectors[i, 0]
            dv = vectors[j, 1] - vectors[i, 1]
            dw = vectors[j, 2] - vectors[i, 2]
            du1 = du * tangent1[i, 0] + dv * tangent1[i, 1] + dw * tangent1[i, 2]
            du2 = du * tangent2[i, 0] + dv * tangent2[i, 1] + dw * tangent2[i, 2]
            af = areas[j] * f
            d00 += af * u * du1
            d01 += af * u * du2
            d10 += af * v * du1
            d11 += af * v * du2
            m00 += af * u * u
            m01 += af * u * v
            m11 += af * v * v
        if form == CORRECTED:
            l00, l01, l10, l11, _ = _inverse(m00, m01, m11)
            out[i] = l00 * d00 + l01 * d10 + l10 * d01 + l11 * d11
        else:
            out[i] = d00 + d11
    return out


@njit(cache=True, inline="always")
def _laplacian_corrected(i, offsets, indices, positions, tangent1, tangent2, areas,
                         support_radius, kind, values, out, gradient_buffer):
    """The corrected Laplacian of every component of ``values`` at particle i into
    ``out[i]``; ``gradient_buffer`` (m, 2) is scratch for i's corrected gradient."""
    m = values.shape[1]
    # the corrected form does not read the thickness argument: areas stand in for it
    _gradient_one(CORRECTED, i, offsets, indices, positions, tangent1, tangent2, areas, areas,
                  support_radius, kind, values, gradient_buffer)
    moment = 0.0
    for c in range(m):
        out[i, c] = 0.0
    for k in range(offsets[i], offsets[i + 1]):
        j = indices[k]
        if j == i:
            continue
        u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
        af = areas[j] * f
        moment += af * (u * u + v * v)
        for c in range(m):
            out[i, c] += af * (values[j, c] - values[i, c] - u * gradient_buffer[c, 0]
                               - v * gradient_buffer[c, 1])
    if moment > 0.0:
        for c in range(m):
            out[i, c] *= 4.0 / moment


@njit(cache=True, parallel=True)
def laplacian(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
              kind, values, max_row):
    """Laplace-Beltrami (N, m) of ``values`` (N, m), units of f / m^2, in the form ``form``
    (BROOKSHAW, CORRECTED or FIT; a failed fit falls back to CORRECTED); ``areas`` (N,) m^2;
    ``max_row``: the longest neighbour row (scratch size)."""
    n, m = values.shape
    out = np.empty((n, m))
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        gradient_buffer = np.empty((m, 2))
        matrix = np.empty((5, 5))
        basis = np.empty((max_row, 6))
        rhs = np.empty(5)
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            if form == BROOKSHAW:
                for c in range(m):
                    out[i, c] = 0.0
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if j == i:
                        continue
                    _, _, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
                    for c in range(m):
                        out[i, c] += areas[j] * (values[j, c] - values[i, c]) * 2.0 * f
                continue
            if form == FIT:
                count = fit_matrix(i, offsets, indices, positions, tangent1, tangent2,
                                   support_radius, kind, matrix, basis)
                if count >= MIN_FIT_NEIGHBORS and cholesky_in_place(matrix):
                    start = offsets[i]
                    for c in range(m):
                        rhs[:] = 0.0
                        for k in range(start, offsets[i + 1]):
                            row = k - start
                            wf = basis[row, 5] * (values[indices[k], c] - values[i, c])
                            for a in range(5):
                                rhs[a] += wf * basis[row, a]
                        cholesky_solve(matrix, rhs)
                        out[i, c] = 2.0 * (rhs[2] + rhs[4]) / (support_radius * support_radius)
                    continue
            _laplacian_corrected(i, offsets, indices, positions, tangent1, tangent2, areas,
                                 support_radius, kind, values, out, gradient_buffer)
    return out


@njit(cache=True, inline="always")
def _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind):
    """F_ij = -(dW/dr)/r (1/m^4) in i's tangent plane and r^2 there (m^2)."""
    u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
    return f, u * u + v * v


@njit(cache=True, parallel=True)
def pair_weights(offsets, indices, positions, tangent1, tangent2, areas, support_radius, kind):
    """S_ij = (c_i + c_j) (F_ij + F_ji) / 2 for every CSR entry (0 for j = i), 1/m^4, with
    c_i = 2 / sum_j A_j F_ij r_ij^2 the second-moment normalisation of the Brookshaw Laplacian.
    Symmetric in i and j (F_ij uses i's tangent plane, F_ji j's)."""
    n = positions.shape[0]
    scale = np.empty(n)
    for i in prange(n):
        moment = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            f, r2 = _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind)
            moment += areas[j] * f * r2
        scale[i] = 2.0 / moment if moment > 0.0 else 0.0
    out = np.empty(indices.shape[0])
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                out[k] = 0.0
                continue
            fi, _ = _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind)
            fj, _ = _pair_weight(j, i, positions, tangent1, tangent2, support_radius, kind)
            out[k] = 0.5 * (scale[i] + scale[j]) * (fi + fj)
    return out


@njit(cache=True, parallel=True)
def pair_exchange(offsets, indices, weights_ij, areas, weights, values):
    """Conservative Laplacian exchange sum_j A_i A_j g_ij S_ij (f_j - f_i), (N, m).

    ``weights_ij``: S_ij of ``pair_weights``; g_ij = (g_i + g_j) / 2 from the per-particle
    ``weights`` g. Every factor is symmetric in i and j, so over symmetric neighbour lists
    sum_i out_i = 0 exactly: what i gains j loses. Divided by A_i (and g_i) it approximates
    LB(f) (consistent on a regular lattice). Units: those of f times m^2 (times g).
    """
    n, m = values.shape
    out = np.empty((n, m))
    for i in prange(n):
        for c in range(m):
            out[i, c] = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            w = areas[i] * areas[j] * 0.5 * (weights[i] + weights[j]) * weights_ij[k]
            for c in range(m):
                out[i, c] += w * (values[j, c] - values[i, c])
    return out


@njit(cache=True, parallel=True)
def upwind_exchange(offsets, indices, weights_ij, areas, mobility, potential):
    """Conservative flux of a potential's descent, (N,): sum_j A_i A_j S_ij M_up (phi_j - phi_i)
    with M_up the ``mobility`` of the pair's upstream particle (the one at the higher
    ``potential`` phi; the flux runs from it to the other).

    Divided by A_i it approximates div(M grad phi), first-order upwind in M (monotone, as a
    first-order upwind flux of a conservation law is): on a linear phi it is grad M . grad phi
    exactly where the rows' second moments are the lattice's. Every factor of a pair's flux is
    the same from i and from j but the sign of phi_j - phi_i, so what i gains j loses.
    ``weights_ij``: S_ij of ``pair_weights`` (1/m^4); ``areas`` A, m^2; units: those of
    M phi (m^3/s for a mobility in m^3/(Pa s) and a potential in Pa).
    """
    n = areas.shape[0]
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            difference = potential[j] - potential[i]
            upstream = mobility[i] if difference < 0.0 else mobility[j]
            total += areas[i] * areas[j] * weights_ij[k] * upstream * difference
        out[i] = total
    return out


@njit(cache=True, parallel=True)
def exchange_rate(offsets, indices, weights_ij, areas, weights):
    """D_i = sum_j A_j g_ij S_ij / g_i, 1/m^2: the diagonal of the pair Laplacian
    ``pair_exchange / (g A)`` at particle i (its Gershgorin radius). ``weights_ij`` S_ij,
    ``areas`` A (m^2), ``weights`` g as in ``pair_exchange``."""
    n = areas.shape[0]
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            total += areas[j] * 0.5 * (weights[i] + weights[j]) * weights_ij[k]
        out[i] = total / weights[i] if weights[i] > 0.0 else 0.0
    return out


@njit(cache=True, parallel=True)
def central_exchange(offsets, indices, positions, weights_ij, areas, weights, limits, values):
    """Central pair exchange sum_j A_i A_j g_ij S_ij l_ij ((f_j - f_i) . e_ij) e_ij, (N, 3).

    e_ij = (x_j - x_i) / |x_j - x_i| is the unit offset in 3-D, l_ij = min(l_i, l_j) with the
    per-particle ``limits`` l (1 where nothing is limited), the rest as in ``pair_exchange``.
    Each pair's contribution lies along e_ij and is equal and opposite for i and j, so over
    symmetric neighbour lists it moves no linear and no angular momentum, and it vanishes for
    every rigid motion f = U + omega x x. ``values`` (N, 3); units those of f times m^2 (times g).
    """
    n = values.shape[0]
    out = np.empty((n, 3))
    for i in prange(n):
        area_i, weight_i, limit_i = areas[i], weights[i], limits[i]
        vx, vy, vz = values[i, 0], values[i, 1], values[i, 2]
        sx = sy = sz = 0.0  # in registers: the sums, not out[i], are updated per pair
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            ex, ey, ez = offset(positions, j, positions, i)
            r2 = ex * ex + ey * ey + ez * ez
            if r2 <= 0.0:
                continue
            w = (area_i * areas[j] * 0.5 * (weight_i + weights[j]) * weights_ij[k]
                 * min(limit_i, limits[j]))
            s = w * ((values[j, 0] - vx) * ex + (values[j, 1] - vy) * ey
                     + (values[j, 2] - vz) * ez) / r2
            sx += s * ex
            sy += s * ey
            sz += s * ez
        out[i, 0] = sx
        out[i, 1] = sy
        out[i, 2] = sz
    return out


@njit(cache=True, parallel=True)
def shift_exchange(offsets, indices, positions, shifts, areas, values, support_radius, kind):
    """Conservative upwind remap of per-area fields over particle shifts, (N, m):
    sum_j q_ij f_up with q_ij = A_i A_j F_ij ((s_i + s_j) . (x_j - x_i)), m^2, f_up = f_j where
    q_ij > 0 (the pair's mean shift points from i to j: i's area sweeps over j's liquid) and f_i
    otherwise.

    Divided by A_i it approximates div(f s) (the liquid that crosses a particle's moving
    boundary when the particles move by s relative to it); first-order upwind. F_ij is the
    2-D kernel's -(dW/dr)/r at the 3-D distance |x_j - x_i|, so q_ji = -q_ij to the bit and
    sum_i out_i = 0 to round-off: what i gains j loses. ``shifts`` s (N, 3), m; ``areas`` A,
    m^2; ``values`` f (N, m) per area (m for a thickness, mol/m^2 for a concentration);
    ``support_radius`` m; ``kind`` the kernel code. Units: those of f times m^2.
    """
    n, m = values.shape
    out = np.empty((n, m))
    for i in prange(n):
        for c in range(m):
            out[i, c] = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            ex, ey, ez = offset(positions, j, positions, i)
            f = gradient_factor(math.sqrt(ex * ex + ey * ey + ez * ez), support_radius, kind)
            q = areas[i] * areas[j] * f * ((shifts[i, 0] + shifts[j, 0]) * ex
                                           + (shifts[i, 1] + shifts[j, 1]) * ey
                                           + (shifts[i, 2] + shifts[j, 2]) * ez)
            if q > 0.0:
                for c in range(m):
                    out[i, c] += q * values[j, c]
            else:
                for c in range(m):
                    out[i, c] += q * values[i, c]
    return out
