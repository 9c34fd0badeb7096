"""Wire frames (rims) that hold open films, and the mirror ghosts that compensate the thickness
sum for the kernel support a rim cuts off.

Rim particles (``ParticleFlag.RIM``) sit on the wire and carry a full particle volume (the liquid
of the meniscus). Every particle j off the wire and closer than the support radius to a rim gets a
ghost: its point reflection through the nearest rim point p, x_g = 2 p - x_j, with the volume
scaled by the ratio of the area elements on both sides of the rim, (1 + k_g d) / (1 - k_g d),
where d = |p - x_j| and k_g is the rim's geodesic curvature seen from the film (1/R for a disk on a
ring of radius R, 0 for a hemisphere or catenoid meeting its ring at right angles, 0 on a straight
edge). Ghosts only enter the thickness sum; they carry no state.

Polygon rims mirror across every edge whose line passes within the support radius (the image
method), and point-reflect through each vertex: exact on a lattice for convex polygons with right
angles (squares, rectangles), approximate at other corners.

Units: positions and distances in m, volumes in m^3, velocities in m/s, curvature in 1/m. The
Numba kernel of the polygon ghosts lives in ``lamella.backends.numba.boundary``; the rest is
NumPy.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from lamella._validate import as_array, positive, require_finite
from lamella.backends.numba.boundary import polygon_ghosts

__all__ = ["BoxObstacle", "CircleRim", "Fixed", "Obstacle", "PlaneObstacle", "PolygonRim", "Rim",
           "Rotation", "ScriptedPath", "SphereObstacle", "Translation", "mirror_ghosts"]

_MIN_AREA_RATIO_DENOMINATOR = 0.1  # keeps (1 + k d)/(1 - k d) finite for tight rims
ON_WIRE = 1e-6  # closer to a wire than this many support radii: on the wire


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
    """A polygonal wire through ``vertices`` (K, 3), m: closed (the last vertex joins the
    first) or an open polyline."""

    vertices: np.ndarray
    closed: bool = True

    def __post_init__(self) -> None:
        vertices = as_array("vertices", self.vertices, ndim=2, width=3)
        require_finite("vertices", vertices)
        least = 3 if self.closed else 2
        if vertices.shape[0] < least:
            raise ValueError(f"vertices: {vertices.shape[0]} given; allowed: >= {least}")
        edges = (np.roll(vertices, -1, axis=0) if self.closed else vertices[1:]) - vertices[
            : None if self.closed else -1]
        if np.linalg.norm(edges, axis=1).min() == 0.0:
            raise ValueError("vertices: two consecutive vertices coincide; allowed: distinct")
        object.__setattr__(self, "vertices", vertices)


Rim = CircleRim | PolygonRim


def mirror_ghosts(
    positions: np.ndarray,
    volumes: np.ndarray,
    rims: tuple[Rim, ...],
    support_radius: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mirror ghosts of the particles near the rims.

    A particle on a wire (closer than ``ON_WIRE`` support radii) is its own mirror image and gets
    no ghost from that wire; a particle on one edge of a polygon is still mirrored across the
    other edges.

    Args:
        positions: (N, 3) particle positions, m.
        volumes: (N,) particle volumes, m^3.
        rims: the wire frames.
        support_radius: kernel support radius r_c, m; particles farther from a rim are not mirrored.

    Returns:
        ghost positions (G, 3), m, ghost volumes (G,), m^3, and the particle each ghost mirrors
        (G,) int64.
    """
    on_wire = ON_WIRE * support_radius
    ghost_x: list[np.ndarray] = []
    ghost_v: list[np.ndarray] = []
    source: list[np.ndarray] = []

    def add(near: np.ndarray, centres: np.ndarray, scale: np.ndarray | float = 1.0) -> None:
        ghost_x.append(2.0 * centres[near] - positions[near])
        ghost_v.append(volumes[near] * scale)
        source.append(np.flatnonzero(near))

    for rim in rims:
        if isinstance(rim, CircleRim):
            nearest, curvature = rim.nearest(positions)
            offset = nearest - positions
            distance = np.linalg.norm(offset, axis=1)
            near = (distance < support_radius) & (distance > on_wire)
            direction = offset[near] / distance[near, None]
            geodesic = -np.einsum("ij,ij->i", curvature[near], direction)
            kd = geodesic * distance[near]
            add(near, nearest, (1.0 + kd) / np.maximum(1.0 - kd, _MIN_AREA_RATIO_DENOMINATOR))
            continue
        x, v, src = polygon_ghosts(positions, volumes, rim.vertices, rim.closed, support_radius,
                                   on_wire)
        ghost_x.append(x)
        ghost_v.append(v)
        source.append(src)
    if not ghost_x:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64)
    return np.concatenate(ghost_x), np.concatenate(ghost_v), np.concatenate(source)


