"""Particle shifting: a kinematic regulariser with a conservative remap (issue #12, item 7).

The background pressure p_b keeps the particles regular by a force, and a force that keeps an
arrangement regular resists its shear too: a 2-D crystal's rigidity of order p_b, which holds a
film's slow buoyant flows (Rayleigh-Taylor) still (``docs/design/dynamics.md``). Shifting
instead moves each particle, after the drift, by a small tangential displacement down the
gradient of the particle concentration C = sum_j A_j W_ij (Lind, Xu, Stansby and Rogers 2012,
J. Comput. Phys. 231), the pair form of the unit 2-D pressure (``physics.marangoni``):

    s_i = -kappa r_c^2 sum_j ((A_i^2 + A_j^2) / (2 A_i)) grad W_ij    (-kappa r_c^2 grad C on
                                                                      equal areas),

with kappa (``FilmParameters.shifting``) per step and |s_i| capped at ``MAX_SHIFT`` spacings.
A sheared lattice has a uniform C: shifting does not resist shear. It moves no particle on a
wire or near a free edge (the concentration's deficit there is the edge, not disorder).

A particle that moves relative to the liquid must not carry the liquid with it: the volume,
the surfactant and the momentum are remapped over the shift with the conservative upwind pair
flux of ``operators.shift_exchange`` (what crosses each particle's moving boundary),

    dV_i = sum_j q_ij h_up,   dS_i = sum_j q_ij Gamma_up,   d(V v)_i = sum_j q_ij (h v)_up,

so that the thickness field, the concentration and the velocity stay where they were, to first
order in s, and the total volume, surfactant and momentum are conserved to round-off. The
advected thickness follows: h <- h (V' / V) exp(-div_s s).
"""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.fields import row_lengths
from lamella.backends.numba.marangoni import pair_pressure_acceleration
from lamella.backends.numba.operators import shift_exchange
from lamella.topology.edges import dilated

__all__ = ["MAX_SHIFT", "remap", "shift_displacements"]

MAX_SHIFT = 0.05
"""Largest shift of one step, in particle spacings."""


def shift_displacements(surface, film, thickness: np.ndarray, edge_weight: np.ndarray,
                        wire: np.ndarray, coefficient: float, spacing: float, kind: int
                        ) -> np.ndarray:
    """The shifts s (N, 3), m, of the module docstring: ``surface`` the ``PointSurface`` of
    ``film`` (its rims' mirror ghosts take part), ``thickness`` h (N,) m, ``edge_weight`` (N,)
    the free-edge weights, ``wire`` (N,) bool, ``coefficient`` kappa (-), ``spacing`` dx m,
    ``kind`` the kernel code."""
    n = film.count
    ones = np.ones(n)
    unit = surface.source_sum(pair_pressure_acceleration, (thickness, ones, film.volumes),
                              film.positions, surface.tangent1, surface.tangent2,
                              film.volumes, thickness, ones, 1.0, surface.support_radius, kind)
    # unit_i = -(1 / V_i) sum_j (A_i^2 + A_j^2) grad W_ij at rho = 1, P = 1: times h_i / 2 it
    # is -sum_j ((A_i^2 + A_j^2) / (2 A_i)) grad W_ij (1/m)
    shifts = (coefficient * surface.support_radius**2 * 0.5) * thickness[:, None] * unit
    length = row_lengths(shifts)
    cap = MAX_SHIFT * spacing
    over = length > cap
    shifts[over] *= (cap / length[over])[:, None]
    nb = surface.neighbors
    still = wire | (dilated(nb.offsets, nb.indices, edge_weight) > 0.0)
    shifts[still] = 0.0
    return shifts


def remap(surface, positions: np.ndarray, shifts: np.ndarray, areas: np.ndarray,
          thickness: np.ndarray, concentration: np.ndarray, volumes: np.ndarray,
          amounts: np.ndarray, velocities: np.ndarray, kind: int
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(volumes (N,) m^3, surfactant amounts (N,) mol, velocities (N, 3) m/s) after the shifts
    (module docstring), on the step's starting geometry: ``positions`` (N, 3) m and ``areas``
    (N,) m^2 of ``surface``, ``thickness`` (N,) m and ``concentration`` (N,) mol/m^2 there."""
    nb = surface.neighbors
    fields = np.empty((positions.shape[0], 5))
    fields[:, 0] = thickness
    fields[:, 1] = concentration
    fields[:, 2:] = thickness[:, None] * velocities
    change = shift_exchange(nb.offsets, nb.indices, positions, shifts, areas, fields,
                            surface.support_radius, kind)
    new_volumes = volumes + change[:, 0]
    new_velocities = (volumes[:, None] * velocities + change[:, 2:]) / new_volumes[:, None]
    return new_volumes, amounts + change[:, 1], new_velocities
