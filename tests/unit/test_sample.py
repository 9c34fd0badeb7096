"""Tests of lamella.sample: oriented point sets on analytic surfaces."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.spatial import cKDTree
from scipy.special import ellipeinc, ellipkinc

from lamella.boundary import CircleRim, PolygonRim
from lamella.sample import (
    CATENOID_MAX_ASPECT,
    catenoid,
    catenoid_parameter,
    disk,
    ellipsoid,
    ellipsoid_area,
    hemisphere,
    sphere,
    square,
)
from lamella.state import FilmState, ParticleFlag, orthogonal_tangent

R = 1e-3  # m
SPACING = 6e-5  # m
H = 0.8e-3  # catenoid ring separation, m
AXES = (1.0e-3, 0.7e-3, 0.45e-3)  # ellipsoid semi-axes, m
CENTER = np.array([2e-3, -1e-3, 0.5e-3])  # m
HEX = math.sqrt(2.0 / math.sqrt(3.0))  # hexagonal nearest distance / sqrt(area per point)


def _a() -> float:
    return catenoid_parameter(R, H)


def _unit(v):
    return v / np.linalg.norm(v, axis=1)[:, None]


# Analytic description of each sampled surface: residual of the implicit equation (relative),
# analytic unit normals, the area the particle areas must sum to (the film extended by half the
# documented lattice step beyond the wires), and the nearest-neighbour lattice factor.
def _sphere(**kw):
    return sphere(R, SPACING, center=CENTER, **kw)


def _hemisphere(**kw):
    return hemisphere(R, SPACING, **kw)


def _disk(**kw):
    return disk(R, SPACING, **kw)


def _square(**kw):
    return square(2 * R, SPACING, **kw)


def _catenoid(**kw):
    return catenoid(R, H, SPACING, **kw)


def _ellipsoid(**kw):
    return ellipsoid(AXES, SPACING, **kw)


def _catenoid_area() -> float:
    """Analytic catenoid area between z = -+z_e, the wires moved out by ds/2 in arc length."""
    a = _a()
    total = 2 * a * math.sinh(H / (2 * a))
    ds = total / max(1, round(total / SPACING))
    z_e = a * math.asinh(math.sinh(H / (2 * a)) + ds / (2 * a))
    value, _ = quad(lambda z: 2 * math.pi * a * math.cosh(z / a) ** 2, -z_e, z_e,
                    epsabs=0, epsrel=1e-13)
    return value


def _ellipsoid_exact_area(a, b, c) -> float:
    """Closed form with incomplete elliptic integrals (a >= b >= c)."""
    a, b, c = sorted((a, b, c), reverse=True)
    phi = math.acos(c / a)
    m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    return 2 * math.pi * c * c + 2 * math.pi * a * b / math.sin(phi) * (
        ellipeinc(phi, m) * math.sin(phi) ** 2 + ellipkinc(phi, m) * math.cos(phi) ** 2)


def _catenoid_normals(p):
    a = _a()
    rho = np.hypot(p[:, 0], p[:, 1])
    return _unit(np.column_stack([p[:, 0] / rho, p[:, 1] / rho, -np.sinh(p[:, 2] / a)]))


_DS_HEMI = math.pi * R / (2 * round(math.pi * R / (2 * SPACING)))
_DR_DISK = R / round(R / SPACING)
_H_SQUARE = 2 * R / round(2 * R / SPACING)

SURFACES = {
    "sphere": (
        _sphere,
        lambda p: np.linalg.norm(p - CENTER, axis=1) / R - 1,
        lambda p: _unit(p - CENTER),
        lambda: 4 * math.pi * R**2,
        HEX,
    ),
    "hemisphere": (
        _hemisphere,
        lambda p: np.where(p[:, 2] >= 0, np.linalg.norm(p, axis=1) / R - 1, np.inf),
        _unit,
        lambda: 2 * math.pi * R**2 * (1 + math.sin(_DS_HEMI / (2 * R))),
        1.0,
    ),
    "disk": (
        _disk,
        lambda p: np.where(np.hypot(p[:, 0], p[:, 1]) <= R * (1 + 1e-14), p[:, 2] / R, np.inf),
        lambda p: np.tile([0.0, 0.0, 1.0], (len(p), 1)),
        lambda: math.pi * (R + _DR_DISK / 2) ** 2,
        1.0,
    ),
    "square": (
        _square,
        lambda p: np.where(np.abs(p[:, :2]).max(1) <= R, p[:, 2] / R, np.inf),
        lambda p: np.tile([0.0, 0.0, 1.0], (len(p), 1)),
        lambda: (2 * R + _H_SQUARE) ** 2,
        1.0,
    ),
    "catenoid": (
        _catenoid,
        lambda p: np.where(np.abs(p[:, 2]) <= H / 2,
                           (np.hypot(p[:, 0], p[:, 1]) - _a() * np.cosh(p[:, 2] / _a())) / R,
                           np.inf),
        _catenoid_normals,
        _catenoid_area,
        1.0,
    ),
    "ellipsoid": (
        _ellipsoid,
        lambda p: np.sum((p / np.array(AXES)) ** 2, axis=1) - 1,
        lambda p: _unit(p / np.array(AXES) ** 2),
        lambda: _ellipsoid_exact_area(*AXES),
        HEX,
    ),
}
NAMES = list(SURFACES)
OPEN = ["hemisphere", "disk", "square", "catenoid"]


@pytest.fixture(scope="module")
def states() -> dict[str, FilmState]:
    return {name: SURFACES[name][0]() for name in NAMES}


@pytest.fixture(scope="module")
def jittered() -> dict[str, FilmState]:
    return {name: SURFACES[name][0](jitter=0.2, seed=3) for name in NAMES}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("jitter", [False, True])
def test_points_on_surface_with_analytic_normals(name, jitter, states, jittered):
    state = (jittered if jitter else states)[name]
    _, residual, normal, _, _ = SURFACES[name]
    assert np.max(np.abs(residual(state.positions))) < 1e-12
    assert np.allclose(np.linalg.norm(state.normals, axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.max(np.abs(state.normals - normal(state.positions))) < 1e-10


@pytest.mark.parametrize("name", NAMES)
def test_state_fields(name, states):
    state = states[name]
    n = state.count
    assert np.all(state.thickness == 5e-7)
    assert np.all(state.velocities == 0) and np.all(state.surfactant_amount == 0)
    assert np.array_equal(state.tangent1, orthogonal_tangent(state.normals))
    assert state.spacing == pytest.approx(math.sqrt(state.areas.sum() / n), rel=1e-14)
    assert state.spacing == pytest.approx(SPACING, rel=0.05)
    thick = SURFACES[name][0](thickness=2e-6)
    assert np.allclose(thick.volumes, 2e-6 * state.areas, rtol=1e-14, atol=0)


@pytest.mark.parametrize("name", NAMES)
def test_area_sum(name, states):
    """Sphere, ellipsoid: the analytic area (1e-10 relative, the sphere's areas are 4 pi R^2 / N
    each and the ellipsoid's are normalised to the quadrature area, exact to ~1e-14). Open films:
    the analytic area of the film extended by half the lattice step beyond the wires; the cells
    telescope, so this too holds to rounding (1e-10 covers rounding and the catenoid's quad)."""
    expected = SURFACES[name][3]()
    assert state_area(states[name]) == pytest.approx(expected, rel=1e-10)


def state_area(state: FilmState) -> float:
    return float(np.sum(state.volumes / state.thickness))


def test_sample_sizes():
    assert sphere(R, SPACING).count == round(4 * math.pi * R**2 / SPACING**2)
    m = round(2 * R / SPACING)
    assert square(2 * R, SPACING).count == (m + 1) ** 2
    assert ellipsoid(AXES, SPACING).count == round(_ellipsoid_exact_area(*AXES) / SPACING**2)
    assert ellipsoid_area(AXES) == pytest.approx(_ellipsoid_exact_area(*AXES), rel=1e-12)
    assert ellipsoid_area((R, R, R)) == pytest.approx(4 * math.pi * R**2, rel=1e-12)
    counts = np.bincount(np.rint(np.hypot(*disk(R, SPACING).positions[:, :2].T) / _DR_DISK)
                         .astype(int))
    assert counts[0] == 1 and list(counts[1:4]) == [6, 13, 19]


@pytest.mark.parametrize("name", NAMES)
def test_spacing_quality(name, states):
    """Min pair distance >= spacing / 2; median nearest distance within 15% of the lattice value
    (sqrt(area) on the square-celled ring and square lattices, ~1.075 sqrt(area) on hexagonal)."""
    state = states[name]
    distance, _ = cKDTree(state.positions).query(state.positions, k=2)
    nearest = distance[:, 1]
    assert nearest.min() >= 0.5 * state.spacing
    lattice = SURFACES[name][4] * state.spacing
    assert abs(np.median(nearest) / lattice - 1) < 0.15


def test_ellipsoid_relaxed(states):
    """The repulsion relaxation opens the closest pairs of the mapped Fibonacci lattice (before
    it: min ~0.76, 1st percentile ~0.80 spacing on this ellipsoid; after: ~0.86, ~0.92)."""
    state = states["ellipsoid"]
    distance, _ = cKDTree(state.positions).query(state.positions, k=2)
    assert distance[:, 1].min() > 0.8 * state.spacing
    assert np.percentile(distance[:, 1], 1) > 0.87 * state.spacing


@pytest.mark.parametrize("name", NAMES)
def test_areas_quasi_uniform(name, states):
    """Per-particle areas, rim particles included (full cells), stay near the mean."""
    areas = states[name].areas
    assert areas.max() / np.median(areas) < 1.3 and areas.min() / np.median(areas) > 0.75


def _rim_distance(state: FilmState) -> np.ndarray:
    """Distance of each particle to the nearest wire, m."""
    best = np.full(state.count, np.inf)
    for rim in state.rims:
        if isinstance(rim, CircleRim):
            nearest, _ = rim.nearest(state.positions)
            best = np.minimum(best, np.linalg.norm(nearest - state.positions, axis=1))
        else:
            v = rim.vertices
            for k in range(len(v)):
                a, b = v[k], v[(k + 1) % len(v)]
                t = np.clip((state.positions - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
                foot = a + np.outer(t, b - a)
                best = np.minimum(best, np.linalg.norm(foot - state.positions, axis=1))
    return best


@pytest.mark.parametrize("name", OPEN)
@pytest.mark.parametrize("jitter", [False, True])
def test_rim_flags_exactly_on_wires(name, jitter, states, jittered):
    state = (jittered if jitter else states)[name]
    rim = state.has_flag(ParticleFlag.RIM)
    distance = _rim_distance(state)
    assert rim.any()
    assert distance[rim].max() <= 1e-12 * R
    assert distance[~rim].min() > 0.4 * state.spacing
    assert np.array_equal(state.flags[~rim], np.zeros((~rim).sum(), np.uint32))


def test_rim_geometry(states):
    (ring,) = states["hemisphere"].rims
    assert isinstance(ring, CircleRim) and ring.radius == R
    assert np.array_equal(ring.center, [0, 0, 0]) and np.array_equal(ring.axis, [0, 0, 1])
    hemi = states["hemisphere"]
    assert np.array_equal(hemi.has_flag(ParticleFlag.RIM), hemi.positions[:, 2] == 0.0)
    (ring,) = states["disk"].rims
    assert isinstance(ring, CircleRim) and ring.radius == R
    (poly,) = states["square"].rims
    assert isinstance(poly, PolygonRim)
    assert np.array_equal(poly.vertices, [[-R, -R, 0], [R, -R, 0], [R, R, 0], [-R, R, 0]])
    sq = states["square"]
    edge = np.abs(sq.positions[:, :2]).max(1) == R
    assert np.array_equal(sq.has_flag(ParticleFlag.RIM), edge)
    low, high = states["catenoid"].rims
    assert low.radius == R and high.radius == R
    assert low.center[2] == -H / 2 and high.center[2] == H / 2
    cat = states["catenoid"]
    assert np.array_equal(cat.has_flag(ParticleFlag.RIM), np.abs(cat.positions[:, 2]) == H / 2)
    assert states["sphere"].rims == () and states["ellipsoid"].rims == ()
    assert not states["sphere"].has_flag(ParticleFlag.RIM).any()
    assert not states["ellipsoid"].has_flag(ParticleFlag.RIM).any()


@pytest.mark.parametrize("name", NAMES)
def test_jitter_moves_tangentially_within_radius(name, states, jittered):
    base, moved = states[name], jittered[name]
    rim = base.has_flag(ParticleFlag.RIM)
    assert np.array_equal(base.positions[rim], moved.positions[rim])
    step = np.linalg.norm(moved.positions - base.positions, axis=1)[~rim]
    # projecting back onto the curved surface changes the length by O(curvature * step) at most
    # (radial projection on the ellipsoid, curvature * step < 0.06 here)
    assert step.max() <= 0.2 * base.spacing * 1.05
    assert step.max() > 0.15 * base.spacing and step.min() >= 0.0


@pytest.mark.parametrize("name", NAMES)
def test_deterministic(name, jittered):
    make = SURFACES[name][0]
    again = make(jitter=0.2, seed=3)
    for field in ("positions", "normals", "volumes", "flags"):
        assert np.array_equal(getattr(again, field), getattr(jittered[name], field))
    other = make(jitter=0.2, seed=4)
    assert not np.allclose(other.positions, jittered[name].positions, rtol=0, atol=1e-3 * SPACING)
    assert np.array_equal(make(seed=1).positions, make(seed=2).positions)  # no jitter: no seed


def test_catenoid_parameter_larger_root():
    a = catenoid_parameter(R, H)
    assert a * math.cosh(H / (2 * a)) == pytest.approx(R, rel=1e-13)

    def residual(x):
        return math.cosh(x) / x - 2 * R / H

    x_c = brentq(lambda x: x * math.tanh(x) - 1, 0.5, 2)
    small_a = H / (2 * brentq(residual, x_c, 50))
    large_a = H / (2 * brentq(residual, 1e-6, x_c))
    assert small_a < a and a == pytest.approx(large_a, rel=1e-12)
    assert CATENOID_MAX_ASPECT == pytest.approx(2 * x_c / math.cosh(x_c), rel=1e-12)
    assert CATENOID_MAX_ASPECT == pytest.approx(1.3255, abs=1e-4)
    # the neck of the sampled film is a
    cat = catenoid(R, H, SPACING)
    assert np.hypot(*cat.positions[:, :2].T).min() >= a * (1 - 1e-12)


def test_catenoid_separation_limit():
    near = catenoid(R, 0.999 * CATENOID_MAX_ASPECT * R, SPACING)
    assert near.count > 0
    with pytest.raises(ValueError, match="separation") as info:
        catenoid(R, 1.001 * CATENOID_MAX_ASPECT * R, SPACING)
    assert "1.3254" in str(info.value)


BAD = [
    (sphere, {"radius": 0.0, "spacing": SPACING}, "radius"),
    (sphere, {"radius": -R, "spacing": SPACING}, "radius"),
    (sphere, {"radius": math.nan, "spacing": SPACING}, "radius"),
    (sphere, {"radius": math.inf, "spacing": SPACING}, "radius"),
    (sphere, {"radius": R, "spacing": 0.0}, "spacing"),
    (sphere, {"radius": R, "spacing": R}, "spacing"),
    (sphere, {"radius": R, "spacing": math.nan}, "spacing"),
    (sphere, {"radius": R, "spacing": SPACING, "thickness": 0.0}, "thickness"),
    (sphere, {"radius": R, "spacing": SPACING, "thickness": math.inf}, "thickness"),
    (sphere, {"radius": R, "spacing": SPACING, "jitter": 0.5}, "jitter"),
    (sphere, {"radius": R, "spacing": SPACING, "jitter": -0.1}, "jitter"),
    (sphere, {"radius": R, "spacing": SPACING, "jitter": math.nan}, "jitter"),
    (sphere, {"radius": R, "spacing": SPACING, "center": (0.0, 0.0)}, "center"),
    (hemisphere, {"radius": -R, "spacing": SPACING}, "radius"),
    (hemisphere, {"radius": R, "spacing": 2 * R}, "spacing"),
    (hemisphere, {"radius": R, "spacing": SPACING, "jitter": 0.7}, "jitter"),
    (disk, {"radius": math.nan, "spacing": SPACING}, "radius"),
    (disk, {"radius": R, "spacing": -SPACING}, "spacing"),
    (disk, {"radius": R, "spacing": SPACING, "thickness": -1e-7}, "thickness"),
    (square, {"side": 0.0, "spacing": SPACING}, "side"),
    (square, {"side": R, "spacing": R}, "spacing"),
    (square, {"side": R, "spacing": SPACING, "jitter": 0.5}, "jitter"),
    (catenoid, {"ring_radius": 0.0, "separation": H, "spacing": SPACING}, "ring_radius"),
    (catenoid, {"ring_radius": R, "separation": -H, "spacing": SPACING}, "separation"),
    (catenoid, {"ring_radius": R, "separation": 2 * R, "spacing": SPACING}, "separation"),
    (catenoid, {"ring_radius": R, "separation": H, "spacing": R}, "spacing"),
    (catenoid, {"ring_radius": R, "separation": H, "spacing": SPACING, "thickness": math.nan},
     "thickness"),
    (ellipsoid, {"semi_axes": (R, 0.0, R), "spacing": SPACING}, "semi_axes"),
    (ellipsoid, {"semi_axes": (R, R), "spacing": SPACING}, "semi_axes"),
    (ellipsoid, {"semi_axes": (R, math.nan, R), "spacing": SPACING}, "semi_axes"),
    (ellipsoid, {"semi_axes": (R, R, R), "spacing": R}, "spacing"),
    (ellipsoid, {"semi_axes": AXES, "spacing": SPACING, "jitter": 1.0}, "jitter"),
]


@pytest.mark.parametrize(("function", "kwargs", "argument"), BAD,
                         ids=[f"{f.__name__}-{a}-{i}" for i, (f, _, a) in enumerate(BAD)])
def test_bad_input_names_argument(function, kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        function(**kwargs)
