"""Insoluble surfactant: equations of state, concentration, film elasticity, surface diffusion.

Each particle carries an amount s_i (mol); the concentration on each interface is
Gamma_i = s_i / A_i (mol/m^2) with A_i the particle's film area. Stretching a region dilutes
Gamma, raises the tension and pulls back: the Marangoni elasticity of real films.

Equations of state (gamma: tension of ONE interface, N/m; R the gas constant, T in K):

- linear: gamma = gamma0 - R T Gamma
- Langmuir (Szyszkowski): gamma = gamma0 + R T Gamma_inf ln(1 - Gamma / Gamma_inf), defined for
  Gamma < Gamma_inf (a concentration at or above saturation is an error).

A compressed surface cannot lower its tension without bound: a monolayer collapses (or a soluble
surfactant leaves for the bulk) at a surface pressure of about 0.05 N/m, so the tension of a
compressed surface holds at ``minimum_tension`` (FilmParameters; 0.02 N/m, water's 0.072 less
that collapse pressure) above the collapse concentration Gamma_c (gamma(Gamma_c) = the
minimum, ``collapse_concentration``), where the elasticity is 0. A retracting rim, which
gathers the surfactant of the film it sweeps, sits there (docs/design/dynamics.md).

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

__all__ = ["GAS_CONSTANT", "EquationOfState", "collapse_concentration", "diffusion_rate",
           "elasticity", "free_energy", "surface_tension", "with_concentration"]

GAS_CONSTANT = 8.314462618  # J/(mol K)


class EquationOfState(enum.Enum):
    """Surface tension as a function of the surfactant concentration."""

    LINEAR = "linear"
    LANGMUIR = "langmuir"


def collapse_concentration(eos: EquationOfState, tension_clean: float, temperature: float,
                           saturation: float, minimum: float) -> float:
    """Gamma_c, mol/m^2: the concentration whose tension is ``minimum`` (N/m); inf for a
    minimum <= 0 (no collapse). Arguments as in ``surface_tension``."""
    if minimum <= 0.0:
        return math.inf
    rt = GAS_CONSTANT * temperature
    if eos is EquationOfState.LINEAR:
        return max(tension_clean - minimum, 0.0) / rt
    return -saturation * math.expm1(min(minimum - tension_clean, 0.0) / (rt * saturation))


def surface_tension(concentration: np.ndarray, eos: EquationOfState, tension_clean: float,
                    temperature: float, saturation: float, minimum: float = 0.0) -> np.ndarray:
    """gamma(Gamma) of one interface, N/m.

    Args:
        concentration: Gamma, mol/m^2.
        eos: linear or Langmuir.
        tension_clean: gamma0, the tension without surfactant, N/m.
        temperature: T, K.
        saturation: Gamma_inf, mol/m^2 (Langmuir only).
        minimum: the collapsed surface's tension, N/m (module docstring); 0: none (the law
            goes on to tensions <= 0, or to the Langmuir saturation).
    """
    rt = GAS_CONSTANT * temperature
    collapse = collapse_concentration(eos, tension_clean, temperature, saturation, minimum)
    g = np.minimum(concentration, collapse)
    if eos is EquationOfState.LINEAR:
        tension = tension_clean - rt * g
    else:
        tension = tension_clean + rt * saturation * np.log1p(-g / saturation)
    if math.isfinite(collapse):
        return np.where(g >= collapse, minimum, np.maximum(tension, minimum))
    return tension


def free_energy(concentration: np.ndarray, eos: EquationOfState, tension_clean: float,
                temperature: float, saturation: float, minimum: float = 0.0) -> np.ndarray:
    """f(Gamma), the free energy per area of one interface with its surfactant, J/m^2: the
    function with f - Gamma f' = gamma(Gamma) (``surface_tension``; arguments alike), so that
    the film's interfacial energy is sum_i 2 A_i f(Gamma_i) at fixed amounts s_i = Gamma_i A_i.
    Defined up to a term c Gamma, whose sum over the film, 2 c sum_i s_i, is conserved.
    Linear: gamma0 + R T Gamma (ln Gamma - 1); Langmuir: gamma0 + R T (Gamma ln Gamma +
    (Gamma_inf - Gamma) ln(Gamma_inf - Gamma) - Gamma_inf ln Gamma_inf); beyond the collapse
    concentration Gamma_c its tangent at Gamma_c (f - Gamma f' = the minimum tension)."""
    rt = GAS_CONSTANT * temperature
    g = np.asarray(concentration, dtype=np.float64)
    collapse = collapse_concentration(eos, tension_clean, temperature, saturation, minimum)
    if math.isfinite(collapse) and np.any(g > collapse):
        at = np.array([collapse])
        value = free_energy(at, eos, tension_clean, temperature, saturation)[0]
        slope = (value - minimum) / collapse if collapse > 0.0 else 0.0
        inside = free_energy(np.minimum(g, collapse), eos, tension_clean, temperature,
                             saturation)
        return np.where(g > collapse, value + slope * (g - collapse), inside)
    with np.errstate(divide="ignore", invalid="ignore"):
        g_log_g = np.where(g > 0.0, g * np.log(np.where(g > 0.0, g, 1.0)), 0.0)
        if eos is EquationOfState.LINEAR:
            return tension_clean + rt * (g_log_g - g)
        rest = saturation - g
        rest_log = np.where(rest > 0.0, rest * np.log(np.where(rest > 0.0, rest, 1.0)), 0.0)
    return tension_clean + rt * (g_log_g + rest_log - saturation * math.log(saturation))


def elasticity(concentration: np.ndarray, eos: EquationOfState, temperature: float,
               saturation: float, collapse: float = math.inf) -> np.ndarray:
    """Film elasticity E = 2 Gamma |dgamma/dGamma| of both faces, N/m; 0 at or beyond the
    ``collapse`` concentration Gamma_c (mol/m^2, ``collapse_concentration``)."""
    rt = GAS_CONSTANT * temperature
    g = np.asarray(concentration, dtype=np.float64)
    if eos is EquationOfState.LINEAR:
        modulus = 2.0 * rt * g
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            modulus = 2.0 * rt * g * saturation / (saturation - g)
    return np.where(g < collapse, modulus, 0.0) if math.isfinite(collapse) else modulus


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
