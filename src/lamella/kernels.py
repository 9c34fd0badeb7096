"""SPH smoothing kernels with compact support radius r_c (m): 2-D kernels for the film's tangent
plane and 3-D kernels for droplets.

Every kernel is written in the normalised distance q = r / r_c in [0, 1]:

    W(r) = sigma_d / r_c^d * f(q),    dW/dr = sigma_d / r_c^(d+1) * f'(q)

- Wendland C2:  f = (1 - q)^4 (1 + 4 q);  sigma_2 = 7 / pi,  sigma_3 = 21 / (2 pi).
- cubic spline (M4, support r_c): f = 6 (q^3 - q^2) + 1 for q <= 1/2, 2 (1 - q)^3 above;
  sigma_2 = 40 / (7 pi), sigma_3 = 8 / pi.

W has units 1/m^d and dW/dr 1/m^(d+1). The Numba functions take the kernel as an integer code
(``KernelKind.code``): integers never leave the code, files and APIs use the enum's string value.
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numba import njit

from lamella._validate import parse_enum

__all__ = ["KernelKind", "kernel_gradient", "kernel_sigma", "kernel_value"]


class KernelKind(enum.Enum):
    """The smoothing kernels; the value is the name used in files."""

    WENDLAND_C2 = "wendland_c2"
    CUBIC_SPLINE = "cubic_spline"

    @property
    def code(self) -> int:
        """The integer the Numba kernels dispatch on."""
        return _CODES[self]

    @classmethod
    def parse(cls, value: KernelKind | str) -> KernelKind:
        """A KernelKind from itself or its name, else ValueError listing the allowed names."""
        return parse_enum(cls, value, "kernel")


WENDLAND_C2 = 0
CUBIC_SPLINE = 1
_CODES = {KernelKind.WENDLAND_C2: WENDLAND_C2, KernelKind.CUBIC_SPLINE: CUBIC_SPLINE}


@njit(cache=True, inline="always")
def kernel_sigma(kind: int, dim: int) -> float:
    """Normalisation constant sigma_d (dimensionless) of kernel ``kind`` in ``dim`` = 2 or 3."""
    if kind == WENDLAND_C2:
        return 7.0 / math.pi if dim == 2 else 21.0 / (2.0 * math.pi)
    return 40.0 / (7.0 * math.pi) if dim == 2 else 8.0 / math.pi


@njit(cache=True, inline="always")
def _shape(kind: int, q: float) -> float:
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
def _values(kind: int, dim: int, r: np.ndarray, support_radius: float, grad: bool) -> np.ndarray:
    out = np.empty_like(r)
    for k in range(r.size):
        if grad:
            out[k] = kernel_gradient(kind, dim, r[k], support_radius)
        else:
            out[k] = kernel_value(kind, dim, r[k], support_radius)
    return out


def evaluate(
    kind: KernelKind | str, dim: int, r: np.ndarray, support_radius: float, *, grad: bool = False
) -> np.ndarray:
    """W(r) (1/m^dim) or, with ``grad``, dW/dr (1/m^(dim+1)) for an array of distances r (m)."""
    if dim not in (2, 3):
        raise ValueError(f"dim: {dim!r}; allowed: 2 or 3")
    r = np.ascontiguousarray(r, dtype=np.float64)
    flat = _values(KernelKind.parse(kind).code, dim, r.ravel(), float(support_radius), grad)
    return flat.reshape(r.shape)
