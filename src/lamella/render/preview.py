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

import functools
import math
from dataclasses import dataclass

import numpy as np

from lamella.backends.numba.preview import raster_layer, raster_spheres, raster_splats
from lamella.render.interference import (
    film_reflectance_rgb,
    linear_to_srgb,
    srgb_to_linear,
    thickness_rows,
    thickness_table,
)

__all__ = ["DEFAULT_FILM_EXPOSURE", "DROPLET_COLOR", "Camera", "colorize", "render_film",
           "render_splats", "studio", "studio_radiance"]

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


# --- the soap-film look: layered, transparent, lit by a studio ----------------------------------

FILM_SPLAT_SCALE = 1.2  # wider than SPLAT_SCALE: overlapping splats blend into a smooth normal
DEFAULT_FILM_EXPOSURE = 1.0
"""Default exposure of ``render_film`` (dimensionless factor on the linear radiance before tone
mapping): 1 shows the studio's reflections at the film's physical reflectance."""

# the studio, in the camera's frame (right, up, forward): (direction, angular radius in rad,
# radiance) of each light; everything in linear sRGB radiance, white = 1
_SOFT_BOX = ((-0.3, 0.35, -1.0), 0.95, 0.6)  # large, behind the camera, upper left
_KEY = ((0.55, 0.75, -1.0), 0.10, 12.0)  # small and bright: the highlight
_RIM = ((-0.9, 0.4, 0.6), 0.12, 6.0)  # behind the film, left: a glint at grazing angles
_ROOM = 0.012  # the dark room's walls
_OVERHEAD = (1.25, 0.3)  # an overhead soft light about the camera's up direction: (angular
# radius in rad, radiance); what a film facing up or seen from above mirrors
_BACK_GLOW = ((0.35, 0.25, 1.0), 0.03, 0.5)  # a glow on the wall behind the film: (direction,
# radiance, angular width in rad)
_LAYERS = 2  # film layers composited per pixel (a bubble's front and back)
_LUT_ANGLES = np.linspace(0.0, math.radians(89.5), 32)  # view angles of the reflectance table


def _disk_light(directions, centre, radius, radiance):
    """A round light of ``radiance`` and angular ``radius`` (rad) about the unit ``centre``,
    with a soft rim: full to 0.875 radius, nothing beyond 1.125 radius, linear in the angle
    between."""
    angle = np.arccos(np.clip(directions @ np.asarray(centre, dtype=np.float64), -1.0, 1.0))
    return radiance * np.clip((radius - angle) / (0.25 * radius) + 0.5, 0.0, 1.0)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def studio(camera: Camera) -> dict:
    """The preview's studio for ``camera``, in world directions (unit vectors): ``room`` (the
    walls' radiance), ``glow`` (direction, radiance, angular width in rad: a Gaussian glow on
    the wall behind the subject) and ``lights`` ((direction, angular radius in rad, radiance)
    of each round light: overhead about the camera's ``up``, the soft box, the key light and
    the rim light, placed in the camera's frame). Linear sRGB radiance, white = 1. The Cycles
    route builds the same studio (``environment="lights"``)."""
    _, right, up, forward = camera.basis()

    def world(local):
        return _unit(local[0] * right + local[1] * up + local[2] * forward)

    glow, level, width = _BACK_GLOW
    lights = [(_unit(camera.up), *_OVERHEAD)]
    lights += [(world(centre), radius, radiance) for centre, radius, radiance in
               (_SOFT_BOX, _KEY, _RIM)]
    return {"room": _ROOM, "glow": (world(glow), level, width), "lights": lights}


