"""Numba kernels of the rims (wrapped by ``lamella.boundary``, which documents the mirror
ghosts): the image-method ghosts of polygon wires. Positions in m, volumes in m^3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["polygon_ghosts"]


@njit(cache=True, inline="always")
def _edge_foot(positions, i, vertices, a, b):
    """Parameter t (dimensionless) along the line from vertex a to vertex b of particle i's foot
    point, the distance to the line (m), and the foot point (x, y, z), m."""
    ax, ay, az = vertices[a, 0], vertices[a, 1], vertices[a, 2]
    bx, by, bz = vertices[b, 0] - ax, vertices[b, 1] - ay, vertices[b, 2] - az
    px, py, pz = positions[i, 0] - ax, positions[i, 1] - ay, positions[i, 2] - az
    t = (px * bx + py * by + pz * bz) / (bx * bx + by * by + bz * bz)
    fx, fy, fz = ax + t * bx, ay + t * by, az + t * bz
    dx, dy, dz = fx - positions[i, 0], fy - positions[i, 1], fz - positions[i, 2]
    return t, math.sqrt(dx * dx + dy * dy + dz * dz), fx, fy, fz


@njit(cache=True)
def polygon_ghosts(positions, volumes, vertices, closed, support_radius, on_wire):
    """Image-method ghosts of a polygon wire through ``vertices`` (K, 3), m (see
    ``lamella.boundary.mirror_ghosts``): count, then fill. An open polyline has no closing edge
    and no corner ghosts at its two ends.

    Args: positions (N, 3), m; volumes (N,), m^3; closed: bool; support_radius: r_c, m;
    on_wire: distance below which a particle is on the wire, m.

    Returns: ghost positions (G, 3), m, ghost volumes (G,), m^3, mirrored particles (G,) int64.
    """
    n = positions.shape[0]
    count = vertices.shape[0]
    edges = count if closed else count - 1
    total = 0
    x = np.empty((0, 3))
    v = np.empty(0)
    src = np.empty(0, dtype=np.int64)
    for fill in (False, True):
        if fill:
            x = np.empty((total, 3))
            v = np.empty(total)
            src = np.empty(total, dtype=np.int64)
            total = 0
        for i in range(n):
            for k in range(count):
                t = d = fx = fy = fz = 0.0
                if k < edges:
                    t, d, fx, fy, fz = _edge_foot(positions, i, vertices, k, (k + 1) % count)
                if k < edges and 0.0 <= t <= 1.0 and on_wire < d < support_radius:
                    if fill:
                        x[total, 0] = 2.0 * fx - positions[i, 0]
                        x[total, 1] = 2.0 * fy - positions[i, 1]
                        x[total, 2] = 2.0 * fz - positions[i, 2]
                        v[total] = volumes[i]
                        src[total] = i
                    total += 1
                if d <= on_wire or (not closed and k == 0):
                    continue
                _, d_before, _, _, _ = _edge_foot(positions, i, vertices, (k - 1) % count, k)
                cx = positions[i, 0] - vertices[k, 0]
                cy = positions[i, 1] - vertices[k, 1]
                cz = positions[i, 2] - vertices[k, 2]
                if d_before > on_wire and cx * cx + cy * cy + cz * cz < support_radius**2:
                    if fill:
                        x[total, 0] = vertices[k, 0] - cx
                        x[total, 1] = vertices[k, 1] - cy
                        x[total, 2] = vertices[k, 2] - cz
                        v[total] = volumes[i]
                        src[total] = i
                    total += 1
    return x, v, src
