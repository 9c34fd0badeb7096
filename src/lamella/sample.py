"""Quasi-uniform oriented point sets (``FilmState``) on simple surfaces, in SI units.

Every sampler returns a film at rest (zero velocities, no surfactant) of uniform total thickness
``thickness`` (m), with unit normals (outward for closed surfaces and for the catenoid, +z for flat
films), ``tangent1 = orthogonal_tangent(normals)`` and deterministic positions for a given
``seed``. The seed only drives the jitter: without jitter the point set does not depend on it.

Particle areas and volumes: each particle carries ``volume = thickness * area``, where ``area`` is
the surface area of the particle's cell:

* ``sphere``: 4 pi R^2 / N for every particle.
* Ring samplers (``hemisphere``, ``disk``, ``catenoid``): the band of the surface between the
  mid-lines to the neighbouring rings, divided by the ring's particle count. Rim particles (on a
  wire, ``ParticleFlag.RIM``) carry a FULL cell, as if the film continued half a ring spacing
  beyond the wire (along the continued sphere, plane or catenoid): the areas then sum to the area
  of the film extended by half a ring spacing beyond the wires, not to the area inside them.
* ``square``: every lattice point carries h^2 (h = side / M), so the areas sum to (side + h)^2.
* ``ellipsoid``: the exact (quadrature) area split in proportion to 1 / (kernel number density).

``FilmState.spacing`` is the spacing actually achieved, sqrt(total area / N) with the total area
as above; the ring and lattice steps are adjusted from the requested ``spacing`` so that a whole
number of intervals fits (documented per function). ``jitter`` displaces every non-rim particle
tangentially, uniformly in a disk of radius ``jitter * FilmState.spacing``, then projects it
exactly back onto the surface and recomputes its normal; the areas of the ring and lattice
samplers and of the sphere are not changed by the jitter, those of the ellipsoid are computed
after it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from lamella._validate import positive
from lamella._validate import seed as as_seed
from lamella.boundary import CircleRim, PolygonRim, Rim
from lamella.state import FilmState, ParticleFlag, orthogonal_tangent

__all__ = [
    "CATENOID_MAX_ASPECT",
    "catenoid",
    "catenoid_parameter",
    "disk",
    "ellipsoid",
    "ellipsoid_area",
    "hemisphere",
    "sphere",
    "square",
]

DEFAULT_THICKNESS = 5e-7  # m
_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
_RELAX_ITERATIONS = 40
_Map = Callable[[np.ndarray], np.ndarray]  # points (N, 3) -> points or normals (N, 3)


def _bisect(f: Callable[[float], float], lo: float, hi: float) -> float:
    """A root of f in [lo, hi] (f(lo), f(hi) of opposite signs), to the last bit."""
    f_lo = f(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        f_mid = f(mid)
        if (f_mid > 0.0) == (f_lo > 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# x tanh(x) = 1 at the minimum of cosh(x)/x; there the two catenoid roots merge.
_X_CRITICAL = _bisect(lambda x: x * math.tanh(x) - 1.0, 0.5, 2.0)
CATENOID_MAX_ASPECT = 2.0 * _X_CRITICAL / math.cosh(_X_CRITICAL)  # max separation/radius ~1.3255


def _check(
    spacing: float, size: float, size_name: str, thickness: float, jitter: float, seed: object
) -> tuple[float, float, float]:
    """Validated (spacing, thickness, jitter); spacing must be below the film's size; the seed
    an integer >= 0 (checked even without jitter, where it is not used)."""
    as_seed(seed)
    spacing = positive("spacing", spacing, "m")
    if spacing >= size:
        raise ValueError(f"spacing: {spacing!r} m; allowed: < {size_name} = {size!r} m")
    thickness = positive("thickness", thickness, "m")
    try:
        fraction = float(jitter)
    except (TypeError, ValueError):
        fraction = math.nan
    if not 0.0 <= fraction < 0.5:
        raise ValueError(f"jitter: {jitter!r}; allowed: 0 <= jitter < 0.5 (fraction of spacing)")
    return spacing, thickness, fraction


def _jitter(points, normals, movable, jitter, spacing, seed, project: _Map) -> np.ndarray:
    """Tangential displacement of the movable points, uniform in a disk, projected back."""
    if jitter == 0.0:
        return points
    rng = np.random.default_rng(seed)
    radius = jitter * spacing * np.sqrt(rng.random(points.shape[0]))
    angle = 2.0 * math.pi * rng.random(points.shape[0])
    t1 = orthogonal_tangent(normals)
    t2 = np.cross(normals, t1)
    step = radius[:, None] * (np.cos(angle)[:, None] * t1 + np.sin(angle)[:, None] * t2)
    out = points.copy()
    out[movable] = project(points[movable] + step[movable])
    return out


def _finish(points, areas, thickness, jitter, seed, project: _Map, normal: _Map, flags=None,
            rims: tuple[Rim, ...] = ()) -> FilmState:
    """Jitter the non-rim points (radius jitter * achieved spacing) and build the state."""
    n = points.shape[0]
    flags = np.zeros(n, dtype=np.uint32) if flags is None else flags
    spacing = float(np.sqrt(areas.sum() / n))
    points = _jitter(points, normal(points), flags == 0, jitter, spacing, seed, project)
    normals = normal(points)
    return FilmState(
        positions=points,
        velocities=np.zeros((n, 3)),
        normals=normals,
        tangent1=orthogonal_tangent(normals),
        volumes=thickness * areas,
        thickness=np.full(n, thickness),
        surfactant_amount=np.zeros(n),
        flags=flags,
        rims=rims,
        spacing=spacing,
    )


def _rings(radii, heights, counts, band_areas, rim_rings):
    """Points on horizontal rings, staggered by half a point spacing, with per-point areas."""
    points, areas, flags = [], [], []
    for k, (r, z, n, band, rim) in enumerate(
        zip(radii, heights, counts, band_areas, rim_rings, strict=True)
    ):
        phi = 2.0 * math.pi * (np.arange(n) + 0.5 * (k % 2)) / n
        points.append(np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full(n, z)]))
        areas.append(np.full(n, band / n))
        flags.append(np.full(n, ParticleFlag.RIM if rim else ParticleFlag.NONE, dtype=np.uint32))
    return np.concatenate(points), np.concatenate(areas), np.concatenate(flags)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1)[:, None]


def _flat(p: np.ndarray) -> np.ndarray:
    """Projection onto the plane z = 0."""
    return np.column_stack([p[:, 0], p[:, 1], np.zeros(p.shape[0])])


def _up(p: np.ndarray) -> np.ndarray:
    """The normal +z of the plane z = 0."""
    return np.tile([0.0, 0.0, 1.0], (p.shape[0], 1))


def sphere(radius: float, spacing: float, thickness: float = DEFAULT_THICKNESS, seed: int = 0,
           jitter: float = 0.0, center: Sequence[float] = (0.0, 0.0, 0.0)) -> FilmState:
    """A closed spherical film (bubble) of radius ``radius`` (m) around ``center`` (m).

    Fibonacci (golden-angle) lattice of N = max(4, round(4 pi R^2 / spacing^2)) points, outward
    normals, each particle carrying the area 4 pi R^2 / N (m^2). No rims.
    """
    radius = positive("radius", radius, "m")
    spacing, thickness, jitter = _check(spacing, radius, "radius", thickness, jitter, seed)
    c = np.asarray(center, dtype=np.float64)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"center: {center!r}; allowed: 3 finite coordinates (m)")
    n = max(4, round(4.0 * math.pi * radius**2 / spacing**2))
    i = np.arange(n)
    u = 1.0 - (2.0 * i + 1.0) / n
    phi = _GOLDEN_ANGLE * i
    s = np.sqrt(1.0 - u * u)
    points = c + radius * np.column_stack([s * np.cos(phi), s * np.sin(phi), u])
    areas = np.full(n, 4.0 * math.pi * radius**2 / n)
    return _finish(points, areas, thickness, jitter, seed, lambda p: c + radius * _unit(p - c),
                   lambda p: _unit(p - c))


def hemisphere(radius: float, spacing: float, thickness: float = DEFAULT_THICKNESS,
               seed: int = 0, jitter: float = 0.0) -> FilmState:
    """The upper half (z >= 0) of a sphere of radius ``radius`` (m) centred at the origin, held by
    a ring of radius R in the plane z = 0.

    Latitude rings at elevations (pi/2) k/K, k = 0..K, K = max(1, round(pi R / (2 spacing))), i.e.
    a meridian step ds = pi R / (2 K); ring k has max(1, round(2 pi r_k / ds)) points (the pole
    one). The equator ring (z = 0 exactly) is RIM; its cells reach ds/2 below the equator, so the
    areas sum to 2 pi R^2 (1 + sin(ds / (2 R))). Outward normals.
    """
    radius = positive("radius", radius, "m")
    spacing, thickness, jitter = _check(spacing, radius, "radius", thickness, jitter, seed)
    k_max = max(1, round(math.pi * radius / (2.0 * spacing)))
    ds = math.pi * radius / (2.0 * k_max)
    elevation = 0.5 * math.pi * np.arange(k_max + 1) / k_max
    r = radius * np.cos(elevation)
    counts = np.maximum(1, np.rint(2.0 * math.pi * r / ds)).astype(int)
    half = ds / (2.0 * radius)
    upper = np.minimum(elevation + half, 0.5 * math.pi)
    bands = 2.0 * math.pi * radius**2 * (np.sin(upper) - np.sin(elevation - half))
    points, areas, flags = _rings(r, radius * np.sin(elevation), counts, bands,
                                  np.arange(k_max + 1) == 0)

    def project(p: np.ndarray) -> np.ndarray:
        p = radius * _unit(p)
        p[:, 2] = np.abs(p[:, 2])  # stay on the upper half (never needed for jitter < 0.5)
        return p

    rim = CircleRim(center=(0.0, 0.0, 0.0), radius=radius, axis=(0.0, 0.0, 1.0))
    return _finish(points, areas, thickness, jitter, seed, project, _unit, flags, (rim,))


def disk(radius: float, spacing: float, thickness: float = DEFAULT_THICKNESS,
         seed: int = 0, jitter: float = 0.0) -> FilmState:
    """A flat disk of radius ``radius`` (m) in the plane z = 0, centred at the origin, held by a
    ring of the same radius; normals +z.

    One centre particle and rings at r_k = k dr, dr = R / K, K = max(1, round(R / spacing)), with
    round(2 pi k) points each. The outermost ring (r = R) is RIM; its cells reach dr/2 beyond the
    wire, so the areas sum to pi (R + dr/2)^2.
    """
    radius = positive("radius", radius, "m")
    spacing, thickness, jitter = _check(spacing, radius, "radius", thickness, jitter, seed)
    k_max = max(1, round(radius / spacing))
    dr = radius / k_max
    k = np.arange(k_max + 1)
    r = k * dr
    r[-1] = radius
    counts = np.maximum(1, np.rint(2.0 * math.pi * k)).astype(int)
    bands = np.where(k == 0, 0.25 * math.pi * dr**2, 2.0 * math.pi * k * dr**2)
    points, areas, flags = _rings(r, np.zeros(k_max + 1), counts, bands, k == k_max)
    rim = CircleRim(center=(0.0, 0.0, 0.0), radius=radius, axis=(0.0, 0.0, 1.0))
    return _finish(points, areas, thickness, jitter, seed, _flat, _up, flags, (rim,))


def square(side: float, spacing: float, thickness: float = DEFAULT_THICKNESS,
           seed: int = 0, jitter: float = 0.0) -> FilmState:
    """A flat square film [-side/2, side/2]^2 (m) in the plane z = 0 on a square wire; normals +z.

    Square lattice with M = max(1, round(side / spacing)) intervals of h = side / M per side,
    (M + 1)^2 points; the points on the edges (exactly on the wire) are RIM. Every point carries
    h^2, so the areas sum to (side + h)^2.
    """
    side = positive("side", side, "m")
    spacing, thickness, jitter = _check(spacing, side, "side", thickness, jitter, seed)
    m = max(1, round(side / spacing))
    h = side / m
    line = np.linspace(-0.5 * side, 0.5 * side, m + 1)
    x, y = np.meshgrid(line, line, indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    edge = (np.abs(points[:, 0]) == 0.5 * side) | (np.abs(points[:, 1]) == 0.5 * side)
    flags = np.where(edge, ParticleFlag.RIM, ParticleFlag.NONE).astype(np.uint32)
    a = 0.5 * side
    rim = PolygonRim(vertices=[(-a, -a, 0.0), (a, -a, 0.0), (a, a, 0.0), (-a, a, 0.0)])
    return _finish(points, np.full(points.shape[0], h * h), thickness, jitter, seed, _flat, _up,
                   flags, (rim,))


def catenoid_parameter(ring_radius: float, separation: float) -> float:
    """The neck radius a (m) of the stable catenoid r = a cosh(z/a) between coaxial rings of
    radius ``ring_radius`` (m) at z = -+separation/2: the larger root of R = a cosh(H / (2 a))."""
    ring_radius = positive("ring_radius", ring_radius, "m")
    separation = positive("separation", separation, "m")
    limit = CATENOID_MAX_ASPECT * ring_radius
    if separation > limit:
        raise ValueError(
            f"separation: {separation!r} m; allowed: <= {limit!r} m "
            f"(= {CATENOID_MAX_ASPECT:.6f} ring_radius), beyond which no catenoid joins the rings"
        )
    # x = H / (2a): cosh(x)/x decreases on (0, x_c]; the larger a is the root with x <= x_c.
    target = 2.0 * ring_radius / separation
    x = _bisect(lambda t: math.cosh(t) / t - target, 1e-150, _X_CRITICAL)
    return separation / (2.0 * x)


def catenoid(ring_radius: float, separation: float, spacing: float,
             thickness: float = DEFAULT_THICKNESS, seed: int = 0, jitter: float = 0.0) -> FilmState:
    """A catenoid film r(z) = a cosh(z/a) between two coaxial rings of radius ``ring_radius`` (m)
    at z = -separation/2 and +separation/2 (m), axis z; ``a`` from ``catenoid_parameter`` (the
    stable, larger root). separation / ring_radius must not exceed ``CATENOID_MAX_ASPECT``.

    Rings evenly spaced in meridian arc length s = a sinh(z/a): K = max(1, round(S / spacing))
    intervals of ds = S / K (S the total meridian length), max(3, round(2 pi r / ds)) points per
    ring. Both end rings are RIM; their cells reach ds/2 beyond the wires along the continued
    catenoid. Normals point away from the axis.
    """
    ring_radius = positive("ring_radius", ring_radius, "m")
    separation = positive("separation", separation, "m")
    spacing, thickness, jitter = _check(spacing, ring_radius, "ring_radius", thickness, jitter,
                                        seed)
    a = catenoid_parameter(ring_radius, separation)
    half_z = 0.5 * separation
    total = 2.0 * a * math.sinh(half_z / a)
    k_max = max(1, round(total / spacing))
    ds = total / k_max
    s = -0.5 * total + ds * np.arange(k_max + 1)
    z = a * np.arcsinh(s / a)
    z[0], z[-1] = -half_z, half_z
    r = a * np.cosh(z / a)
    counts = np.maximum(3, np.rint(2.0 * math.pi * r / ds)).astype(int)

    def g(t: np.ndarray) -> np.ndarray:  # area from s = 0 to s = t: 2 pi int sqrt(a^2 + s^2) ds
        return math.pi * (t * np.sqrt(a * a + t * t) + a * a * np.arcsinh(t / a))

    bands = g(s + 0.5 * ds) - g(s - 0.5 * ds)
    ends = (np.arange(k_max + 1) == 0) | (np.arange(k_max + 1) == k_max)
    points, areas, flags = _rings(r, z, counts, bands, ends)

    def normal(p: np.ndarray) -> np.ndarray:
        rho = np.hypot(p[:, 0], p[:, 1])
        ch = np.cosh(p[:, 2] / a)
        return np.column_stack([p[:, 0] / (rho * ch), p[:, 1] / (rho * ch), -np.tanh(p[:, 2] / a)])

    def project(p: np.ndarray) -> np.ndarray:
        """Closest point in the meridian plane (Newton on the distance), clipped to the wires."""
        rho = np.hypot(p[:, 0], p[:, 1])
        zz = p[:, 2].copy()
        for _ in range(20):
            sh, ch = np.sinh(zz / a), np.cosh(zz / a)
            grad = (a * ch - rho) * sh + zz - p[:, 2]
            zz -= grad / (sh * sh + (a * ch - rho) * ch / a + 1.0)
        zz = np.clip(zz, -half_z, half_z)
        scale = a * np.cosh(zz / a) / rho
        return np.column_stack([p[:, 0] * scale, p[:, 1] * scale, zz])

    rims = tuple(CircleRim(center=(0.0, 0.0, zr), radius=ring_radius, axis=(0.0, 0.0, 1.0))
                 for zr in (-half_z, half_z))
    return _finish(points, areas, thickness, jitter, seed, project, normal, flags, rims)


def ellipsoid_area(semi_axes: Sequence[float], nodes: int = 512) -> float:
    """Area (m^2) of the ellipsoid with semi-axes (a, b, c) (m): Gauss-Legendre in u = cos(theta)
    times the periodic trapezoid rule in phi (exponential convergence: 1e-14 relative
    at aspect ratios up to at least 30:1)."""
    a, b, c = _semi_axes(semi_axes)
    u, wu = np.polynomial.legendre.leggauss(nodes)
    phi = 2.0 * math.pi * np.arange(nodes) / nodes
    return float(2.0 * math.pi / nodes * (wu @ _area_element(a, b, c, u[:, None], phi).sum(1)))


def _area_element(a, b, c, u, phi):
    """dA / (du dphi) for (a sin(theta) cos(phi), b sin(theta) sin(phi), c u), u = cos(theta)."""
    s2 = 1.0 - u * u
    return np.sqrt(s2 * c * c * (b * b * np.cos(phi) ** 2 + a * a * np.sin(phi) ** 2)
                   + (a * b * u) ** 2)


def _semi_axes(semi_axes: Sequence[float]) -> tuple[float, float, float]:
    try:
        values = [float(v) for v in semi_axes]
    except (TypeError, ValueError):
        values = []
    if len(values) != 3 or not all(math.isfinite(v) and v > 0.0 for v in values):
        raise ValueError(f"semi_axes: {semi_axes!r}; allowed: 3 finite values > 0 (m)")
    return values[0], values[1], values[2]


def _pairs(points: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs i < j closer than ``cutoff``, by a cell grid: (i, j, x_i - x_j)."""
    cell = np.floor((points - points.min(0)) / cutoff).astype(np.int64)
    dims = cell.max(0) + 3  # one empty layer on each side: neighbour keys never wrap
    key = ((cell[:, 0] + 1) * dims[1] + cell[:, 1] + 1) * dims[2] + cell[:, 2] + 1
    order = np.argsort(key, kind="stable")
    key = key[order]
    cells, start, count = np.unique(key, return_index=True, return_counts=True)
    found_i, found_j = [], []
    for dx, dy, dz in [(0, 0, 0), *[(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                                    for dz in (-1, 0, 1)][14:]]:
        # (0, 0, 0) and the 13 offsets after it in lexicographic order: each cell pair once.
        other = key + (dx * dims[1] + dy) * dims[2] + dz  # sorted, so the search is fast
        at = np.minimum(np.searchsorted(cells, other), cells.size - 1)
        hit = cells[at] == other
        first = np.where(hit, start[at], 0)
        size = np.where(hit, count[at], 0)
        i = np.repeat(np.arange(key.size), size)
        j = np.repeat(first, size) + np.arange(size.sum()) - np.repeat(np.cumsum(size) - size, size)
        if (dx, dy, dz) == (0, 0, 0):
            i, j = i[i < j], j[i < j]
        found_i.append(i)
        found_j.append(j)
    i, j = order[np.concatenate(found_i)], order[np.concatenate(found_j)]
    diff = points[i] - points[j]
    close = np.einsum("ij,ij->i", diff, diff) < cutoff * cutoff
    return i[close], j[close], diff[close]


def ellipsoid(semi_axes: Sequence[float], spacing: float, thickness: float = DEFAULT_THICKNESS,
              seed: int = 0, jitter: float = 0.0) -> FilmState:
    """A closed triaxial ellipsoidal film x^2/a^2 + y^2/b^2 + z^2/c^2 = 1, semi-axes (a, b, c) (m),
    centred at the origin; outward normals (normalised gradient).

    N = max(4, round(area / spacing^2)). A Fibonacci sphere is mapped to the ellipsoid through the
    area-equalising (Rosenblatt) map of the (cos(theta), phi) parametrisation, then relaxed by 40
    steps of short-range tangential repulsion, each projected back radially onto the surface. The
    particle areas are area * (1/rho_i) / sum(1/rho) with rho_i a kernel number density, so they
    sum to the quadrature area exactly.
    """
    a, b, c = _semi_axes(semi_axes)
    spacing, thickness, jitter = _check(spacing, min(a, b, c), "min(semi_axes)", thickness,
                                        jitter, seed)
    axes = np.array([a, b, c])
    area = ellipsoid_area((a, b, c))
    n = max(4, round(area / spacing**2))

    # Fibonacci lattice, uniform in (u, phi), pushed through the CDFs of the area element.
    i = np.arange(n)
    q_u = 1.0 - (i + 0.5) / n
    q_phi = (_GOLDEN_ANGLE * i / (2.0 * math.pi)) % 1.0
    grid_u = np.linspace(-1.0, 1.0, 257)
    grid_phi = np.linspace(0.0, 2.0 * math.pi, 257)
    w = _area_element(a, b, c, grid_u[:, None], grid_phi)
    cdf_phi = np.concatenate([np.zeros((257, 1)), np.cumsum(w[:, 1:] + w[:, :-1], 1)], 1)
    marginal = cdf_phi[:, -1].copy()  # proportional to the area per unit u
    cdf_phi /= marginal[:, None]
    cdf_u = np.concatenate([[0.0], np.cumsum(marginal[1:] + marginal[:-1])])
    u = np.interp(q_u, cdf_u / cdf_u[-1], grid_u)
    row = np.minimum(np.searchsorted(grid_u, u, "right") - 1, 255)
    frac = (u - grid_u[row]) / (grid_u[1] - grid_u[0])
    phi = np.empty(n)
    for k in np.unique(row):
        sel = row == k
        lo = np.interp(q_phi[sel], cdf_phi[k], grid_phi)
        hi = np.interp(q_phi[sel], cdf_phi[k + 1], grid_phi)
        phi[sel] = (1.0 - frac[sel]) * lo + frac[sel] * hi
    s = np.sqrt(np.maximum(0.0, 1.0 - u * u))
    points = axes * np.column_stack([s * np.cos(phi), s * np.sin(phi), u])

    def project(p: np.ndarray) -> np.ndarray:
        return p / np.sqrt(np.sum((p / axes) ** 2, axis=1))[:, None]

    def normal(p: np.ndarray) -> np.ndarray:
        return _unit(p / axes**2)

    # Relaxation: spring-like repulsion up to 1.5 hexagonal neighbour distances.
    step = math.sqrt(area / n) * math.sqrt(2.0 / math.sqrt(3.0))
    cutoff = 1.5 * step
    for _ in range(_RELAX_ITERATIONS):
        pi, pj, diff = _pairs(points, cutoff)
        dist = np.sqrt(np.einsum("ij,ij->i", diff, diff))
        force = diff * ((1.0 - dist / cutoff) ** 2 / dist)[:, None]
        push = np.column_stack([np.bincount(pi, force[:, d], n) - np.bincount(pj, force[:, d], n)
                                for d in range(3)])
        nrm = normal(points)
        push -= np.einsum("ij,ij->i", push, nrm)[:, None] * nrm
        length = np.linalg.norm(push, axis=1)
        push *= (np.minimum(0.5 * length, 0.2) / np.maximum(length, 1e-300))[:, None] * step
        points = project(points + push)

    points = _jitter(points, normal(points), np.ones(n, bool), jitter, math.sqrt(area / n), seed,
                     project)
    pi, pj, diff = _pairs(points, 2.0 * step)
    kernel = (1.0 - np.einsum("ij,ij->i", diff, diff) / (2.0 * step) ** 2) ** 3
    density = 1.0 + np.bincount(pi, kernel, n) + np.bincount(pj, kernel, n)
    areas = area * (1.0 / density) / np.sum(1.0 / density)
    return _finish(points, areas, thickness, 0.0, seed, project, normal)
