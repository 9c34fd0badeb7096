"""Capillary force of the film's two interfaces, along the normal.

    a = (2 gamma / (rho h)) (LB(x) . n) n = -(2 gamma kappa / (rho h)) n

with kappa = kappa1 + kappa2 from the height-function fit (2/R on a sphere with outward normals,
so a sphere is pulled inward with 4 gamma / (rho h R)). Only the normal part is used: the
tangential part of a discrete LB(x) acts as an attractive pair force (tensile instability,
PHYSICS.md 3b). The tangential balance of the tension is the Marangoni term.
"""

from __future__ import annotations

import numpy as np

__all__ = ["capillary_pressure"]


def capillary_pressure(surface_tension: np.ndarray, mean_curvature: np.ndarray) -> np.ndarray:
    """The normal stress of both interfaces, -2 gamma kappa, Pa (the force per area along n)."""
    return -2.0 * surface_tension * mean_curvature
