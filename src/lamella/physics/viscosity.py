"""Surface viscosity and the tangential regulariser, in the central pair form.

The liquid's in-plane stress is that of a Newtonian sheet (Boussinesq-Scriven): per unit mass,
a = nu (LB(u) + 2 grad_s(div_s u)) in the continuum limit, with nu = mu / rho, from the central
pair operator

    C(f)_i = (d + 2) / (h_i A_i) sum_j A_i A_j hbar_ij S_ij l_ij ((f_j - f_i) . e_ij) e_ij,

d = 2, S_ij the second-moment-normalised pair weights of ``operators.pair_weights``, e_ij the
unit 3-D offset and l_ij = min(l_i, l_j) a per-particle limiter (below). Each pair's term lies
along e_ij and is equal and opposite for i and j, so C moves no linear and no angular momentum,
and it is zero for every rigid motion (translation or rotation, of a flat or curved film): a
spinning bubble keeps its angular momentum and a translating one its momentum. For a
divergence-free flow it is LB(u); for a compressional one LB(u) + 2 grad(div u): the sheet's
shear viscosity mu h and a dilatational viscosity 2 mu h. Trouton's sheet has 3 mu h (a 1-D
extension feels 4 mu h): ``TroutonViscosity`` adds the remaining mu h grad(div u).

Stability by construction. C is self-adjoint and negative semi-definite in the mass-weighted
inner product (m_i = rho h_i A_i), and for any w, sum_pairs c_ij ((w_j - w_i) . e_ij)^2 <=
2 sum_i |w_i|^2 sum_j c_ij, so its spectral radius is at most 2 max_i D_i with D_i =
(d + 2) sum_j A_j hbar_ij S_ij l_ij / h_i (``operators.exchange_rate``). The limiter
l_i = min(1, D_max / D_i) caps every D_i at a ceiling D_max, whatever the neighbourhood (3
neighbours of a pinch, areas of 0.26 dx^2): then an explicit viscous step of dt <= 1 / (2 nu
D_max) and the regulariser's step below each multiply the kinetic energy by a factor in [0, 1].
On regular and 0.2 dx-jittered films D_i <= 11.8 / dx^2 and the ceilings (24 / dx^2 for the
viscosity, 1 / (2 sqrt(alpha)) for the regulariser) leave them untouched.

- viscosity: a = (mu / rho + nu_art) C(v), m/s^2;
- the remaining dilatational (Trouton) viscosity, optional: a = (mu / rho) grad_s(div_s u);
- hyperviscosity (the regulariser of PHYSICS.md 3d): per step v -= alpha C(C(v)), alpha =
  eps (dx / pi)^4 / 9: a compressional mode of wavelength lambda loses eps (2 dx / lambda)^4 of
  its amplitude per step (C -> -3 k^2 on it), a shear mode a ninth of that. Wire particles enter
  as boundary values: C(v) is zeroed on them before the second application.
"""

from __future__ import annotations

import math

import numpy as np

from lamella.backends.numba.operators import central_exchange, exchange_rate
from lamella.surface import PointSurface

__all__ = ["HYPERVISCOUS_SCALE", "VISCOUS_CEILING", "central_rate", "hyperviscous_change",
           "limits", "stress_divergence", "trouton_acceleration", "viscous_time_step"]

CENTRAL_FACTOR = 4.0  # d + 2 in two dimensions: C -> LB + 2 grad div
HYPERVISCOUS_SCALE = 1.0 / 9.0  # alpha = eps (dx / pi)^4 / 9: C^2 -> 9 k^4 on compression
VISCOUS_CEILING = 24.0  # D_max dx^2 of the viscous term; the lattice has D_i dx^2 <= 11.8


def central_rate(surface: PointSurface, thickness: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """D_i = 4 sum_j A_j hbar_ij S_ij / h_i (N,), 1/m^2: the diagonal of C at each particle,
    which bounds its spectral radius (module docstring). ``thickness`` (m) and ``areas`` (m^2)
    are the particles' h and A. ``Workspace.central_rate`` holds it once per step."""
    nb = surface.neighbors
    return CENTRAL_FACTOR * exchange_rate(nb.offsets, nb.indices, surface.pair_weights, areas,
                                          thickness)


def limits(rate: np.ndarray, ceiling: float) -> np.ndarray:
    """The limiter l_i = min(1, D_max / D_i) (N,) that caps every particle's D_i (``rate``,
    1/m^2, of ``central_rate``) at ``ceiling`` D_max (1/m^2)."""
    return np.minimum(1.0, ceiling / np.maximum(rate, 1e-300))


def stress_divergence(surface: PointSurface, thickness: np.ndarray, areas: np.ndarray,
                      values: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """C(f) of the columns of ``values`` (N, 3), units of values / m^2, with the limiter
    ``limit`` (N,) of ``limits``. ``thickness`` (m) and ``areas`` (m^2) are h and A."""
    nb = surface.neighbors
    exchange = central_exchange(nb.offsets, nb.indices, surface.state.positions,
                                surface.pair_weights, areas, thickness, limit, values)
    return exchange * (CENTRAL_FACTOR / (thickness * areas))[:, None]


def viscous_time_step(kinematic_viscosity: float, spacing: float) -> float:
    """The explicit viscous step the limiter makes stable, dt = 1 / (2 nu D_max) = dx^2 /
    (48 nu), s; ``kinematic_viscosity`` nu in m^2/s, ``spacing`` dx in m."""
    return spacing**2 / (2.0 * VISCOUS_CEILING * kinematic_viscosity)


def hyperviscous_change(surface: PointSurface, thickness: np.ndarray, areas: np.ndarray,
                        velocities: np.ndarray, factor: float, spacing: float,
                        wire: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """alpha C(C(v)), m/s, to subtract from the velocities (N, 3); ``factor`` eps, ``spacing``
    dx in m, ``wire`` (N,) bool: particles whose velocity is prescribed (their change is 0),
    ``rate`` the D_i of ``central_rate``, 1/m^2."""
    alpha = factor * HYPERVISCOUS_SCALE * (spacing / math.pi) ** 4
    limit = limits(rate, 1.0 / (2.0 * math.sqrt(alpha)))
    inner = stress_divergence(surface, thickness, areas, velocities, limit)
    inner[wire] = 0.0
    change = stress_divergence(surface, thickness, areas, inner, limit)
    change[wire] = 0.0
    return change * alpha


def trouton_acceleration(surface: PointSurface, velocities: np.ndarray, viscosity: float,
                         density: float) -> np.ndarray:
    """(mu / rho) grad_s(div_s u), m/s^2 (N, 3): the part of Trouton's sheet viscosity that the
    central form of ``stress_divergence`` leaves out; mu in Pa s, rho in kg/m^3."""
    return viscosity / density * surface.gradient(surface.divergence(velocities))
