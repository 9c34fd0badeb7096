"""Frames and curvature on surfaces with known geometry."""

import numpy as np
import pytest
from conftest import RADIUS, THICKNESS, paraboloid

from lamella import FilmState, PointSurface, sample


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)))


def test_plane_frames_are_exact_and_curvature_zero():
    state = sample.square(0.02, 5e-4, THICKNESS, seed=3, jitter=0.2)
    surface = PointSurface(state)
    assert angle_deg(surface.normals, np.tile([0, 0, 1.0], (state.count, 1))).max() < 1e-6
    assert np.abs(surface.mean_curvature()).max() < 1e-9
    assert surface.degenerate_frames == 0
    frame = np.stack([surface.tangent1, surface.tangent2, surface.normals], axis=1)
    assert np.abs(frame @ frame.transpose(0, 2, 1) - np.eye(3)).max() < 1e-12
    assert np.allclose(np.linalg.det(frame), 1.0)


def test_normals_are_oriented_like_the_previous_ones():
    state = sample.sphere(RADIUS, RADIUS / 20, THICKNESS)
    inward = state.copy()
    inward.normals = -inward.normals
    inward.tangent1 = inward.tangent1.copy()
    out = PointSurface(state).normals
    into = PointSurface(inward).normals
    assert np.all(np.einsum("ij,ij->i", out, state.normals) > 0.99)
    assert np.all(np.einsum("ij,ij->i", into, state.normals) < -0.99)


def test_tangents_are_transported_from_the_previous_frame():
    state = sample.sphere(RADIUS, RADIUS / 30, THICKNESS, seed=4, jitter=0.2)
    surface = PointSurface(state)
    # the normal moved by well under a degree; the tangent must follow it, not spin
    turned = angle_deg(surface.tangent1, state.tangent1)
    tilted = angle_deg(surface.normals, state.normals)
    assert turned.max() <= tilted.max() + 1e-9
    assert np.abs(np.einsum("ij,ij->i", surface.tangent1, surface.normals)).max() < 1e-12


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_sphere_normals_and_curvature(jitter):
    state = sample.sphere(RADIUS, RADIUS / 30, THICKNESS, seed=5, jitter=jitter)
    surface = PointSurface(state)
    exact = state.positions / RADIUS
    normal_error = angle_deg(surface.normals, exact)
    kappa = surface.mean_curvature()
    error = np.abs(kappa * RADIUS / 2 - 1)
    print(f"sphere R/dx=30 jitter {jitter}: normal max {normal_error.max():.3f} deg, "
          f"curvature max rel. error {error.max():.2e} (expected 2/R; band 1%)")
    assert normal_error.max() < 1.0
    assert error.max() < 0.01
    assert surface.failed_fits == 0


def ellipsoid_mean_curvature(points, a, b, c):
    """kappa1 + kappa2 of x^2/a^2 + y^2/b^2 + z^2/c^2 = 1, outward normals (positive)."""
    x, y, z = points.T
    q = x**2 / a**4 + y**2 / b**4 + z**2 / c**4
    return (a * a + b * b + c * c - (x * x + y * y + z * z)) / ((a * b * c) ** 2 * q**1.5)


def test_ellipsoid_curvature_against_analytic():
    a, b, c = 0.05, 0.04, 0.03
    state = sample.ellipsoid((a, b, c), 1e-3, THICKNESS, seed=6)
    surface = PointSurface(state)
    kappa = surface.mean_curvature()
    exact = ellipsoid_mean_curvature(state.positions, a, b, c)
    error = np.abs(kappa / exact - 1)
    print(f"ellipsoid ({a}, {b}, {c}) m, min semi-axis/dx = 30: curvature rel. error median "
          f"{np.median(error):.2e}, p95 {np.percentile(error, 95):.2e}, max {error.max():.2e}")
    assert np.percentile(error, 95) < 0.01
    assert error.max() < 0.03
    gradient = state.positions / np.array([a, b, c]) ** 2
    exact_normals = gradient / np.linalg.norm(gradient, axis=1)[:, None]
    assert angle_deg(surface.normals, exact_normals).max() < 1.0


def test_paraboloid_curvature():
    alpha, beta, spacing = 10.0, -4.0, 2e-4  # 1/m, 1/m, m: a saddle
    state = paraboloid(alpha, beta, spacing, half_width=40 * spacing)
    surface = PointSurface(state)
    kappa = surface.mean_curvature()
    x, y = state.positions[:, 0], state.positions[:, 1]
    fx, fy, fxx, fyy = 2 * alpha * x, 2 * beta * y, 2 * alpha, 2 * beta
    exact = -((1 + fy**2) * fxx + (1 + fx**2) * fyy) / (1 + fx**2 + fy**2) ** 1.5
    interior = np.maximum(np.abs(x), np.abs(y)) < 30 * spacing
    error = np.abs(kappa - exact)[interior] / np.abs(exact).max()
    print(f"saddle paraboloid: curvature max error {error.max():.2e} of max |kappa|")
    assert error.max() < 0.01


def test_degenerate_neighbourhoods_keep_the_previous_frame_and_are_counted():
    # a line of particles (collinear) and two isolated particles, given tilted normals
    line = np.column_stack([np.arange(20) * 1e-3, np.zeros(20), np.zeros(20)])
    isolated = np.array([[1.0, 1.0, 1.0], [-1.0, 2.0, 0.5]])
    points = np.concatenate([line, isolated])
    hint = np.tile(np.array([0.0, 0.6, 0.8]), (len(points), 1))
    state = FilmState.from_points(points, hint, THICKNESS * 1e-6, THICKNESS, spacing=1e-3)
    surface = PointSurface(state)
    assert surface.degenerate_frames == len(points)
    assert np.allclose(surface.normals, hint)
    kappa = surface.mean_curvature()
    assert surface.failed_fits == len(points)
    assert np.all(kappa == 0.0)
