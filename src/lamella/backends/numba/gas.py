"""Numba kernel of the enclosed gas's volume (wrapped by ``lamella.physics.gas.mesh_volume``,
which documents the method): the flat tetrahedra of a triangle mesh about a reference point
plus the curved film's caps above its triangles.

Units: positions and the reference in m, curvature in 1/m, volumes in m^3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["mesh_area_sums", "mesh_volume_sums"]


@njit(cache=True)
def mesh_volume_sums(positions: np.ndarray, curvature: np.ndarray, triangles: np.ndarray,
                     centre: np.ndarray) -> tuple[float, float]:
    """(sum over triangles of det(a, b, d), sum of area x sum over edges of (kappa_p + kappa_q)
    |x_q - x_p|^2), a, b, d the vertices about ``centre``: the flat volume is the first over 6,
    the caps' the second over 96. Serial, in triangle order (bitwise the same at any thread
    count)."""
    flat = 0.0
    caps = 0.0
    for t in range(triangles.shape[0]):
        i, j, k = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        ax, ay, az = (positions[i, 0] - centre[0], positions[i, 1] - centre[1],
                      positions[i, 2] - centre[2])
        bx, by, bz = (positions[j, 0] - centre[0], positions[j, 1] - centre[1],
                      positions[j, 2] - centre[2])
        dx, dy, dz = (positions[k, 0] - centre[0], positions[k, 1] - centre[1],
                      positions[k, 2] - centre[2])
        flat += (ay * bz - az * by) * dx + (az * bx - ax * bz) * dy + (ax * by - ay * bx) * dz
        ux, uy, uz = bx - ax, by - ay, bz - az
        vx, vy, vz = dx - ax, dy - ay, dz - az
        wx, wy, wz = dx - bx, dy - by, dz - bz
        cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        area = 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
        edges = ((curvature[i] + curvature[j]) * (ux * ux + uy * uy + uz * uz)
                 + (curvature[j] + curvature[k]) * (wx * wx + wy * wy + wz * wz)
                 + (curvature[k] + curvature[i]) * (vx * vx + vy * vy + vz * vz))
        caps += area * edges
    return flat, caps


@njit(cache=True)
def mesh_area_sums(positions: np.ndarray, curvature: np.ndarray, triangles: np.ndarray
                   ) -> tuple[float, float]:
    """(sum of the flat triangles' areas, sum of their caps' excess areas), m^2: the cap over a
    triangle is the sphere of curvature kappa (the mean of its vertices', kappa = 2 / R) through
    its vertices, seen from its centre (so that the caps tile the surface), whose excess over the
    flat triangle is, to leading order, (kappa^2 / 8) A ((a^2 + b^2 + c^2) / 4 - R_c^2) with the
    circumradius R_c (capped at the longest edge on degenerate triangles). Serial, in triangle
    order."""
    flat = 0.0
    caps = 0.0
    for t in range(triangles.shape[0]):
        i, j, k = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        ux, uy, uz = (positions[j, 0] - positions[i, 0], positions[j, 1] - positions[i, 1],
                      positions[j, 2] - positions[i, 2])
        vx, vy, vz = (positions[k, 0] - positions[i, 0], positions[k, 1] - positions[i, 1],
                      positions[k, 2] - positions[i, 2])
        wx, wy, wz = vx - ux, vy - uy, vz - uz
        cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        area = 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
        flat += area
        if area <= 0.0:
            continue
        a2 = ux * ux + uy * uy + uz * uz
        b2 = vx * vx + vy * vy + vz * vz
        c2 = wx * wx + wy * wy + wz * wz
        circum2 = min(a2 * b2 * c2 / (16.0 * area * area), max(a2, b2, c2))
        kappa = (curvature[i] + curvature[j] + curvature[k]) / 3.0
        caps += 0.125 * kappa * kappa * area * (0.25 * (a2 + b2 + c2) - circum2)
    return flat, caps
