"""Headless previews: oriented splats ray-cast in software (no display, no GPU), coloured by the
film's interference colour at each splat's view angle, or by any attribute with a colour bar.

Each particle is a disk of radius ``splat_scale * sqrt(A_i)`` (m) in its tangent plane; every
pixel of its screen bounding box casts its camera ray against the disk's plane and keeps the
nearest hit (a z-buffer). The interference colour is the light a soap film reflects: the film
shows its colours against a dark background, as in a photograph.

Droplets (optional) are drawn after the splats as shaded spheres of a neutral water-like
light blue-grey (``DROPLET_COLOR``; Lambert plus a highlight, light from the camera's upper
left), depth-tested against the splats: each is a screen-space sphere impostor of its
projected radius, at least ``MIN_DROPLET_PIXELS`` wide so that the smallest drops (tens of um,
far below a pixel) stay visible.

Units: positions and radii in m, areas in m^2, angles in rad (the field of view in degrees),
image sizes in pixels, colours sRGB in [0, 1]. The Numba ray-casting kernels live in
``lamella.backends.numba.preview``; this module builds the camera, colours and buffers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lamella.backends.numba.preview import raster_spheres, raster_splats

__all__ = ["DROPLET_COLOR", "Camera", "colorize", "render_splats"]

SPLAT_SCALE = 0.8  # splat radius per sqrt(particle area): covers a jittered lattice
BACKGROUND = (0.02, 0.025, 0.035)  # linear-ish dark blue-grey
AMBIENT = 0.04  # added to every splat so that a black (very thin) film is still seen
DROPLET_COLOR = (0.62, 0.72, 0.80)  # sRGB, a neutral water-like light blue-grey
MIN_DROPLET_PIXELS = 2.0  # smallest drawn droplet diameter, pixels
_DROPLET_LIGHT = (-0.40, 0.55, 0.73)  # camera frame (right, up, towards the camera), unit
VIRIDIS = np.array([  # matplotlib's viridis at 9 stops (CC0), for colouring by an attribute
    [0.267, 0.005, 0.329], [0.279, 0.175, 0.483], [0.230, 0.322, 0.546],
    [0.173, 0.449, 0.558], [0.128, 0.567, 0.551], [0.157, 0.684, 0.502],
    [0.369, 0.789, 0.383], [0.678, 0.864, 0.190], [0.993, 0.906, 0.144]])


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: ``position`` and ``target`` in m, ``up`` a direction, ``fov_deg`` the
    vertical field of view in degrees."""

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov_deg: float = 35.0

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Eye (m) and the right, up and forward unit vectors."""
        eye = np.asarray(self.position, dtype=np.float64)
        forward = np.asarray(self.target, dtype=np.float64) - eye
        if np.linalg.norm(forward) == 0.0:
            raise ValueError("camera: position and target coincide; allowed: distinct points")
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.asarray(self.up, dtype=np.float64))
        if np.linalg.norm(right) < 1e-9:  # looking along up: pick another up
            right = np.cross(forward, [0.0, 1.0, 0.0])
        right /= np.linalg.norm(right)
        return eye, right, np.cross(right, forward), forward

    @classmethod
    def fit(cls, positions: np.ndarray, direction=(1.0, -1.6, 0.9), fov_deg: float = 35.0,
            margin: float = 1.15) -> Camera:
        """A camera looking along -``direction`` at the points' bounding sphere, from where the
        sphere just fits the view (times ``margin``)."""
        lo, hi = positions.min(axis=0), positions.max(axis=0)
        centre = 0.5 * (lo + hi)
        radius = max(float(np.linalg.norm(positions - centre, axis=1).max()), 1e-9)
        d = np.asarray(direction, dtype=np.float64)
        d /= np.linalg.norm(d)
        distance = margin * radius / math.sin(math.radians(fov_deg) / 2)
        return cls(tuple(centre + distance * d), tuple(centre), (0.0, 0.0, 1.0), fov_deg)

    def orbit(self, angle_rad: float) -> Camera:
        """The camera turned about the vertical axis through its target (a turntable)."""
        eye = np.asarray(self.position) - np.asarray(self.target)
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        turned = np.array([c * eye[0] - s * eye[1], s * eye[0] + c * eye[1], eye[2]])
        return Camera(tuple(np.asarray(self.target) + turned), self.target, self.up,
                      self.fov_deg)


def view_angles(positions: np.ndarray, normals: np.ndarray, camera: Camera) -> np.ndarray:
    """The angle between each splat's normal and its line of sight, rad, in [0, pi/2]."""
    eye = np.asarray(camera.position, dtype=np.float64)
    sight = positions - eye
    sight /= np.maximum(np.linalg.norm(sight, axis=1), 1e-300)[:, None]
    return np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", sight, normals)), 0.0, 1.0))


