"""Numba kernel of the enclosed gas's volume (wrapped by ``lamella.physics.gas.mesh_volume``,
which documents the method): the flat tetrahedra of a triangle mesh about a reference point
plus the curved film's caps above its triangles.

Units: positions and the reference in m, curvature in 1/m, volumes in m^3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["mesh_volume_sums"]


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
