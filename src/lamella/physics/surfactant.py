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

    ds_i/dt = D_s sum_j A_i A_j S_ij (Gamma_j - Gamma_i)      (``operators.pair_exchange``)

with S_ij the symmetrised, second-moment-normalised Brookshaw weight (PHYSICS.md 3b):
antisymmetric in i, j, consistent on a regular lattice.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from lamella.operators import pair_exchange

__all__ = ["GAS_CONSTANT", "EquationOfState", "diffusion_rate", "elasticity", "free_energy",
           "surface_tension", "with_concentration"]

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


def free_energy(concentration: np.ndarray, eos: EquationOfState, tension_clean: float,
                temperature: float, saturation: float) -> np.ndarray:
    """f(Gamma), the free energy per area of one interface with its surfactant, J/m^2: the
    function with f - Gamma f' = gamma(Gamma) (``surface_tension``; arguments alike), so that
    the film's interfacial energy is sum_i 2 A_i f(Gamma_i) at fixed amounts s_i = Gamma_i A_i.
    Defined up to a term c Gamma, whose sum over the film, 2 c sum_i s_i, is conserved.
    Linear: gamma0 + R T Gamma (ln Gamma - 1); Langmuir: gamma0 + R T (Gamma ln Gamma +
    (Gamma_inf - Gamma) ln(Gamma_inf - Gamma) - Gamma_inf ln Gamma_inf)."""
    rt = GAS_CONSTANT * temperature
    g = np.asarray(concentration, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g_log_g = np.where(g > 0.0, g * np.log(np.where(g > 0.0, g, 1.0)), 0.0)
        if eos is EquationOfState.LINEAR:
            return tension_clean + rt * (g_log_g - g)
        rest = saturation - g
        rest_log = np.where(rest > 0.0, rest * np.log(np.where(rest > 0.0, rest, 1.0)), 0.0)
    return tension_clean + rt * (g_log_g + rest_log - saturation * math.log(saturation))


def elasticity(concentration: np.ndarray, eos: EquationOfState, temperature: float,
               saturation: float) -> np.ndarray:
    """Film elasticity E = 2 Gamma |dgamma/dGamma| of both faces, N/m."""
    rt = GAS_CONSTANT * temperature
    if eos is EquationOfState.LINEAR:
        return 2.0 * rt * concentration
    return 2.0 * rt * concentration * saturation / (saturation - concentration)


def diffusion_rate(offsets, indices, pair_weights, areas, concentration,
                   diffusivity) -> np.ndarray:
    """ds_i/dt of surface diffusion, mol/s, in the conservative pair form of the module doc.

    ``pair_weights``: S_ij (``operators.pair_weights``); areas: A (N,), m^2; concentration:
    Gamma (N,), mol/m^2; ``diffusivity``: D_s, m^2/s.
    """
    exchange = pair_exchange(offsets, indices, pair_weights, areas, np.ones(areas.shape[0]),
                             concentration[:, None])
    return diffusivity * exchange[:, 0]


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
