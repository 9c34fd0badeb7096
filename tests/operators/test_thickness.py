"""Thickness from the particle distribution, with and without rim compensation."""

import numpy as np
import pytest
from conftest import THICKNESS

from lamella import PointSurface, sample
from lamella.state import ParticleFlag


def rim_band(surface):
    """Particles within one support radius of a wire, by distance to the rims."""
    state = surface.state
    distance = np.full(state.count, np.inf)
    for rim in state.rims:
        if hasattr(rim, "radius"):
            nearest, _ = rim.nearest(state.positions)
            distance = np.minimum(distance, np.linalg.norm(nearest - state.positions, axis=1))
        else:
            x, y = np.abs(state.positions[:, 0]), np.abs(state.positions[:, 1])
            half = np.abs(rim.vertices[:, 0]).max()
            distance = np.minimum(distance, half - np.maximum(x, y))
    return distance < surface.support_radius


FILMS = {
    "disk": lambda: sample.disk(0.01, 2e-4, THICKNESS),
    "square": lambda: sample.square(0.01, 2e-4, THICKNESS),
    "hemisphere": lambda: sample.hemisphere(0.01, 2e-4, THICKNESS),
    "catenoid": lambda: sample.catenoid(0.01, 0.01, 2e-4, THICKNESS),
}


@pytest.mark.parametrize("name", list(FILMS))
def test_uniform_film_thickness_interior_and_rim(name):
    state = FILMS[name]()
    surface = PointSurface(state)
    compensated = surface.thickness() / THICKNESS - 1
    raw = surface.thickness(compensated=False) / THICKNESS - 1
    band = rim_band(surface)
    on_wire = state.has_flag(ParticleFlag.RIM)
    print(f"\n{name} (N={state.count}): interior median {np.median(compensated[~band]):+.2%}; "
          f"rim band: compensated median {np.median(compensated[band]):+.2%}, worst "
          f"{compensated[band][np.argmax(np.abs(compensated[band]))]:+.2%}; uncompensated "
          f"median {np.median(raw[band]):+.2%}, worst {raw[band].min():+.2%}, on the wire "
          f"{np.median(raw[on_wire]):+.2%}")
    assert abs(np.median(compensated[~band])) < 0.01
    assert abs(np.median(compensated[band])) < 0.03
    assert np.abs(compensated[on_wire]).max() < 0.03
    assert np.median(raw[on_wire]) < -0.15  # what the compensation fixes
    assert np.array_equal(raw[~band], compensated[~band])  # ghosts only reach the rim band


def test_closed_film_thickness():
    state = sample.sphere(0.02, 5e-4, THICKNESS)
    error = PointSurface(state).thickness() / THICKNESS - 1
    print(f"sphere: median {np.median(error):+.2%}, max |error| {np.abs(error).max():.2%}")
    assert abs(np.median(error)) < 0.01
    assert np.abs(error).max() < 0.03


def test_thickness_scales_with_the_volumes():
    state = sample.disk(0.01, 2e-4, THICKNESS, seed=3, jitter=0.2)
    thin = state.copy()
    thin.volumes = 0.5 * thin.volumes
    assert np.allclose(PointSurface(thin).thickness(), 0.5 * PointSurface(state).thickness(),
                       rtol=1e-14)