def colorize(values: np.ndarray, lo: float | None = None, hi: float | None = None
             ) -> tuple[np.ndarray, float, float]:
    """Viridis colours (N, 3) in [0, 1] of ``values`` between ``lo`` and ``hi`` (default: the
    values' range); returns the colours and the range used."""
    values = np.asarray(values, dtype=np.float64)
    lo = float(np.min(values)) if lo is None else lo
    hi = float(np.max(values)) if hi is None else hi
    span = hi - lo if hi > lo else 1.0
    x = np.clip((values - lo) / span, 0.0, 1.0) * (len(VIRIDIS) - 1)
    k = np.minimum(x.astype(int), len(VIRIDIS) - 2)
    f = (x - k)[:, None]
    return (1 - f) * VIRIDIS[k] + f * VIRIDIS[k + 1], lo, hi


def render_splats(positions: np.ndarray, normals: np.ndarray, areas: np.ndarray,
                  colors: np.ndarray, camera: Camera, width: int = 960, height: int = 540,
                  splat_scale: float = SPLAT_SCALE, droplets: tuple[np.ndarray, np.ndarray]
                  | None = None) -> tuple[np.ndarray, int]:
    """An sRGB image (height, width, 3) in [0, 1] of the splats (and droplets), and the number
    of pixels they cover (0: the camera sees nothing).

    Args:
        positions (N, 3), m; normals (N, 3); areas (N,), m^2 (splat radius splat_scale
        sqrt(A)); colors (N, 3) sRGB in [0, 1]; camera; width, height in pixels; droplets:
        None, or (centres (M, 3) in m, radii (M,) in m) of spheres drawn in ``DROPLET_COLOR``,
        at least ``MIN_DROPLET_PIXELS`` wide, hidden where a splat is nearer.
    """
    if width < 1 or height < 1:
        raise ValueError(f"size: {width}x{height}; allowed: at least 1x1 pixels")
    eye, right, up, forward = camera.basis()
    focal = 0.5 * height / math.tan(math.radians(camera.fov_deg) / 2)
    image = np.empty((height, width, 3))
    image[:] = BACKGROUND
    depth = np.full((height, width), np.inf)
    hits = np.zeros(1, dtype=np.int64)
    radii = splat_scale * np.sqrt(np.asarray(areas, dtype=np.float64))
    raster_splats(np.ascontiguousarray(positions, dtype=np.float64),
                  np.ascontiguousarray(normals, dtype=np.float64), radii,
                  np.ascontiguousarray(colors, dtype=np.float64), eye, right, up, forward, focal,
                  width, height, image, depth, hits)
    if droplets is not None and len(droplets[0]):
        centres, drop_radii = droplets
        raster_spheres(np.ascontiguousarray(centres, dtype=np.float64).reshape(-1, 3),
                       np.ascontiguousarray(drop_radii, dtype=np.float64).reshape(-1),
                       np.array(DROPLET_COLOR), np.array(_DROPLET_LIGHT), eye, right, up,
                       forward, focal, MIN_DROPLET_PIXELS, width, height, image, depth, hits)
    return np.clip(image, 0.0, 1.0), int(hits[0])
