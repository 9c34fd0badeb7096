"""FilmState validation and PointSurface arguments: bad input is a ValueError that names the
argument, the value and what is allowed."""

import math

import numpy as np
import pytest

import lamella
from lamella import FilmState, ParticleFlag, PointSurface, sample


def good(n=4):
    positions = np.random.default_rng(0).random((n, 3))
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    return dict(
        positions=positions, velocities=np.zeros((n, 3)), normals=normals,
        tangent1=np.tile([1.0, 0.0, 0.0], (n, 1)), volumes=np.full(n, 1e-12),
        thickness=np.full(n, 5e-7), surfactant_amount=np.zeros(n),
        flags=np.zeros(n, dtype=np.uint32),
    )


def test_valid_state_and_derived_quantities():
    state = FilmState(**good())
    assert state.count == 4
    assert np.allclose(state.areas, 1e-12 / 5e-7)
    assert np.allclose(state.tangent2, [0.0, 1.0, 0.0])
    assert state.nominal_spacing == pytest.approx(math.sqrt(2e-6))
    copy = state.copy()
    copy.positions[0, 0] = 99.0
    assert state.positions[0, 0] != 99.0


def with_(key, value, n=4):
    fields = good(n)
    fields[key] = value
    return fields


BAD = [
    (with_("positions", np.zeros((0, 3))), "positions: empty point set"),
    (dict(good(0)), "positions: empty point set"),
    (with_("positions", np.zeros((4, 2))), r"positions: shape \(4, 2\); allowed: \(N, 3\)"),
    (with_("velocities", np.zeros((3, 3))), r"velocities: shape \(3, 3\); allowed: \(4, 3\)"),
    (with_("volumes", np.zeros(4)), "volumes: particle 0 has 0.0 m\\^3; allowed: > 0"),
    (with_("thickness", np.array([5e-7, -1.0, 5e-7, 5e-7])), "thickness: particle 1 has -1.0"),
    (with_("positions", np.array([[0, 0, 0], [0, np.inf, 0], [1, 1, 1], [2, 2, 2.0]])),
     r"positions: non-finite value inf at index \(1, 1\)"),
    (with_("surfactant_amount", np.array([0, 0, -1e-9, 0.0])),
     "surfactant_amount: particle 2 has -1e-09 mol"),
    (with_("normals", np.tile([0.0, 0.0, 2.0], (4, 1))), "normals: particle 0 has length 2"),
    (with_("tangent1", np.tile([0.0, 0.0, 1.0], (4, 1))), "tangent1: particle 0 is not orth"),
    (with_("flags", np.array([0, -1, 0, 0])), "flags: must be non-negative"),
    (with_("flags", np.zeros(5, dtype=int)), r"flags: shape \(5,\)"),
    (with_("volumes", "abc"), "volumes: cannot be read as a float64 array"),
    ({**good(), "spacing": -1.0}, "spacing: -1.0"),
]


@pytest.mark.parametrize(("fields", "message"), BAD)
def test_bad_state_is_a_value_error(fields, message):
    with pytest.raises(ValueError, match=message):
        FilmState(**fields)


def test_from_points_normalises_and_checks():
    state = FilmState.from_points(np.array([[0.0, 0, 0], [1, 0, 0]]),
                                  [[0, 0, 3.0], [0, 4.0, 0]], 1e-12, 5e-7)
    assert np.allclose(np.linalg.norm(state.normals, axis=1), 1.0)
    assert np.allclose(np.einsum("ij,ij->i", state.normals, state.tangent1), 0.0)
    with pytest.raises(ValueError, match="normals: particle 1 has a zero normal"):
        FilmState.from_points(np.zeros((2, 3)), [[0, 0, 1.0], [0, 0, 0]], 1e-12, 5e-7)


def test_flags():
    state = sample.disk(0.01, 1e-3)
    rim = state.has_flag(ParticleFlag.RIM)
    assert 0 < rim.sum() < state.count
    assert not state.has_flag(ParticleFlag.FIXED).any()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"support_radius": 0.0}, "support_radius: 0.0; allowed: a finite value > 0 m"),
        ({"support_radius": float("nan")}, "support_radius: nan"),
        ({"kernel": "gaussian"}, "kernel: 'gaussian'; allowed: 'wendland_c2', 'cubic_spline'"),
        ({"max_normal_angle": 4.0}, r"max_normal_angle: 4.0 rad; allowed: \(0, pi\]"),
    ],
)
def test_bad_point_surface_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PointSurface(sample.sphere(0.01, 1e-3), **kwargs)


def test_point_surface_needs_a_film_state():
    with pytest.raises(ValueError, match=r"state: ndarray; allowed: a lamella\.FilmState"):
        PointSurface(np.zeros((3, 3)))


def test_default_support_radius_and_neighbour_counts():
    state = sample.sphere(0.05, 2.5e-3)
    surface = PointSurface(state)
    assert surface.support_radius == pytest.approx(3.0 * state.spacing)
    counts = surface.neighbor_counts
    print(f"neighbours at 3 dx: mean {counts.mean():.1f}, min {counts.min()}, max {counts.max()}")
    assert 24 <= counts.mean() <= 32
    assert counts.shape == (state.count,)


def test_public_api_names():
    for name in lamella.__all__:
        assert hasattr(lamella, name)
    for name in ("sphere", "hemisphere", "disk", "square", "catenoid", "ellipsoid"):
        assert callable(getattr(lamella.sample, name))
    surface = PointSurface(sample.sphere(0.01, 1e-3))
    for attribute in ("support_radius", "normals", "neighbor_counts", "mean_curvature",
                      "thickness", "gradient", "divergence", "laplacian"):
        assert hasattr(surface, attribute)