# --- kinematic motion of wires -----------------------------------------------------------------
#
# A motion maps a wire particle's rest position x0 (at t = 0) to its position x(t) and velocity
# v(t). The particles flagged RIM follow it exactly; their velocities are prescribed, not
# integrated, so a moving wire drags the film through the forces its neighbours feel. Motions
# and obstacles check their arguments on construction (ValueError ``name: value; allowed: ...``)
# and keep vectors as tuples of three floats.


def _vector(name: str, value: object, unit: str, nonzero: bool = False
            ) -> tuple[float, float, float]:
    """``value`` as three finite floats (not all zero if ``nonzero``), else ValueError."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.full(1, math.nan)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: {value!r}; allowed: three finite numbers, {unit}")
    if nonzero and not np.any(array):
        raise ValueError(f"{name}: {value!r}; allowed: a non-zero vector")
    return float(array[0]), float(array[1]), float(array[2])


def _finite(name: str, value: object, unit: str) -> float:
    """``value`` as a finite float (a real number, not a bool), else ValueError."""
    if not (isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
            and math.isfinite(value)):
        raise ValueError(f"{name}: {value!r}; allowed: a finite number, {unit}")
    return float(value)


@dataclass(frozen=True)
class Fixed:
    """A wire at rest."""

    def at(self, rest: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m) and velocities (m/s) at ``time`` (s) of points at ``rest`` (N, 3)."""
        return rest.copy(), np.zeros_like(rest)


