"""Marangoni force: the tangential acceleration 2 grad_s(gamma) / (rho h) of a film whose two
interfaces pull with the tension gamma each.

Written as the gradient of a 2-D pressure P = 2 (gamma_max - gamma) + p_b (N/m), with gamma_max
the film's largest tension of the step (``lamella.terms.marangoni``), a = -grad_s(P) / (rho h),
which is the same force since gamma_max and the background pressure p_b are the same for every
particle, in the symmetric, momentum-conserving SPH pair form:

    a_i = -(1 / rho) sum_j V_j (P_i / h_i^2 + P_j / h_j^2) grad_w_ij      (projected on i's plane)

Near a wire the rims' mirror ghosts take part as sources with the fields of the particles they
mirror, so that the film pushes on its mirror image as on more film (no net push into the wire).

P >= p_b > 0 (p_b = 0.01 N/m by default), so the pair force is repulsive and the particles stay
regular: the tensile instability of the uniform tension (a negative pressure -2 gamma) never
enters, and p_b (``Marangoni.background_pressure``) keeps a film without surfactant regular
too (PHYSICS.md 3d measured this form against hyperviscosity, XSPH and shifting).

Units: gamma (``surface_tension``) and P in N/m, rho in kg/m^3, h (``thickness``) in m,
accelerations in m/s^2. The Numba kernel ``pair_pressure_acceleration`` lives in
``lamella.backends.numba.marangoni`` and is re-exported here.
"""

from __future__ import annotations

from lamella.backends.numba.marangoni import pair_pressure_acceleration

__all__ = ["pair_pressure_acceleration"]
