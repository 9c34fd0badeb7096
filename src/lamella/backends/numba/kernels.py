"""Numba SPH smoothing kernels (wrapped by ``lamella.kernels``, which documents them).

W(r) = sigma_d / r_c^d f(q) and dW/dr = sigma_d / r_c^(d+1) f'(q) with q = r / r_c, for the
support radius r_c (``support_radius``, m) and dim d = 2 (the film's tangent plane) or 3
(droplets): W in 1/m^d, dW/dr in 1/m^(d+1). The kernel is an integer code (``WENDLAND_C2``,
``CUBIC_SPLINE``; ``lamella.kernels.KernelKind.code``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["CUBIC_SPLINE", "WENDLAND_C2", "kernel_gradient", "kernel_sigma", "kernel_value",
           "kernel_values"]

WENDLAND_C2 = 0
CUBIC_SPLINE = 1


@njit(cache=True, inline="always")
def kernel_sigma(kind: int, dim: int) -> float:
    """Normalisation constant sigma_d (dimensionless) of kernel ``kind`` in ``dim`` = 2 or 3."""
    if kind == WENDLAND_C2:
        return 7.0 / math.pi if dim == 2 else 21.0 / (2.0 * math.pi)
    return 40.0 / (7.0 * math.pi) if dim == 2 else 8.0 / math.pi


@njit(cache=True, inline="always")
def _shape(kind: int, q: float) -> float:
    """f(q), dimensionless, for the normalised distance q = r / r_c >= 0."""
    if q >= 1.0:
        return 0.0
    if kind == WENDLAND_C2:
        a = 1.0 - q
        a2 = a * a
        return a2 * a2 * (1.0 + 4.0 * q)
    if q <= 0.5:
        return 6.0 * (q * q * q - q * q) + 1.0
    a = 1.0 - q
    return 2.0 * a * a * a


@njit(cache=True, inline="always")
def _shape_derivative(kind: int, q: float) -> float:
    """df/dq, dimensionless, for q = r / r_c >= 0."""
    if q >= 1.0:
        return 0.0
    if kind == WENDLAND_C2:
        a = 1.0 - q
        return -20.0 * q * a * a * a
    if q <= 0.5:
        return 6.0 * (3.0 * q * q - 2.0 * q)
    a = 1.0 - q
    return -6.0 * a * a


@njit(cache=True, inline="always")
def kernel_value(kind: int, dim: int, r: float, support_radius: float) -> float:
    """W(r), 1/m^dim, for a distance r >= 0 (m) and support radius r_c (m)."""
    scale = 1.0 / support_radius
    norm = kernel_sigma(kind, dim) * scale * scale
    if dim == 3:
        norm *= scale
    return norm * _shape(kind, r * scale)


@njit(cache=True, inline="always")
def kernel_gradient(kind: int, dim: int, r: float, support_radius: float) -> float:
    """dW/dr, 1/m^(dim+1) (<= 0), for r >= 0 (m) and support radius r_c (m).

    The gradient with respect to x_i of W(|x_i - x_j|) is dW/dr * (x_i - x_j) / r.
    """
    scale = 1.0 / support_radius
    norm = kernel_sigma(kind, dim) * scale * scale * scale
    if dim == 3:
        norm *= scale
    return norm * _shape_derivative(kind, r * scale)


@njit(cache=True)
def kernel_values(kind: int, dim: int, r: np.ndarray, support_radius: float,
                  grad: bool) -> np.ndarray:
    """W (1/m^dim) or, with ``grad``, dW/dr (1/m^(dim+1)) at every distance of the 1-D array
    ``r`` (m), for the support radius r_c (m)."""
    out = np.empty_like(r)
    for k in range(r.size):
        if grad:
            out[k] = kernel_gradient(kind, dim, r[k], support_radius)
        else:
            out[k] = kernel_value(kind, dim, r[k], support_radius)
    return out
