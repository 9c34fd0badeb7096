"""Kernels: normalisation by quadrature, the derivative, compact support, lattice sums."""

import itertools

import numpy as np
import pytest
from scipy.integrate import quad

from lamella.kernels import KernelKind, evaluate

KINDS = list(KernelKind)
SUPPORT = 2.5e-3  # m


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("dim", [2, 3])
def test_normalisation_by_quadrature(kind, dim):
    def integrand(r):
        w = evaluate(kind, dim, np.array([r]), SUPPORT)[0]
        return w * (2 * np.pi * r if dim == 2 else 4 * np.pi * r * r)

    total, _ = quad(integrand, 0.0, SUPPORT, points=[0.5 * SUPPORT], epsabs=1e-13)
    print(f"{kind.value} {dim}-D: integral {total:.12f}, expected 1")
    assert total == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_is_the_derivative_and_support_is_compact(kind, dim):
    r = np.linspace(0.01, 1.2, 200) * SUPPORT
    step = 1e-7 * SUPPORT
    numeric = (evaluate(kind, dim, r + step, SUPPORT) - evaluate(kind, dim, r - step, SUPPORT)) / (
        2 * step
    )
    analytic = evaluate(kind, dim, r, SUPPORT, grad=True)
    scale = np.abs(analytic).max()
    assert np.abs(numeric - analytic).max() < 1e-6 * scale
    assert np.all(analytic <= 0.0)
    outside = r >= SUPPORT
    assert np.all(evaluate(kind, dim, r[outside], SUPPORT) == 0.0)
    assert np.all(analytic[outside] == 0.0)
    assert evaluate(kind, dim, np.array([0.0]), SUPPORT, grad=True)[0] == 0.0


def _lattice(dim, spacing, extent):
    ticks = np.arange(-extent, extent + 1) * spacing
    return np.array(list(itertools.product(ticks, repeat=dim)))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_sum_vanishes_and_lattice_sum_near_one(kind, dim):
    spacing = SUPPORT / 3.0
    # offset the centre so that the test is not just the symmetry of the origin
    points = _lattice(dim, spacing, 5)
    centre = points[len(points) // 2]
    offsets = centre - points
    r = np.linalg.norm(offsets, axis=1)
    dw = evaluate(kind, dim, r, SUPPORT, grad=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        grad = np.where(r[:, None] > 0, dw[:, None] * offsets / r[:, None], 0.0)
    scale = np.abs(grad).sum()
    assert np.abs(grad.sum(axis=0)).max() < 1e-13 * scale
    lattice_sum = (spacing**dim) * evaluate(kind, dim, r, SUPPORT).sum()
    print(f"{kind.value} {dim}-D lattice sum at 3 dx: {lattice_sum:.5f}")
    assert lattice_sum == pytest.approx(1.0, abs=0.02)


def test_bad_kernel_name_is_an_error():
    with pytest.raises(ValueError, match=r"kernel: 'gauss'.*wendland_c2"):
        KernelKind.parse("gauss")
    with pytest.raises(ValueError, match="dim"):
        evaluate("wendland_c2", 4, np.array([0.0]), SUPPORT)
