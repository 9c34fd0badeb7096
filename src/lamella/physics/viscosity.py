"""Viscosity and the tangential regulariser, in the momentum-conserving pair form.

- viscosity: a = (mu / rho + nu_art) LB(v), m/s^2 (``FilmParameters.viscosity`` in Pa s and
  ``artificial_viscosity`` in m^2/s);
- Trouton (extensional) viscosity of a sheet, optional: a = (4 mu / rho) grad_s(div_s u);
- hyperviscosity (the regulariser of PHYSICS.md 3d): per step v -= eps (dx / pi)^4 P L(L(P v)).

L is the pair Laplacian ``operators.pair_exchange`` with thickness weights divided by h_i A_i:
sum_i m_i L(f)_i = 0 exactly for any f (m_i = rho h_i A_i), so these terms move no momentum on a
flat film. The hyperviscosity removes the fraction eps of a grid-scale tangential mode
(wavelength 2 dx) per step and (2 dx / lambda)^4 eps of a mode of wavelength lambda.
"""

from __future__ import annotations

import math

import numpy as np

from lamella.operators import pair_exchange
from lamella.surface import PointSurface

__all__ = ["hyperviscous_change", "mass_laplacian", "trouton_acceleration"]


def mass_laplacian(surface: PointSurface, thickness: np.ndarray, areas: np.ndarray,
                   values: np.ndarray) -> np.ndarray:
    """LB of the columns of ``values`` (N, m) in the momentum-conserving pair form, units of
    values / m^2. ``thickness`` (m) and ``areas`` (m^2) are the particles' h and A."""
    exchange = pair_exchange(surface.neighbors.offsets, surface.neighbors.indices,
                             surface.pair_weights, areas, thickness, values)
    return exchange / (thickness * areas)[:, None]


def hyperviscous_change(surface: PointSurface, thickness: np.ndarray, areas: np.ndarray,
                        velocities: np.ndarray, factor: float, spacing: float) -> np.ndarray:
    """eps (dx / pi)^4 P L(L(P v)), m/s, to subtract from the velocities (N, 3);
    ``factor`` eps, ``spacing`` dx in m."""
    normals = surface.normals
    tangential = velocities - np.einsum("ij,ij->i", velocities, normals)[:, None] * normals
    change = mass_laplacian(surface, thickness, areas,
                            mass_laplacian(surface, thickness, areas, tangential))
    change -= np.einsum("ij,ij->i", change, normals)[:, None] * normals
    return change * (factor * (spacing / math.pi) ** 4)


def trouton_acceleration(surface: PointSurface, velocities: np.ndarray, viscosity: float,
                         density: float) -> np.ndarray:
    """(4 mu / rho) grad_s(div_s u), m/s^2 (N, 3); mu in Pa s, rho in kg/m^3."""
    return 4.0 * viscosity / density * surface.gradient(surface.divergence(velocities))
