"""Local geometry of a point-set surface: PCA frames, and curvature from a height-function fit.

Frames. The normal of particle i is the eigenvector of the smallest eigenvalue of the weighted
covariance of its neighbours (weights W(|x_ij|), weighted centroid), from a closed-form 3x3
symmetric eigen-solver, oriented like the previous normal. Neighbours whose previous normal differs
from i's by more than the normal-angle limit are left out (other sheets of a folded film). A
neighbourhood with fewer than ``MIN_FRAME_NEIGHBORS`` neighbours besides i, a collinear one
(lambda_mid < ``COLLINEAR_RATIO`` lambda_max) or one with no distinct plane
(lambda_min > ``PLANAR_RATIO`` lambda_mid) keeps the previous frame and is counted. The first
tangent is the previous one projected on the new tangent plane (transported), so frames do not spin.

Height function. In i's frame the neighbours' offsets are (u, v, z); a weighted least-squares fit
z = a u + b v + c u^2 + d u v + e v^2 (weights W(sqrt(u^2 + v^2)), coordinates scaled by r_c, a
hand-written 5x5 Cholesky solve) gives the Monge patch, whose exact formula gives the mean
curvature. lamella's sign: kappa = kappa1 + kappa2 = div_s(n), so a sphere with outward normals has
kappa = 2 / R. The same fit of a scalar field (f_j - f_i instead of z) gives the fit Laplacian
(``operators.laplacian(form="fit")``). Fewer than ``MIN_FIT_NEIGHBORS`` neighbours or a pivot below
``PIVOT_TOLERANCE`` of its diagonal marks the fit as failed (kappa = 0 there) and is counted.

Units: positions in m, ``support_radius`` (r_c) in m, curvature in 1/m. The Numba kernels
(``pca_frames``, ``height_fit_curvature``, ``fit_matrix`` and the Cholesky solve) and the
constants above live in ``lamella.backends.numba.geometry`` and are re-exported here.
"""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.geometry import (
    CHUNK,
    COLLINEAR_RATIO,
    MIN_FIT_NEIGHBORS,
    MIN_FRAME_NEIGHBORS,
    PIVOT_TOLERANCE,
    PLANAR_RATIO,
    cholesky_in_place,
    cholesky_solve,
    fit_matrix,
    height_fit_curvature,
    pca_frames,
)

__all__ = ["CHUNK", "COLLINEAR_RATIO", "MIN_FIT_NEIGHBORS", "MIN_FRAME_NEIGHBORS",
           "PIVOT_TOLERANCE", "PLANAR_RATIO", "cholesky_in_place", "cholesky_solve", "fit_matrix",
           "height_fit_curvature", "max_row_length", "pca_frames"]


def max_row_length(offsets: np.ndarray) -> int:
    """Longest CSR row: the size of per-particle scratch buffers."""
    return int(np.diff(offsets).max()) if offsets.shape[0] > 1 else 0
