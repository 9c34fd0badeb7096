"""The step's per-particle reductions (``backends/numba/fields.py``, ``edges.dilated_max``) give
the bits of the NumPy expressions they replaced, on rows of every magnitude, by their serial and
their parallel kernels (``PARALLEL_MIN`` rows and more)."""

from __future__ import annotations

import numpy as np
import pytest

from lamella.backends.numba.edges import dilated_max
from lamella.backends.numba.fields import (
    PARALLEL_MIN,
    all_finite,
    largest_distance2,
    row_lengths,
)

SIZES = pytest.mark.parametrize("count", [20_011, PARALLEL_MIN + 17])


def _vectors(count: int = 20_011, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, 3)) * 10.0 ** rng.uniform(-9, 3, size=(count, 1))


@SIZES
def test_row_lengths_are_numpys_bit_for_bit(count):
    v = _vectors(count)
    assert np.array_equal(row_lengths(v), np.sqrt((v**2).sum(axis=1)))
    assert np.array_equal(row_lengths(v), np.linalg.norm(v, axis=1))
    assert np.array_equal(row_lengths(v[::2]), np.linalg.norm(v[::2], axis=1))  # strided


@SIZES
def test_all_finite_finds_one_bad_value_anywhere(count):
    v = _vectors(count)
    assert all_finite(v) and all_finite(v[:, 0].copy()) and all_finite(np.empty((0, 3)))
    for bad in (np.nan, np.inf, -np.inf):
        for where in ((0, 0), (7_001, 2), (v.shape[0] - 1, 1)):
            w = v.copy()
            w[where] = bad
            assert not all_finite(w)


@SIZES
def test_largest_distance_follows_the_origin_of_each_point(count):
    rng = np.random.default_rng(2)
    v = _vectors(count)
    reference = v + rng.normal(size=v.shape) * 1e-3
    origin = rng.permutation(v.shape[0])
    expected = ((v - reference[origin]) ** 2).sum(axis=1).max()
    assert largest_distance2(v, reference, origin) == expected
    assert largest_distance2(v[:0], reference, origin[:0]) == 0.0


def test_dilated_max_is_the_largest_weight_over_a_row_and_itself():
    rng = np.random.default_rng(3)
    n = 5_000
    counts = rng.integers(0, 30, size=n)
    counts[::97] = 0  # rows without neighbours keep their own weight
    offsets = np.concatenate([[0], np.cumsum(counts)])
    indices = rng.integers(0, n, size=offsets[-1]).astype(np.int32)
    weight = np.where(rng.random(n) < 0.1, rng.random(n), 0.0)
    expected = np.array([max([weight[i], *weight[indices[offsets[i]:offsets[i + 1]]]])
                         for i in range(n)])
    assert np.array_equal(dilated_max(offsets, indices, weight), expected)