def studio_radiance(directions: np.ndarray, camera: Camera, lights: bool = True) -> np.ndarray:
    """Linear sRGB radiance (P, 3) seen along unit ``directions`` (P, 3) (world frame) in the
    preview's studio (``studio``), which is fixed to the camera: a dark room with a glow on the
    wall behind the subject, a soft overhead light about the camera's ``up`` (what a film seen
    from above mirrors), a large soft box behind the camera (what the film reflects where it
    faces the camera), a small bright key light (the highlight) and a rim light behind the
    subject (glints near the silhouette). ``lights=False``: the room alone, as the camera sees
    it directly (the lights show only in reflections, like lights hidden from the camera in a
    renderer)."""
    setting = studio(camera)
    glow, level, width = setting["glow"]
    value = setting["room"] + level * np.exp(
        -0.5 * (np.arccos(np.clip(directions @ glow, -1.0, 1.0)) / width) ** 2)
    if lights:
        for centre, radius, radiance in setting["lights"]:
            value = value + _disk_light(directions, centre, radius, radiance)
    return np.repeat(value[:, None], 3, axis=1)


@functools.cache
def _reflectance_table() -> np.ndarray:
    """(S + 1, A, 3): ``film_reflectance_rgb`` at the ``_LUT_ANGLES`` in a
    ``interference.thickness_table`` (2 nm steps to its coherent limit, then the incoherent
    reflectance of a thick film: white, its Fresnel sum)."""
    return thickness_table(lambda h: np.stack([film_reflectance_rgb(h, a) for a in _LUT_ANGLES],
                                              axis=1))