@dataclass(frozen=True, eq=False)
class Translation:
    """A wire moving with constant ``velocity`` (3,), m/s."""

    velocity: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity", _vector("velocity", self.velocity, "m/s"))

    def at(self, rest: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        velocity = np.asarray(self.velocity, dtype=np.float64)
        return rest + time * velocity, np.broadcast_to(velocity, rest.shape).copy()


@dataclass(frozen=True, eq=False)
class Rotation:
    """A wire rotating about the axis through ``center`` (m) along ``axis`` at
    ``angular_velocity`` (rad/s, right-handed)."""

    center: tuple[float, float, float]
    axis: tuple[float, float, float]
    angular_velocity: float

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "center", _vector("center", self.center, "m"))
        set_(self, "axis", _vector("axis", self.axis, "a direction", nonzero=True))
        set_(self, "angular_velocity", _finite("angular_velocity", self.angular_velocity,
                                               "rad/s"))

    def at(self, rest: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        axis = np.asarray(self.axis, dtype=np.float64)
        axis = axis / np.linalg.norm(axis)
        centre = np.asarray(self.center, dtype=np.float64)
        angle = self.angular_velocity * time
        r = rest - centre
        along = np.outer(r @ axis, axis)
        perp = r - along
        cross = np.cross(axis, perp)
        position = centre + along + np.cos(angle) * perp + np.sin(angle) * cross
        omega = self.angular_velocity * axis
        return position, np.cross(omega, position - centre)


@dataclass(frozen=True, eq=False)
class ScriptedPath:
    """A wire translated along ``displacement(t) -> (3,)`` m (with ``displacement(0) = 0``);
    the velocity is its central difference over ``step`` s."""

    displacement: object  # Callable[[float], ArrayLike]
    step: float = 1e-6

    def __post_init__(self) -> None:
        if not callable(self.displacement):
            raise ValueError(f"displacement: {self.displacement!r}; allowed: a function of the "
                             "time (s) returning three finite numbers, m")
        object.__setattr__(self, "step", positive("step", self.step, "s"))
        try:
            start = np.asarray(self.displacement(0.0), dtype=np.float64)  # type: ignore
        except Exception as exc:  # the user's function: say which argument failed, and how
            raise ValueError(f"displacement: calling it with t = 0.0 s failed "
                             f"({type(exc).__name__}: {exc}); allowed: a function of the time "
                             "(s) returning three finite numbers, m") from None
        if start.shape != (3,) or np.any(start != 0.0):
            raise ValueError(f"displacement(0.0): {start.tolist()!r}; allowed: (0, 0, 0) m: the "
                             "wire starts at its rest position")
        self.at(np.zeros((1, 3)), 0.0)  # and its values just after t = 0 are usable

    def at(self, rest: np.ndarray, time: float) -> tuple[np.ndarray, np.ndarray]:
        move = self.displacement  # type: ignore[assignment]
        d = np.asarray(move(time), dtype=np.float64)  # type: ignore[operator]
        ahead = np.asarray(move(time + self.step), dtype=np.float64)  # type: ignore[operator]
        behind = np.asarray(move(max(time - self.step, 0.0)), dtype=np.float64)  # type: ignore
        span = self.step + min(self.step, time)
        if d.shape != (3,) or not np.all(np.isfinite(d)):
            raise ValueError(f"displacement({time}): {d!r}; allowed: three finite numbers, m")
        return rest + d, np.broadcast_to((ahead - behind) / span, rest.shape).copy()


# --- analytic obstacles ------------------------------------------------------------------------
#
# Contact: a particle closer than ``margin`` to an obstacle (or inside it) loses the part of its
# velocity that points into the obstacle, and one that is inside is given the normal speed that
# carries it back to the margin within the step. Tangential velocity is kept (free slip).


def _contact(distance: np.ndarray, normal: np.ndarray, velocities: np.ndarray, dt: float,
             margin: float) -> int:
    near = distance < margin
    if not near.any():
        return 0
    vn = np.einsum("ij,ij->i", velocities[near], normal[near])
    wanted = np.where(distance[near] < 0.0, (margin - distance[near]) / dt, 0.0)
    velocities[near] += np.maximum(wanted - vn, 0.0)[:, None] * normal[near]
    return int(near.sum())


@dataclass(frozen=True, eq=False)
class PlaneObstacle:
    """The half-space behind the plane through ``point`` (m) with outward ``normal``."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _vector("point", self.point, "m"))
        object.__setattr__(self, "normal", _vector("normal", self.normal, "a direction",
                                                   nonzero=True))

    def distance(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (m, negative inside) and outward unit normal of each position."""
        n = np.asarray(self.normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        return (positions - np.asarray(self.point, dtype=np.float64)) @ n, np.tile(n, (len(
            positions), 1))

    def project(self, positions, velocities, dt, margin) -> int:
        """Apply the contact rule to ``velocities`` in place; returns the number of contacts."""
        return _contact(*self.distance(positions), velocities, dt, margin)


@dataclass(frozen=True, eq=False)
class SphereObstacle:
    """A solid ball of ``radius`` (m) at ``center`` (m)."""

    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector("center", self.center, "m"))
        object.__setattr__(self, "radius", positive("radius", self.radius, "m"))

    def distance(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r = positions - np.asarray(self.center, dtype=np.float64)
        length = np.maximum(np.linalg.norm(r, axis=1), 1e-300)
        return length - self.radius, r / length[:, None]

    def project(self, positions, velocities, dt, margin) -> int:
        return _contact(*self.distance(positions), velocities, dt, margin)


@dataclass(frozen=True, eq=False)
class BoxObstacle:
    """A solid axis-aligned box from ``lower`` to ``upper`` corners, m."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self) -> None:
        lower, upper = _vector("lower", self.lower, "m"), _vector("upper", self.upper, "m")
        axes = [axis for axis, lo, hi in zip("xyz", lower, upper, strict=True) if not lo < hi]
        if axes:
            raise ValueError(f"upper: {self.upper!r} is not above lower {self.lower!r} in "
                             f"{', '.join(axes)}; allowed: upper > lower in every component, m")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    def distance(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo = np.asarray(self.lower, dtype=np.float64)
        hi = np.asarray(self.upper, dtype=np.float64)
        centre, half = (lo + hi) / 2, (hi - lo) / 2
        q = np.abs(positions - centre) - half
        sign = np.sign(positions - centre)
        outside = np.maximum(q, 0.0)
        out_len = np.linalg.norm(outside, axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        distance = out_len + inside
        normal = np.where(out_len[:, None] > 0, outside * sign / np.maximum(out_len, 1e-300)[
            :, None], 0.0)
        face = np.argmax(q, axis=1)
        flat = out_len == 0
        normal[flat] = 0.0
        normal[flat, face[flat]] = sign[flat, face[flat]]
        return distance, normal

    def project(self, positions, velocities, dt, margin) -> int:
        return _contact(*self.distance(positions), velocities, dt, margin)


Obstacle = PlaneObstacle | SphereObstacle | BoxObstacle
