"""Surface differential operators on a point-set surface, in each particle's tangent frame.

Notation of the pair loops (j runs over i's tangential neighbours, j != i): x_ij~ = (u, v), the
offset x_j - x_i projected on i's frame (t1_i, t2_i), r = |x_ij~|; A_j = V_j / h_j (m^2);
grad_w_ij = dW/dr (x_i - x_j)~ / r, the 2-D kernel gradient with respect to x_i (1/m^3);
F_ij = -(dW/dr) / r >= 0 (1/m^4).

The paper's forms (Wang et al. 2021):

- gradient, difference: (grad f)_i = sum_j A_j (f_j - f_i) grad_w_ij
- gradient, symmetric: (grad f)_i = h_i sum_j V_j (f_i / h_i^2 + f_j / h_j^2) grad_w_ij
- divergence: (div u)_i = sum_j A_j u_ij~ . grad_w_ij, u_ij~ = (u_j - u_i) in i's tangent frame
- Laplacian (Brookshaw): (lap f)_i = sum_j A_j (f_j - f_i) 2 F_ij

They are not consistent on irregular particles (``docs/design/operators.md`` has the
measurements). The corrected forms:

- gradient, corrected: L_i (grad f)_i^difference with L_i = [sum_j A_j grad_w_ij (x) x_ij~]^-1,
  exact for linear fields on any sampling with a non-degenerate neighbourhood, rims included;
- divergence, corrected: trace(L_i sum_j A_j grad_w_ij (x) u_ij~), exact for linear fields;
- Laplacian, corrected: the Brookshaw sum of f_j - f_i - x_ij~ . (grad f)_i^corrected, normalised
  by its second moment: 4 sum_j A_j F_ij (f_j - f_i - x_ij~ . g_i) / sum_j A_j F_ij r^2;
- Laplacian, fit: 2 (c + e) of the weighted quadratic least-squares fit
  f_j - f_i = a u + b v + c u^2 + d u v + e v^2 (the height-fit machinery of ``geometry``).

Where L_i does not exist (fewer than two independent neighbour directions) the corrected forms fall
back to the uncorrected ones; where the fit fails, the fit Laplacian falls back to the corrected
one.
Fields are (N, m) arrays of m components; gradients are returned in tangent coordinates (N, m, 2).
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numba import njit, prange

from lamella.geometry import CHUNK, MIN_FIT_NEIGHBORS, cholesky_in_place, cholesky_solve, fit_matrix
from lamella.kernels import kernel_gradient

__all__ = ["DivergenceForm", "GradientForm", "LaplacianForm", "divergence", "gradient",
           "laplacian"]


class GradientForm(enum.Enum):
    """Surface-gradient discretisations; the value is the name used in files and APIs."""

    CORRECTED = "corrected"
    DIFFERENCE = "difference"
    SYMMETRIC = "symmetric"


class DivergenceForm(enum.Enum):
    """Surface-divergence discretisations."""

    CORRECTED = "corrected"
    PAPER = "paper"


class LaplacianForm(enum.Enum):
    """Laplace-Beltrami discretisations."""

    CORRECTED = "corrected"
    FIT = "fit"
    BROOKSHAW = "brookshaw"


_DIFFERENCE, _CORRECTED, _SYMMETRIC, _FIT, _BROOKSHAW, _PAPER = range(6)
_CODES = {
    GradientForm.DIFFERENCE: _DIFFERENCE, GradientForm.CORRECTED: _CORRECTED,
    GradientForm.SYMMETRIC: _SYMMETRIC, DivergenceForm.PAPER: _PAPER,
    DivergenceForm.CORRECTED: _CORRECTED, LaplacianForm.BROOKSHAW: _BROOKSHAW,
    LaplacianForm.CORRECTED: _CORRECTED, LaplacianForm.FIT: _FIT,
}
_SINGULAR = 1e-10  # det(M) below this times trace(M)^2: no renormalisation


@njit(cache=True, inline="always")
def _pair(i, j, positions, tangent1, tangent2, support_radius, kind):
    """(u, v) of x_j - x_i in i's frame, and F_ij = -(dW/dr)/r (0 at r = 0)."""
    ex = positions[j, 0] - positions[i, 0]
    ey = positions[j, 1] - positions[i, 1]
    ez = positions[j, 2] - positions[i, 2]
    u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
    v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
    r = math.sqrt(u * u + v * v)
    if r <= 0.0:
        return u, v, 0.0
    return u, v, -kernel_gradient(kind, 2, r, support_radius) / r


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
            if form == _SYMMETRIC:
                weight = areas[j] * (values[i, c] * thickness[j] / thickness[i]
                                     + values[j, c] * thickness[i] / thickness[j])
            else:
                weight = areas[j] * (values[j, c] - values[i, c])
            out[c, 0] += weight * f * u
            out[c, 1] += weight * f * v
    if form == _CORRECTED:
        l00, l01, l10, l11, _ = _renormalisation(i, offsets, indices, positions, tangent1,
                                                 tangent2, areas, support_radius, kind)
        for c in range(m):
            gx = out[c, 0]
            gy = out[c, 1]
            out[c, 0] = l00 * gx + l01 * gy
            out[c, 1] = l10 * gx + l11 * gy


