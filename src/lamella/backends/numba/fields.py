"""Per-particle reductions of the step's fields: the length of each row of an (N, 3) array,
whether every value is finite, and the largest distance moved.

They replace NumPy expressions that made (N, 3) temporaries on every step
(``np.sqrt((v**2).sum(axis=1))``, ``np.isfinite(v).all()``), with the same bits: x*x + y*y +
z*z summed left to right, as NumPy sums a row of three. Each has a serial and a parallel kernel:
below ``PARALLEL_MIN`` rows the serial one runs, because a parallel region (the workers woken
and waited for, several microseconds, far more on a busy machine) costs more than the loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["PARALLEL_MIN", "all_finite", "largest_distance2", "row_lengths"]

PARALLEL_MIN = 50_000
"""Rows from which the reductions run in parallel (below: one thread, no parallel region)."""


@njit(cache=True, inline="always")
def _length(vectors, i):
    x, y, z = vectors[i, 0], vectors[i, 1], vectors[i, 2]
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def _row_lengths_serial(vectors):
    out = np.empty(vectors.shape[0])
    for i in range(vectors.shape[0]):
        out[i] = _length(vectors, i)
    return out


@njit(cache=True, parallel=True)
def _row_lengths_parallel(vectors):
    out = np.empty(vectors.shape[0])
    for i in prange(vectors.shape[0]):
        out[i] = _length(vectors, i)
    return out


def row_lengths(vectors: np.ndarray) -> np.ndarray:
    """|v_i| of each row of ``vectors`` (N, 3), (N,), units of v."""
    if vectors.shape[0] >= PARALLEL_MIN:
        return _row_lengths_parallel(vectors)
    return _row_lengths_serial(vectors)


@njit(cache=True)
def _all_finite_serial(flat):
    for k in range(flat.shape[0]):
        if not np.isfinite(flat[k]):
            return False
    return True


@njit(cache=True, parallel=True)
def _all_finite_parallel(flat):
    bad = 0
    for k in prange(flat.shape[0]):
        if not np.isfinite(flat[k]):
            bad += 1
    return bad == 0


def all_finite(values: np.ndarray) -> bool:
    """True when every entry of the C-contiguous float array ``values`` is finite."""
    flat = values.reshape(-1)
    if values.shape[0] >= PARALLEL_MIN:
        return bool(_all_finite_parallel(flat))
    return bool(_all_finite_serial(flat))


@njit(cache=True, inline="always")
def _distance2(points, reference, origin, i):
    j = origin[i]
    x = points[i, 0] - reference[j, 0]
    y = points[i, 1] - reference[j, 1]
    z = points[i, 2] - reference[j, 2]
    return x * x + y * y + z * z


@njit(cache=True)
def _largest_distance2_serial(points, reference, origin):
    most = 0.0
    for i in range(points.shape[0]):
        most = max(most, _distance2(points, reference, origin, i))
    return most


@njit(cache=True, parallel=True)
def _largest_distance2_parallel(points, reference, origin):
    most = 0.0
    for i in prange(points.shape[0]):
        most = max(most, _distance2(points, reference, origin, i))
    return most


def largest_distance2(points: np.ndarray, reference: np.ndarray, origin: np.ndarray) -> float:
    """max_i |points_i - reference_origin[i]|^2 (0 without points), units of points^2."""
    if points.shape[0] >= PARALLEL_MIN:
        return float(_largest_distance2_parallel(points, reference, origin))
    return float(_largest_distance2_serial(points, reference, origin))
