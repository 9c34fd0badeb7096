"""Film thickness from the particle distribution (the paper's key idea).

    h_i = sum_j V_j W(|P_i (x_i - x_j)|)      (m; V_j in m^3, the 2-D kernel W in 1/m^2)

over i's tangential neighbours, the self term j = i included, with P_i the projector on i's tangent
plane. The area of particle i is A_i = V_i / h_i (m^2). Near a rim the sum lacks the support the
wire cuts off (measured -25 %); mirror ghosts (``lamella.boundary.mirror_ghosts``) add it back.

Units: h (``thickness``) in m, V in m^3, velocities in m/s. The Numba kernels
``projected_density`` and ``xsph_velocity`` live in ``lamella.backends.numba.thickness`` and are
re-exported here; the thickness updates below are NumPy.
"""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.thickness import projected_density, xsph_velocity

__all__ = ["MAX_STRAIN", "advect_thickness", "match_volume", "projected_density", "xsph_velocity"]


MAX_STRAIN = 1.0
"""Largest |dt div_s(u)| of one step in the thickness advection: the advection bound keeps a
resolved flow below it (dt |v| <= 0.8 dx); a one-sided divergence on a neighbourhood of a few
particles (a rim, a pinch) can read 1e8 /s and overflow e^(-dt div u)."""


def advect_thickness(advected: np.ndarray, measured: np.ndarray, divergence: np.ndarray,
                     dt: float, blend_rate: float) -> np.ndarray:
    """The advected thickness after one step, m: Dh/Dt = -h div_s(u) integrated exactly over the
    step (h e^(-dt div u), always positive, |dt div u| capped at ``MAX_STRAIN``), then relaxed
    towards the thickness from the particle distribution at ``blend_rate`` (1/s).

    Args:
        advected: h_hat (N,), m. measured: h from sum V W (N,), m. divergence: div_s(u) (N,),
        1/s. dt: s. blend_rate: 1/s.
    """
    out = advected * np.exp(-np.clip(dt * divergence, -MAX_STRAIN, MAX_STRAIN))
    out += min(1.0, dt * blend_rate) * (measured - out)
    return out


def match_volume(advected: np.ndarray, measured: np.ndarray, volumes: np.ndarray) -> np.ndarray:
    """``advected`` scaled so that sum_i A_i h_i = sum_i V_i with A_i = V_i / measured_i: the
    liquid volume the advected thickness describes stays the particles' volume exactly."""
    return advected * (volumes.sum() / (volumes * advected / measured).sum())
