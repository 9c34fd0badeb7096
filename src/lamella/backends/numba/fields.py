"""Per-particle reductions of the step's fields, parallel over particles: the length of each
row of an (N, 3) array, whether every value is finite, and the largest distance moved.

They replace NumPy expressions that ran on one core and made (N, 3) temporaries on every step
(``np.sqrt((v**2).sum(axis=1))``, ``np.isfinite(v).all()``), with the same bits: x*x + y*y +
z*z summed left to right, as NumPy sums a row of three.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["all_finite", "largest_distance2", "row_lengths"]


@njit(cache=True, parallel=True)
def row_lengths(vectors: np.ndarray) -> np.ndarray:
    """|v_i| of each row of ``vectors`` (N, 3), (N,), units of v."""
    n = vectors.shape[0]
    out = np.empty(n)
    for i in prange(n):
        x, y, z = vectors[i, 0], vectors[i, 1], vectors[i, 2]
        out[i] = math.sqrt(x * x + y * y + z * z)
    return out


@njit(cache=True, parallel=True)
def all_finite(values: np.ndarray) -> bool:
    """True when every entry of the C-contiguous float array ``values`` is finite."""
    flat = values.reshape(-1)
    bad = 0
    for k in prange(flat.shape[0]):
        if not np.isfinite(flat[k]):
            bad += 1
    return bad == 0


@njit(cache=True, parallel=True)
def largest_distance2(points: np.ndarray, reference: np.ndarray, origin: np.ndarray) -> float:
    """max_i |points_i - reference_origin[i]|^2 (0 without points), units of points^2."""
    most = 0.0
    for i in prange(points.shape[0]):
        j = origin[i]
        x = points[i, 0] - reference[j, 0]
        y = points[i, 1] - reference[j, 1]
        z = points[i, 2] - reference[j, 2]
        most = max(most, x * x + y * y + z * z)
    return most
