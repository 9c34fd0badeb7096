"""Surface operators: the corrected forms on jittered samplings, the paper's forms for what they
guarantee, and how the paper's forms fail on irregular particles."""

import numpy as np
import pytest
from conftest import RADIUS, THICKNESS, y20

from lamella import PointSurface, sample
from lamella.kernels import evaluate


def interior_and_rim(surface, radius):
    r = np.linalg.norm(surface.state.positions[:, :2], axis=1)
    rim = r > radius - surface.support_radius
    return ~rim, rim


def test_corrected_gradient_of_a_linear_field_is_exact_on_a_jittered_disk(jittered_disk):
    surface = jittered_disk
    x, y = surface.state.positions[:, 0], surface.state.positions[:, 1]
    f = 3.0 * x - 2.0 * y + 0.7  # unit-free field with gradient (3, -2, 0) per metre
    grad = surface.gradient(f)
    error = np.abs(grad - [3.0, -2.0, 0.0]).max(axis=1) / np.hypot(3, 2)
    interior, rim = interior_and_rim(surface, 0.01)
    difference = surface.gradient(f, form="difference")
    diff_error = np.abs(difference - [3.0, -2.0, 0.0]).max(axis=1) / np.hypot(3, 2)
    print(f"linear field on a jittered disk: corrected max rel. error interior "
          f"{error[interior].max():.1e}, rim {error[rim].max():.1e}; difference form interior "
          f"{diff_error[interior].max():.1e}, rim {diff_error[rim].max():.1e}")
    assert error[interior].max() < 1e-10
    assert error[rim].max() < 1e-10
    # the paper's difference form is not exact on irregular particles, worst at the rim
    assert diff_error[interior].max() > 1e-3
    assert diff_error[rim].max() > 0.1


