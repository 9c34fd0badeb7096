"""In-film pressure of the thickness profile (the slides' 2 grad(kappa_h gamma) term), optional.

The two interfaces of a film whose thickness varies sit at +-h/2 around the mid-surface, each
with curvature LB(h/2), so the liquid between them is at p = p_air - (gamma / 2) LB(h) and the
force per area on the film is -h grad(p) = (gamma h / 2) grad(LB h):

    a = (gamma / (2 rho)) grad_s(LB_s h)      (m/s^2; gamma in N/m, rho in kg/m^3, h in m)

It smooths thickness ripples (a fourth-order term: its dt bound falls as dx^2). The divergence
term of the slides is the Trouton viscosity of ``physics.viscosity``.
"""

from __future__ import annotations

import numpy as np

from lamella.surface import PointSurface

__all__ = ["thickness_capillary_acceleration", "thickness_capillary_bound"]


def thickness_capillary_acceleration(surface: PointSurface, tension: np.ndarray,
                                     thickness: np.ndarray, density: float) -> np.ndarray:
    """(gamma / (2 rho)) grad_s(LB_s h), (N, 3), m/s^2."""
    return (tension / (2.0 * density))[:, None] * surface.gradient(surface.laplacian(thickness))


def thickness_capillary_bound(spacing: float, tension: float, density: float) -> float:
    """The stable dt of the term's grid mode (k = pi / dx): 2 / omega, omega =
    sqrt(gamma / (2 rho)) k^2; s."""
    return 2.0 * spacing * spacing / (np.pi**2 * np.sqrt(tension / (2.0 * density)))
