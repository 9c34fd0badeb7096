"""SPH smoothing kernels with compact support radius r_c (m): 2-D kernels for the film's tangent
plane and 3-D kernels for droplets.

Every kernel is written in the normalised distance q = r / r_c in [0, 1]:

    W(r) = sigma_d / r_c^d * f(q),    dW/dr = sigma_d / r_c^(d+1) * f'(q)

- Wendland C2:  f = (1 - q)^4 (1 + 4 q);  sigma_2 = 7 / pi,  sigma_3 = 21 / (2 pi).
- cubic spline (M4, support r_c): f = 6 (q^3 - q^2) + 1 for q <= 1/2, 2 (1 - q)^3 above;
  sigma_2 = 40 / (7 pi), sigma_3 = 8 / pi.

W has units 1/m^d and dW/dr 1/m^(d+1). The Numba functions (``kernel_value``,
``kernel_gradient``, ``kernel_sigma``) live in ``lamella.backends.numba.kernels`` and are
re-exported here; they take the kernel as an integer code (``KernelKind.code``): integers never
leave the code, files and APIs use the enum's string value.
"""

from __future__ import annotations

import enum

import numpy as np

from lamella._validate import parse_enum
from lamella.backends.numba.kernels import (
    CUBIC_SPLINE,
    WENDLAND_C2,
    kernel_gradient,
    kernel_sigma,
    kernel_value,
    kernel_values,
)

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


_CODES = {KernelKind.WENDLAND_C2: WENDLAND_C2, KernelKind.CUBIC_SPLINE: CUBIC_SPLINE}


def evaluate(
    kind: KernelKind | str, dim: int, r: np.ndarray, support_radius: float, *, grad: bool = False
) -> np.ndarray:
    """W(r) (1/m^dim) or, with ``grad``, dW/dr (1/m^(dim+1)) for an array of distances r (m)."""
    if dim not in (2, 3):
        raise ValueError(f"dim: {dim!r}; allowed: 2 or 3")
    r = np.ascontiguousarray(r, dtype=np.float64)
    flat = kernel_values(KernelKind.parse(kind).code, dim, r.ravel(), float(support_radius), grad)
    return flat.reshape(r.shape)