def test_difference_gradient_is_exact_on_a_regular_lattice_interior():
    state = sample.square(0.02, 5e-4, THICKNESS)
    surface = PointSurface(state)
    x, y = state.positions[:, 0], state.positions[:, 1]
    grad = surface.gradient(2.0 * x + 5.0 * y, form="difference")
    # two supports in, the neighbours' areas are those of the lattice too
    deep = np.maximum(np.abs(x), np.abs(y)) < 0.01 - 2 * surface.support_radius
    interior = np.flatnonzero(deep)
    # On a lattice the form returns the exact gradient times the lattice's kernel moment
    # m_i = sum_j A_j F_ij u_ij^2, the same in x and y: computed here by brute force.
    offsets = state.positions[None, :, :2] - state.positions[interior, None, :2]
    r = np.linalg.norm(offsets, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(r > 0, -evaluate("wendland_c2", 2, r, surface.support_radius, grad=True) / r,
                     0.0)
    moment_x = (surface.areas * f * offsets[:, :, 0] ** 2).sum(axis=1)
    moment_y = (surface.areas * f * offsets[:, :, 1] ** 2).sum(axis=1)
    print(f"lattice moment: {moment_x.mean():.6f} (x), {moment_y.mean():.6f} (y)")
    assert np.abs(moment_x / moment_y - 1).max() < 1e-12
    assert np.abs(moment_x - 1).max() < 0.02
    assert np.abs(grad[interior, :2] / moment_x[:, None] - [2.0, 5.0]).max() < 1e-10 * 5
    assert np.abs(grad[interior, 2]).max() == 0.0


def test_symmetric_gradient_of_a_constant_vanishes_on_a_lattice_and_conserves_momentum():
    lattice = PointSurface(sample.square(0.02, 5e-4, THICKNESS))
    x, y = lattice.state.positions[:, 0], lattice.state.positions[:, 1]
    interior = np.maximum(np.abs(x), np.abs(y)) < 0.01 - 2 * lattice.support_radius
    grad = lattice.gradient(np.full(lattice.state.count, 4.0), form="symmetric")
    scale = 4.0 / lattice.support_radius
    assert np.abs(grad[interior]).max() < 1e-10 * scale
    # on any flat sampling the pair terms are antisymmetric: sum_i A_i grad f_i = 0
    jittered = PointSurface(sample.square(0.02, 5e-4, THICKNESS, seed=7, jitter=0.2))
    rng = np.random.default_rng(0)
    f = rng.random(jittered.state.count)
    grad = jittered.gradient(f, form="symmetric")
    total = (jittered.areas[:, None] * grad).sum(axis=0)
    magnitude = (jittered.areas[:, None] * np.abs(grad)).sum(axis=0)
    assert np.abs(total).max() < 1e-12 * magnitude.max()


def test_corrected_divergence_of_a_linear_field_is_exact_on_a_jittered_disk(jittered_disk):
    surface = jittered_disk
    p = surface.state.positions
    u = np.column_stack([2.0 * p[:, 0] + p[:, 1], -p[:, 0] + 0.5 * p[:, 1], np.zeros(len(p))])
    div = surface.divergence(u)
    assert np.abs(div - 2.5).max() < 1e-10 * 2.5
    paper = surface.divergence(u, form="paper")
    assert np.abs(paper - 2.5).max() > 1e-3  # the paper's form is not exact here


def test_divergence_of_the_normal_is_the_mean_curvature(jittered_spheres):
    surface = jittered_spheres[1]
    exact_normals = surface.state.positions / RADIUS
    div = surface.divergence(exact_normals)
    error = np.abs(div * RADIUS / 2 - 1)
    print(f"div_s(n) on a jittered sphere R/dx=40: max rel. error {error.max():.2e}")
    assert error.max() < 1e-10  # n_j - n_i = x_ij / R exactly: a linear field


def test_corrected_laplacian_of_y20_converges_on_jittered_spheres(jittered_spheres):
    rows = []
    for surface in jittered_spheres:
        f = y20(surface.state.positions, RADIUS)
        exact = -6.0 / RADIUS**2 * f
        errors = {
            form: np.sqrt(np.mean((surface.laplacian(f, form=form) - exact) ** 2))
            / np.sqrt(np.mean(exact**2))
            for form in ("corrected", "fit", "brookshaw")
        }
        rows.append((surface.state.count, errors))
    print("\nLaplace-Beltrami of Y_2^0 on a jittered sphere (rel. RMS error; expected -6/R^2 Y):")
    for (count, errors), previous in zip(rows, [None, *rows[:-1]], strict=True):
        orders = ""
        if previous is not None:
            ratio = np.sqrt(count / previous[0])  # dx ratio
            orders = "  order " + ", ".join(
                f"{form} {np.log(previous[1][form] / e) / np.log(ratio):+.2f}"
                for form, e in errors.items()
            )
        print(f"  N={count:6d}: " + ", ".join(f"{k} {v:.2%}" for k, v in errors.items()) + orders)
    corrected = [e["corrected"] for _, e in rows]
    fit = [e["fit"] for _, e in rows]
    brookshaw = [e["brookshaw"] for _, e in rows]
    assert corrected[-1] < 0.05
    assert corrected[-1] <= 1.05 * corrected[0] and corrected[-1] <= 1.05 * corrected[1]
    assert fit[-1] < 0.01 and fit[2] < fit[0]
    # plain Brookshaw is inconsistent on irregular samples: its error grows with N
    assert brookshaw[2] > brookshaw[1] > brookshaw[0]


def test_vector_laplacian_of_positions_is_minus_curvature_times_normal(jittered_spheres):
    surface = jittered_spheres[1]
    lb = surface.laplacian(surface.state.positions)
    expected = -2.0 / RADIUS * surface.state.positions / RADIUS
    error = np.linalg.norm(lb - expected, axis=1) * RADIUS / 2
    print(f"LB(x) on a jittered sphere, corrected: median rel. error {np.median(error):.2%}")
    assert lb.shape == surface.state.positions.shape
    assert np.median(error) < 0.05


def test_gradient_of_a_vector_field_and_shapes(jittered_disk):
    surface = jittered_disk
    p = surface.state.positions
    stacked = surface.gradient(np.column_stack([p[:, 0], 2 * p[:, 1]]))
    assert stacked.shape == (len(p), 2, 3)
    assert np.abs(stacked[:, 0] - [1.0, 0, 0]).max() < 1e-10
    assert np.abs(stacked[:, 1] - [0, 2.0, 0]).max() < 1e-10


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda s: s.gradient(np.ones(3)), r"f: shape \(3,\)"),
        (lambda s: s.gradient(np.ones(s.state.count), form="sph"), "form: 'sph'; allowed"),
        (lambda s: s.laplacian(np.full(s.state.count, np.nan)), "f: non-finite"),
        (lambda s: s.divergence(np.ones((s.state.count, 2))), "u: shape"),
        (lambda s: s.divergence(np.ones((s.state.count, 3)), form="x"), "form: 'x'"),
    ],
)
def test_bad_fields_are_value_errors(jittered_disk, call, message):
    with pytest.raises(ValueError, match=message):
        call(jittered_disk)
