"""Insoluble surfactant: equations of state, concentration, film elasticity, surface diffusion.

Each particle carries an amount s_i (mol); the concentration on each interface is
Gamma_i = s_i / A_i (mol/m^2) with A_i the particle's film area. Stretching a region dilutes
Gamma, raises the tension and pulls back: the Marangoni elasticity of real films.

Equations of state (gamma: tension of ONE interface, N/m; R the gas constant, T in K):

- linear: gamma = gamma0 - R T Gamma
- Langmuir (Szyszkowski): gamma = gamma0 + R T Gamma_inf ln(1 - Gamma / Gamma_inf), defined for
  Gamma < Gamma_inf (a concentration at or above saturation is an error).

Film (Gibbs) elasticity of both faces: E = 2 Gamma |dgamma/dGamma| (N/m); the in-plane (Marangoni)
wave speed is sqrt(E / (rho h)).

Surface diffusion, D_s LB(Gamma), is written as a pair flux that conserves sum_i s_i exactly:

    ds_i/dt = sum_j D_s A_i A_j (Gamma_j - Gamma_i) (c_i + c_j) F_ij,

with F_ij = -(dW/dr)/r and c_i = 2 / sum_j A_j F_ij r_ij^2 the second-moment normalisation of the
Brookshaw Laplacian (PHYSICS.md 3b): antisymmetric in i, j, consistent on a regular lattice.
"""

from __future__ import annotations

import enum
import math

import numpy as np
from numba import njit, prange

from lamella.kernels import kernel_gradient

__all__ = ["GAS_CONSTANT", "EquationOfState", "diffusion_rate", "elasticity", "surface_tension",
           "with_concentration"]

GAS_CONSTANT = 8.314462618  # J/(mol K)


class EquationOfState(enum.Enum):
    """Surface tension as a function of the surfactant concentration."""

    LINEAR = "linear"
    LANGMUIR = "langmuir"


def surface_tension(concentration: np.ndarray, eos: EquationOfState, tension_clean: float,
                    temperature: float, saturation: float) -> np.ndarray:
    """gamma(Gamma) of one interface, N/m.

    Args:
        concentration: Gamma, mol/m^2.
        eos: linear or Langmuir.
        tension_clean: gamma0, the tension without surfactant, N/m.
        temperature: T, K.
        saturation: Gamma_inf, mol/m^2 (Langmuir only).
    """
    rt = GAS_CONSTANT * temperature
    if eos is EquationOfState.LINEAR:
        return tension_clean - rt * concentration
    return tension_clean + rt * saturation * np.log1p(-concentration / saturation)


def elasticity(concentration: np.ndarray, eos: EquationOfState, temperature: float,
               saturation: float) -> np.ndarray:
    """Film elasticity E = 2 Gamma |dgamma/dGamma| of both faces, N/m."""
    rt = GAS_CONSTANT * temperature
    if eos is EquationOfState.LINEAR:
        return 2.0 * rt * concentration
    return 2.0 * rt * concentration * saturation / (saturation - concentration)


@njit(cache=True, parallel=True)
def diffusion_rate(offsets, indices, positions, tangent1, tangent2, areas, concentration,
                   diffusivity, support_radius, kind):
    """ds_i/dt of surface diffusion, mol/s, in the conservative pair form of the module doc.

    ``diffusivity``: D_s, m^2/s; the other arguments as in ``lamella.operators``.
    """
    n = positions.shape[0]
    scale = np.zeros(n)
    for i in prange(n):
        moment = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            f, r2 = _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind)
            moment += areas[j] * f * r2
        scale[i] = 2.0 / moment if moment > 0.0 else 0.0
    rate = np.zeros(n)
    for i in prange(n):
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            if j == i:
                continue
            # the pair weight of the i-j pair must be the same seen from i and from j: use the
            # mean of both tangent-plane distances' kernel weights
            fi, _ = _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind)
            fj, _ = _pair_weight(j, i, positions, tangent1, tangent2, support_radius, kind)
            total += areas[j] * (concentration[j] - concentration[i]) * \
                (scale[i] + scale[j]) * 0.5 * (fi + fj)
        rate[i] = diffusivity * areas[i] * total
    return rate


@njit(cache=True, inline="always")
def _pair_weight(i, j, positions, tangent1, tangent2, support_radius, kind):
    ex = positions[j, 0] - positions[i, 0]
    ey = positions[j, 1] - positions[i, 1]
    ez = positions[j, 2] - positions[i, 2]
    u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
    v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
    r2 = u * u + v * v
    if r2 <= 0.0:
        return 0.0, 0.0
    r = math.sqrt(r2)
    return -kernel_gradient(kind, 2, r, support_radius) / r, r2


def with_concentration(state, concentration: float, support_factor: float = 3.0):
    """A copy of ``state`` whose surfactant is uniform at ``concentration`` (mol/m^2) over the
    areas the dynamics see (V / h with h from the particle distribution, support
    ``support_factor`` spacings), so that a uniform film starts without Marangoni forces."""
    from lamella.surface import PointSurface

    if not (math.isfinite(concentration) and concentration >= 0.0):
        raise ValueError(f"concentration: {concentration!r}; allowed: a finite value >= 0 "
                         "mol/m^2")
    surface = PointSurface(state, support_factor * state.nominal_spacing)
    out = state.copy()
    out.surfactant_amount = concentration * surface.areas
    return out
