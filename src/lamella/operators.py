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
Units: positions and ``support_radius`` (r_c) in m; a gradient has the field's unit per m, a
Laplacian per m^2.

The Numba kernels (the pair loops, ``pair_weights``, ``pair_exchange``) live in
``lamella.backends.numba.operators``; this module names the forms and re-exports the pair
Laplacian's two kernels.
"""

from __future__ import annotations

import enum

from lamella.backends.numba import operators as _kernels
from lamella.backends.numba.operators import (
    BROOKSHAW,
    CORRECTED,
    DIFFERENCE,
    FIT,
    PAPER,
    SYMMETRIC,
    pair_exchange,
    pair_weights,
)

__all__ = ["DivergenceForm", "GradientForm", "LaplacianForm", "divergence", "gradient",
           "laplacian", "pair_exchange", "pair_weights"]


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


_CODES = {
    GradientForm.DIFFERENCE: DIFFERENCE, GradientForm.CORRECTED: CORRECTED,
    GradientForm.SYMMETRIC: SYMMETRIC, DivergenceForm.PAPER: PAPER,
    DivergenceForm.CORRECTED: CORRECTED, LaplacianForm.BROOKSHAW: BROOKSHAW,
    LaplacianForm.CORRECTED: CORRECTED, LaplacianForm.FIT: FIT,
}


def gradient(form, offsets, indices, positions, tangent1, tangent2, areas, thickness,
             support_radius, kind, values):
    """Surface gradient of ``values`` (N, m) in tangent coordinates, (N, m, 2), units of f / m."""
    return _kernels.gradient(_CODES[form], offsets, indices, positions, tangent1, tangent2,
                             areas, thickness, support_radius, kind, values)


def divergence(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius,
               kind, vectors):
    """Surface divergence tr(P grad u) of a vector field (N, 3), (N,), units of u / m."""
    return _kernels.divergence(_CODES[form], offsets, indices, positions, tangent1, tangent2,
                               areas, support_radius, kind, vectors)


def laplacian(form, offsets, indices, positions, tangent1, tangent2, areas, support_radius, kind,
              values, max_row):
    """Laplace-Beltrami of ``values`` (N, m), (N, m), units of f / m^2."""
    return _kernels.laplacian(_CODES[form], offsets, indices, positions, tangent1, tangent2,
                              areas, support_radius, kind, values, max_row)