@njit(cache=True, parallel=True)
def _gradient(form, offsets, indices, positions, tangent1, tangent2, areas, thickness,
              support_radius, kind, values):
    n, m = values.shape
    out = np.empty((n, m, 2))
    for i in prange(n):
        _gradient_one(form, i, offsets, indices, positions, tangent1, tangent2, areas, thickness,
                      support_radius, kind, values, out[i])
    return out


@njit(cache=True, parallel=True)
def _divergence(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
                kind, vectors):
    n = positions.shape[0]
    out = np.zeros(n)
    for i in prange(n):
        d00 = d01 = d10 = d11 = 0.0  # sum_j A_j grad_w_ij (x) u_ij~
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
        if form == _CORRECTED:
            l00, l01, l10, l11, _ = _renormalisation(i, offsets, indices, positions, tangent1,
                                                     tangent2, areas, support_radius, kind)
            out[i] = l00 * d00 + l01 * d10 + l10 * d01 + l11 * d11
        else:
            out[i] = d00 + d11
    return out


@njit(cache=True, inline="always")
def _laplacian_corrected(i, offsets, indices, positions, tangent1, tangent2, areas,
                         support_radius, kind, values, out, gradient):
    m = values.shape[1]
    # the corrected form does not read the thickness argument: areas stand in for it
    _gradient_one(_CORRECTED, i, offsets, indices, positions, tangent1, tangent2, areas, areas,
                  support_radius, kind, values, gradient)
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
            out[i, c] += af * (values[j, c] - values[i, c] - u * gradient[c, 0]
                               - v * gradient[c, 1])
    if moment > 0.0:
        for c in range(m):
            out[i, c] *= 4.0 / moment


@njit(cache=True, parallel=True)
def _laplacian(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
               kind, values, max_row):
    n, m = values.shape
    out = np.zeros((n, m))
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        gradient = np.empty((m, 2))
        matrix = np.empty((5, 5))
        basis = np.empty((max_row, 6))
        rhs = np.empty(5)
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            if form == _BROOKSHAW:
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if j == i:
                        continue
                    _, _, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
                    for c in range(m):
                        out[i, c] += areas[j] * (values[j, c] - values[i, c]) * 2.0 * f
                continue
            if form == _FIT:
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
                                 support_radius, kind, values, out, gradient)
    return out


def gradient(form, offsets, indices, positions, tangent1, tangent2, areas, thickness,
             support_radius, kind, values):
    """Surface gradient of ``values`` (N, m) in tangent coordinates, (N, m, 2), units of f / m."""
    return _gradient(_CODES[form], offsets, indices, positions, tangent1, tangent2, areas,
                     thickness, support_radius, kind, values)


def divergence(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
               kind, vectors):
    """Surface divergence tr(P grad u) of a vector field (N, 3), (N,), units of u / m."""
    return _divergence(_CODES[form], offsets, indices, positions, tangent1, tangent2, areas,
                       support_radius, kind, vectors)


def laplacian(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius, kind,
              values, max_row):
    """Laplace-Beltrami of ``values`` (N, m), (N, m), units of f / m^2."""
    return _laplacian(_CODES[form], offsets, indices, positions, tangent1, tangent2, areas,
                      support_radius, kind, values, max_row)


@njit(cache=True, inline="always")
def _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind):
    """F_ij = -(dW/dr)/r in i's tangent plane and r^2 there."""
    u, v, f = _pair(i, j, positions, tangent1, tangent2, support_radius, kind)
    return f, u * u + v * v


@njit(cache=True, parallel=True)
def pair_weights(offsets, indices, positions, tangent1, tangent2, areas, support_radius, kind):
    """S_ij = (c_i + c_j) (F_ij + F_ji) / 2 for every CSR entry (0 for j = i), 1/m^4, with
    c_i = 2 / sum_j A_j F_ij r_ij^2 the second-moment normalisation of the Brookshaw Laplacian.
    Symmetric in i and j (F_ij uses i's tangent plane, F_ji j's)."""
    n = positions.shape[0]
    scale = np.zeros(n)
    for i in prange(n):
        moment = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            f, r2 = _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind)
            moment += areas[j] * f * r2
        scale[i] = 2.0 / moment if moment > 0.0 else 0.0
    out = np.zeros(indices.shape[0])
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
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
    out = np.zeros((n, m))
    for i in prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            w = areas[i] * areas[j] * 0.5 * (weights[i] + weights[j]) * weights_ij[k]
            for c in range(m):
                out[i, c] += w * (values[j, c] - values[i, c])
    return out