def _reflectance(thickness: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Linear sRGB reflectance (P, 3), bilinear in ``_reflectance_table`` (films thicker than
    the coherent limit take its incoherent row)."""
    table = _reflectance_table()
    i, fx, thick = thickness_rows(table, thickness)
    y = np.clip(angles / _LUT_ANGLES[-1] * (len(_LUT_ANGLES) - 1), 0, len(_LUT_ANGLES) - 1.000001)
    j = y.astype(int)
    fx, fy = fx[:, None], (y - j)[:, None]
    out = ((1 - fx) * (1 - fy) * table[i, j] + fx * (1 - fy) * table[i + 1, j]
           + (1 - fx) * fy * table[i, j + 1] + fx * fy * table[i + 1, j + 1])
    if thick.any():
        jt, ft = j[thick], fy[thick]
        out[thick] = (1 - ft) * table[-1, jt] + ft * table[-1, jt + 1]
    return out


def _encode(linear: np.ndarray, exposure: float) -> np.ndarray:
    """Tone map 1 - exp(-exposure x) (linear for dim light, no clipping of highlights' hue to
    white until it saturates) and the sRGB transfer function; in [0, 1]."""
    return linear_to_srgb(-np.expm1(-exposure * np.maximum(linear, 0.0)))


def render_film(positions: np.ndarray, normals: np.ndarray, areas: np.ndarray,
                thickness: np.ndarray, camera: Camera, width: int = 960, height: int = 540,
                exposure: float = DEFAULT_FILM_EXPOSURE, splat_scale: float = FILM_SPLAT_SCALE,
                droplets: tuple[np.ndarray, np.ndarray] | None = None, supersample: int = 2,
                ) -> tuple[np.ndarray, int]:
    """The film as a soap film: an sRGB image (height, width, 3) in [0, 1] and the number of
    pixels the film covers (0: the camera sees nothing).

    Each pixel composites up to two film layers front to back (a bubble's near and far side),
    each a continuous surface blended from the splats within two splat radii of its nearest hit
    (weights (1 - q)^2; the thickness and the normal are blended, then shaded per pixel): the
    colour is R_1 L(r_1) + (1 - R_1) (R_2 L(r_2) + (1 - R_2) L_behind), with R_k the film's
    reflectance in linear sRGB at its thickness and view angle (``film_reflectance_rgb``, Airy
    with Fresnel: 0 for a black film, about 8 % at normal incidence, towards 1 at grazing),
    L(r_k) the studio's radiance along the mirror direction (``studio_radiance``) and
    L_behind what lies behind (a droplet, or the studio's room: its lights show only in
    reflections). Droplets are water-coloured shaded
    spheres, seen through the film. Rendered at ``supersample`` times the size and averaged down
    in linear light (anti-aliasing), then ``exposure`` and ``_encode``'s tone map.

    Args: positions (N, 3) m; normals (N, 3); areas (N,) m^2; thickness (N,) m; camera; width,
    height in pixels; exposure > 0; droplets: None or (centres (M, 3) m, radii (M,) m).
    """
    if width < 1 or height < 1:
        raise ValueError(f"size: {width}x{height}; allowed: at least 1x1 pixels")
    if not (exposure > 0.0 and math.isfinite(exposure)):
        raise ValueError(f"exposure: {exposure!r}; allowed: a finite value > 0")
    if supersample < 1:
        raise ValueError(f"supersample: {supersample!r}; allowed: >= 1")
    big_w, big_h = width * supersample, height * supersample
    eye, right, up, forward = camera.basis()
    focal = 0.5 * big_h / math.tan(math.radians(camera.fov_deg) / 2)
    x = np.ascontiguousarray(positions, dtype=np.float64)
    n = np.ascontiguousarray(normals, dtype=np.float64)
    radii = splat_scale * np.sqrt(np.asarray(areas, dtype=np.float64))
    values = np.ascontiguousarray(np.asarray(thickness, dtype=np.float64).reshape(-1, 1))
    # each pixel's ray, world frame
    px = (np.arange(big_w) + 0.5 - 0.5 * big_w) / focal
    py = -(np.arange(big_h) + 0.5 - 0.5 * big_h) / focal
    rays = forward + px[None, :, None] * right + py[:, None, None] * up
    rays = (rays / np.linalg.norm(rays, axis=2)[:, :, None]).reshape(-1, 3)
    behind = studio_radiance(rays, camera, lights=False)
    front = np.full((big_h, big_w), -np.inf)
    layers = []
    for _ in range(_LAYERS):
        depth = np.full((big_h, big_w), np.inf)
        accum = np.zeros((big_h, big_w, 5))
        for mode in (0, 1):
            raster_layer(x, n, radii, values, eye, right, up, forward, focal, big_w, big_h,
                         front, depth, accum, mode)
        layers.append((depth.reshape(-1), accum.reshape(-1, 5)))  # depth: along forward, m
        front = depth
    covered = layers[0][1][:, 0] > 0.0
    hits = int(np.count_nonzero(covered.reshape(big_h, big_w)[::supersample, ::supersample]))
    drop_depth = np.full(big_h * big_w, np.inf)
    if droplets is not None and len(droplets[0]):
        centres, drop_radii = droplets
        drop_image = np.zeros((big_h, big_w, 3))
        drop_z = np.full((big_h, big_w), np.inf)
        drop_hits = np.zeros(1, dtype=np.int64)
        raster_spheres(np.ascontiguousarray(centres, dtype=np.float64).reshape(-1, 3),
                       np.ascontiguousarray(drop_radii, dtype=np.float64).reshape(-1),
                       np.array(DROPLET_COLOR), np.array(_DROPLET_LIGHT), eye, right, up,
                       forward, focal, MIN_DROPLET_PIXELS * supersample, big_w, big_h,
                       drop_image, drop_z, drop_hits)
        hits += int(drop_hits[0]) // (supersample * supersample)
        drop_depth = drop_z.reshape(-1)
        seen = np.isfinite(drop_depth)
        behind[seen] = srgb_to_linear(drop_image.reshape(-1, 3)[seen])
    colour = behind
    for depth, accum in reversed(layers):
        on = (accum[:, 0] > 0.0) & (depth < drop_depth)
        if not on.any():
            continue
        weight = accum[on, 0]
        normal = accum[on, 1:4]
        normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
        h = accum[on, 4] / weight
        ray = rays[on]
        cosine = np.clip(-np.einsum("ij,ij->i", ray, normal), 0.0, 1.0)
        mirror = ray + 2.0 * cosine[:, None] * normal
        reflect = _reflectance(h, np.arccos(cosine))
        colour[on] = reflect * studio_radiance(mirror, camera) + (1.0 - reflect) * colour[on]
    colour = colour.reshape(height, supersample, width, supersample, 3).mean(axis=(1, 3))
    return np.clip(_encode(colour, exposure), 0.0, 1.0), hits
