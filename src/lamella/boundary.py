"""Wire frames (rims) that hold open films, and the mirror ghosts that compensate the thickness
sum for the kernel support a rim cuts off.

Rim particles (``ParticleFlag.RIM``) sit on the wire and carry a full particle volume (the liquid of
the meniscus). Every other particle j closer than the support radius to a rim gets a ghost: its
point reflection through the nearest rim point p, x_g = 2 p - x_j, with the volume scaled by the
ratio of the area elements on both sides of the rim, (1 + k_g d) / (1 - k_g d), where d = |p - x_j|
and k_g is the rim's geodesic curvature seen from the film (1/R for a disk on a ring of radius R,
0 for a hemisphere or catenoid meeting its ring at right angles, 0 on a straight edge). Ghosts only
enter the thickness sum; they carry no state.

Polygon rims mirror across every edge whose line passes within the support radius (the image
method), and point-reflect through each vertex: exact on a lattice for convex polygons with right
angles (squares, rectangles), approximate at other corners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lamella._validate import as_array, positive, require_finite

__all__ = ["CircleRim", "PolygonRim", "Rim", "mirror_ghosts"]

_MIN_AREA_RATIO_DENOMINATOR = 0.1  # keeps (1 + k d)/(1 - k d) finite for tight rims


@dataclass(frozen=True, eq=False)
class CircleRim:
    """A circular wire of radius ``radius`` (m) around ``center`` (m), in the plane normal to
    ``axis``."""

    center: np.ndarray
    radius: float
    axis: np.ndarray

    def __post_init__(self) -> None:
        center = as_array("center", np.reshape(self.center, (1, 3)), ndim=2, width=3)[0]
        axis = as_array("axis", np.reshape(self.axis, (1, 3)), ndim=2, width=3)[0]
        require_finite("center", center)
        require_finite("axis", axis)
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise ValueError("axis: zero vector; allowed: a non-zero direction")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "axis", axis / norm)
        object.__setattr__(self, "radius", positive("radius", self.radius, "m"))

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nearest rim points (N, 3) and the rim's curvature vectors there (N, 3), 1/m."""
        q = points - self.center
        in_plane = q - np.outer(q @ self.axis, self.axis)
        length = np.linalg.norm(in_plane, axis=1)
        fallback = np.cross(self.axis, [1.0, 0.0, 0.0])
        if np.linalg.norm(fallback) < 0.5:
            fallback = np.cross(self.axis, [0.0, 1.0, 0.0])
        fallback /= np.linalg.norm(fallback)
        radial = np.where(
            length[:, None] > 1e-12 * self.radius,
            in_plane / np.maximum(length, 1e-300)[:, None],
            fallback,
        )
        nearest = self.center + self.radius * radial
        return nearest, -radial / self.radius


@dataclass(frozen=True, eq=False)
class PolygonRim:
    """A closed polygonal wire through ``vertices`` (K, 3), m (the last vertex joins the first)."""

    vertices: np.ndarray

    def __post_init__(self) -> None:
        vertices = as_array("vertices", self.vertices, ndim=2, width=3)
        require_finite("vertices", vertices)
        if vertices.shape[0] < 3:
            raise ValueError(f"vertices: {vertices.shape[0]} given; allowed: >= 3")
        edges = np.roll(vertices, -1, axis=0) - vertices
        if np.linalg.norm(edges, axis=1).min() == 0.0:
            raise ValueError("vertices: two consecutive vertices coincide; allowed: distinct")
        object.__setattr__(self, "vertices", vertices)


Rim = CircleRim | PolygonRim


def mirror_ghosts(
    positions: np.ndarray,
    volumes: np.ndarray,
    mirrored: np.ndarray,
    rims: tuple[Rim, ...],
    support_radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Mirror ghosts of the particles near the rims.

    Args:
        positions: (N, 3) particle positions, m.
        volumes: (N,) particle volumes, m^3.
        mirrored: (N,) bool, the particles that may be mirrored (not on a wire).
        rims: the wire frames.
        support_radius: kernel support radius r_c, m; particles farther from a rim are not mirrored.

    Returns:
        ghost positions (G, 3), m, and ghost volumes (G,), m^3.
    """
    ghost_x: list[np.ndarray] = []
    ghost_v: list[np.ndarray] = []
    for rim in rims:
        if isinstance(rim, CircleRim):
            nearest, curvature = rim.nearest(positions)
            offset = nearest - positions
            distance = np.linalg.norm(offset, axis=1)
            near = mirrored & (distance < support_radius) & (distance > 0.0)
            direction = offset[near] / distance[near, None]
            geodesic = -np.einsum("ij,ij->i", curvature[near], direction)
            kd = geodesic * distance[near]
            ratio = (1.0 + kd) / np.maximum(1.0 - kd, _MIN_AREA_RATIO_DENOMINATOR)
            ghost_x.append(2.0 * nearest[near] - positions[near])
            ghost_v.append(volumes[near] * ratio)
        else:
            vertices = rim.vertices
            for k in range(vertices.shape[0]):
                a = vertices[k]
                b = vertices[(k + 1) % vertices.shape[0]]
                edge = b - a
                t = ((positions - a) @ edge) / (edge @ edge)
                foot = a + np.outer(t, edge)
                distance = np.linalg.norm(foot - positions, axis=1)
                near = (
                    mirrored & (t >= 0.0) & (t <= 1.0) & (distance < support_radius)
                    & (distance > 0.0)
                )
                ghost_x.append(2.0 * foot[near] - positions[near])
                ghost_v.append(volumes[near])
                distance = np.linalg.norm(positions - a, axis=1)
                near = mirrored & (distance < support_radius) & (distance > 0.0)
                ghost_x.append(2.0 * a - positions[near])
                ghost_v.append(volumes[near])
    if not ghost_x:
        return np.zeros((0, 3)), np.zeros(0)
    return np.concatenate(ghost_x), np.concatenate(ghost_v)
