"""Drainage: the liquid between a film's two faces flows relative to them (issue #16, item 4).

The particles move with the film's faces, which their surfactant makes immobile to the liquid
between them (no slip on both faces): the liquid's flow relative to the faces is the Poiseuille
flow of a gap of width h, a volume flux per unit length (lubrication theory; Mysels, Shinoda and
Frankel 1959, *Soap Films: Studies of Their Thinning*, ch. 4; Schwartz and Roy 1999)

    q = -M grad_s phi,   M = h^3 / (12 mu),   phi = p - rho g . x,   p = -(gamma / 2) LB h,

with mu the liquid's dynamic viscosity (Pa s), phi the driving potential (Pa): the hydrostatic
term of gravity g and the capillary pressure of the faces' own curvature, each face at +-h/2
about the mid-surface with tension gamma. The film's volume moves between particles in two pair
fluxes over the pair Laplacian's weights S_ij:

    dV_i/dt = sum_j A_i A_j S_ij [M_up (phi_g,j - phi_g,i) + M_ij (p_j - p_i)],

gravity's phi_g = -rho g . x with the mobility of the pair's upstream particle
(``operators.upwind_exchange``: first-order upwind, monotone, volumes stay positive under its
Courant bound) and the capillary pressure p with the pair mean M_ij = (M_i + M_j) / 2
(``operators.pair_exchange``), LB h the same pair Laplacian sum_j A_j S_ij (h_j - h_i): the
fourth-order flux is then a product of two symmetric negative semi-definite operators, stable
below a bound (``drainage_bounds``; it falls as h^-3, so liquid gathering at a film's bottom
shortens it). Both fluxes conserve sum_i V_i to round-off: every factor of a pair's flux is the
same from i and from j but the sign.

On a vertical film of uniform thickness h0 whose top is held (no liquid enters there), gravity
alone gives the classic thinning law: below the top,
h(z, t) = sqrt(4 mu z / (rho g t)) down to the depth rho g h0^2 t / (4 mu) where it meets the
film not yet reached (z from the top; the characteristic speed dq/dh = rho g h^2 / (4 mu)).

The surfactant stays with the faces (the particles), the velocities with the particles: the
draining liquid's momentum, which lubrication theory neglects, is not carried.
"""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.operators import pair_exchange, upwind_exchange

__all__ = ["capillary_pressure", "drainage_bounds", "drainage_rate", "mobility"]


def mobility(thickness: np.ndarray, viscosity: float) -> np.ndarray:
    """M = h^3 / (12 mu) of the Poiseuille flow between two immobile faces, m^3 / (Pa s);
    ``thickness`` h (N,) m, ``viscosity`` mu Pa s (> 0)."""
    return thickness**3 / (12.0 * viscosity)


def capillary_pressure(offsets: np.ndarray, indices: np.ndarray, pair_weights: np.ndarray,
                       areas: np.ndarray, thickness: np.ndarray, tension: np.ndarray
                       ) -> np.ndarray:
    """p = -(gamma / 2) LB h (N,), Pa, with the pair Laplacian LB h = sum_j A_j S_ij (h_j - h_i):
    CSR lists, ``pair_weights`` S_ij 1/m^4, ``areas`` A (N,) m^2, ``thickness`` h (N,) m,
    ``tension`` gamma (N,) N/m of one face."""
    exchange = pair_exchange(offsets, indices, pair_weights, areas, np.ones(areas.shape[0]),
                             thickness[:, None])[:, 0]
    return -0.5 * tension * exchange / areas


def drainage_rate(offsets: np.ndarray, indices: np.ndarray, pair_weights: np.ndarray,
                  areas: np.ndarray, thickness: np.ndarray, tension: np.ndarray,
                  positions: np.ndarray, gravity: np.ndarray, density: float,
                  viscosity: float) -> np.ndarray:
    """dV_i/dt (N,), m^3/s, of the module docstring's two pair fluxes: CSR neighbour lists,
    ``pair_weights`` S_ij (1/m^4), ``areas`` A (N,) m^2, ``thickness`` h (N,) m, ``tension``
    gamma (N,) N/m, ``positions`` (N, 3) m, ``gravity`` (3,) m/s^2, ``density`` rho kg/m^3,
    ``viscosity`` mu Pa s."""
    m = mobility(thickness, viscosity)
    potential = -density * (positions @ np.asarray(gravity, dtype=np.float64))
    rate = upwind_exchange(offsets, indices, pair_weights, areas, m, potential)
    pressure = capillary_pressure(offsets, indices, pair_weights, areas, thickness, tension)
    return rate + pair_exchange(offsets, indices, pair_weights, areas, m, pressure[:, None])[:, 0]


def drainage_bounds(thickness: np.ndarray, tension: np.ndarray, gravity: np.ndarray,
                    density: float, viscosity: float, spacing: float) -> dict[str, float]:
    """The explicit drainage step's stability bounds, s. 'drainage': the Courant bound of the
    gravity flux, dx / c with c = dq/dh = rho |g| h^2 / (4 mu) its fastest characteristic.
    'drainage_capillary': the capillary flux is (gamma / 2) A^-1 P_M A^-1 P_1 h with P the pair
    exchanges, whose rates are at most (gamma / 2) M (2 D)^2 with D = max_i sum_j A_j S_ij the
    pair Laplacian's Gershgorin radius, 2.9 / dx^2 on a lattice and on a 0.2 dx jittered film
    (measured); forward Euler is stable below 2 / that rate, dx^4 / (8.5 gamma M) at that D, and
    the bound, dx^4 / (24 gamma M), holds up to D = 4.9 / dx^2. ``thickness`` and ``tension``
    (N,) in m and N/m, ``gravity`` (3,) m/s^2, ``spacing`` dx m."""
    h = float(np.max(thickness))
    bounds = {}
    g = float(np.linalg.norm(gravity))
    if g > 0.0 and h > 0.0:
        bounds["drainage"] = spacing / (density * g * h * h / (4.0 * viscosity))
    capillary = float(np.max(mobility(thickness, viscosity) * tension))
    if capillary > 0.0:
        bounds["drainage_capillary"] = spacing**4 / (24.0 * capillary)
    return bounds
