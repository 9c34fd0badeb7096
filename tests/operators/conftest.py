"""Shared point sets for the geometry and operator tests."""

import numpy as np
import pytest

from lamella import FilmState, PointSurface, sample

RADIUS = 0.05  # m, sphere radius
THICKNESS = 5e-7  # m


def y20(positions: np.ndarray, radius: float) -> np.ndarray:
    """The zonal spherical harmonic Y_2^0 (unnormalised), an eigenfunction of the
    Laplace-Beltrami operator with eigenvalue -6 / R^2."""
    z = positions[:, 2] / radius
    return 0.5 * (3.0 * z * z - 1.0)


@pytest.fixture(scope="session")
def jittered_spheres():
    """Surfaces of a R = 5 cm sphere at three spacings (R/dx = 20, 40, 80), jittered by 0.2 dx."""
    return [
        PointSurface(sample.sphere(RADIUS, RADIUS / ratio, THICKNESS, seed=1, jitter=0.2))
        for ratio in (20, 40, 80)
    ]


@pytest.fixture(scope="session")
def jittered_disk():
    """A 1 cm disk held by a ring, spacing 0.25 mm, jittered by 0.2 dx (the rim ring is not)."""
    return PointSurface(sample.disk(0.01, 2.5e-4, THICKNESS, seed=2, jitter=0.2))


def paraboloid(alpha: float, beta: float, spacing: float, half_width: float) -> FilmState:
    """A square-lattice sampled patch of z = alpha x^2 + beta y^2 with upward normals."""
    ticks = np.arange(-half_width, half_width + spacing / 2, spacing)
    x, y = (a.ravel() for a in np.meshgrid(ticks, ticks))
    z = alpha * x * x + beta * y * y
    normals = np.column_stack([-2 * alpha * x, -2 * beta * y, np.ones_like(x)])
    return FilmState.from_points(np.column_stack([x, y, z]), normals, THICKNESS * spacing**2,
                                 THICKNESS, spacing=spacing)
