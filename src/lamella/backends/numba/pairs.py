"""The pair primitives every Numba pair loop shares, inlined into the loops
(``inline="always"``): the offset of a source j from particle i, in world coordinates or in i's
tangent plane, and the kernel factor of the SPH gradient.

Sign: every offset is x_j - x_i (source minus particle; m). With (u, v) = x_ij~ the offset in
i's frame (``tangent1``, ``tangent2``) and r = sqrt(u^2 + v^2), the 2-D kernel gradient with
respect to x_i is grad_w_ij = dW/dr (x_i - x_j)~ / r = F_ij (u, v), F_ij = -(dW/dr) / r >= 0
(1/m^4, ``gradient_factor``).

The floating-point operations are those the loops had when they wrote the offsets out by hand
(``ex * t1x + ey * t1y + ez * t1z``, left to right): results are bit-identical to those loops.
"""

from __future__ import annotations

import math

from numba import njit

from lamella.backends.numba.kernels import kernel_gradient

__all__ = ["gradient_factor", "offset", "projected_distance2", "tangent_offset"]


@njit(cache=True, inline="always")
def offset(source_positions, j, positions, i):
    """x_j - x_i as (ex, ey, ez), m: source j of ``source_positions`` (M, 3) minus particle i of
    ``positions`` (N, 3) (the same array for pairs of particles)."""
    ex = source_positions[j, 0] - positions[i, 0]
    ey = source_positions[j, 1] - positions[i, 1]
    ez = source_positions[j, 2] - positions[i, 2]
    return ex, ey, ez


@njit(cache=True, inline="always")
def tangent_offset(source_positions, j, positions, tangent1, tangent2, i):
    """x_ij~ = (u, v), the offset x_j - x_i projected on i's frame (``tangent1[i]``,
    ``tangent2[i]``, unit vectors), and its length r = sqrt(u^2 + v^2); all in m."""
    ex, ey, ez = offset(source_positions, j, positions, i)
    u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
    v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
    return u, v, math.sqrt(u * u + v * v)


@njit(cache=True, inline="always")
def projected_distance2(source_positions, j, positions, normals, i):
    """|P_i (x_j - x_i)|^2 = |x_j - x_i|^2 - ((x_j - x_i) . n_i)^2, m^2, with P_i the projector
    on i's tangent plane (``normals[i]`` a unit vector). Round-off can make it slightly negative
    for an offset along n_i: callers clamp it where they take a root."""
    ex, ey, ez = offset(source_positions, j, positions, i)
    e_n = ex * normals[i, 0] + ey * normals[i, 1] + ez * normals[i, 2]
    return ex * ex + ey * ey + ez * ez - e_n * e_n


@njit(cache=True, inline="always")
def gradient_factor(r, support_radius, kind):
    """F = -(dW/dr) / r of the 2-D kernel ``kind`` (code) at distance r (m) for the support
    radius r_c (m), 1/m^4 (>= 0); 0 at r <= 0. grad_w_ij = F_ij (u, v) with (u, v) of
    ``tangent_offset``."""
    if r <= 0.0:
        return 0.0
    return -kernel_gradient(kind, 2, r, support_radius) / r
