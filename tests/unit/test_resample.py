"""Resampling: splits where the film is stretched, merges where it is crowded, conserves volume,
surfactant and momentum exactly, never touches wire particles, respects the budget."""

import numpy as np
import pytest

from lamella import PointSurface, PolygonRim, sample, with_concentration
from lamella.state import ParticleFlag
from lamella.topology import ResampleBudgetError, resample

SPACING = 5e-4  # m


def film(seed=0):
    state = with_concentration(sample.square(0.01, SPACING, 5e-7, seed=seed, jitter=0.2), 4.1e-6)
    rng = np.random.default_rng(seed)
    state.velocities[:] = rng.normal(scale=0.01, size=state.velocities.shape)
    state.surfactant_amount *= 1 + 0.3 * rng.random(state.count)
    return state


def totals(state):
    return (state.volumes.sum(), state.surfactant_amount.sum(),
            (state.volumes[:, None] * state.velocities).sum(axis=0))


def assert_conserved(before, after):
    v0, s0, p0 = totals(before)
    v1, s1, p1 = totals(after)
    assert abs(v1 / v0 - 1) < 1e-12 and abs(s1 / s0 - 1) < 1e-12
    scale = np.sum(before.volumes * np.linalg.norm(before.velocities, axis=1))
    assert np.abs(p1 - p0).max() < 1e-12 * scale


def test_stretched_film_gets_particles_and_conserves():
    state = film()
    stretched = state.copy()
    stretched.positions[:, :2] *= 1.8  # every area x 3.24: spacing 1.8x the target
    stretched.rims = (PolygonRim(state.rims[0].vertices * [1.8, 1.8, 1.0]),)
    areas = PointSurface(stretched, 3 * 1.8 * SPACING).areas
    result = resample(stretched, areas, SPACING)
    free = ~state.has_flag(ParticleFlag.RIM)
    assert result.inserted > 0.8 * free.sum() and result.merged == 0
    assert result.state.count == state.count + result.inserted
    assert_conserved(stretched, result.state)
    # wire particles are untouched and kept
    rim = np.flatnonzero(state.has_flag(ParticleFlag.RIM))
    kept = {int(o) for o in result.origin if o >= 0}
    assert set(rim.tolist()) <= kept
    new_rim = result.state.has_flag(ParticleFlag.RIM)
    assert new_rim.sum() == rim.size
    assert np.array_equal(np.sort(result.state.positions[new_rim], axis=0),
                          np.sort(stretched.positions[rim], axis=0))
    # the new particles are spaced closer to the target
    after = PointSurface(result.state, 3 * SPACING).areas
    assert np.median(np.sqrt(after)) < np.median(np.sqrt(areas))


def test_crowded_film_merges_pairs_and_conserves():
    state = film(1)
    free = np.flatnonzero(~state.has_flag(ParticleFlag.RIM))
    crowded = state.copy()
    movers, targets = free[0:-1:14], free[7::14][: len(free[0:-1:14])]
    movers = movers[: len(targets)]
    crowded.positions[movers] = crowded.positions[targets] + [1e-5, 0.0, 0.0]
    result = resample(crowded, PointSurface(crowded).areas, SPACING)
    assert result.merged >= len(movers)
    assert result.state.count == state.count - result.merged + result.inserted
    assert_conserved(crowded, result.state)
    i, j = result.merged_pairs.T
    assert np.all(np.linalg.norm(crowded.positions[i] - crowded.positions[j], axis=1)
                  < 0.4 * SPACING)
    assert len(np.unique(result.merged_pairs)) == result.merged_pairs.size  # disjoint pairs


def test_budget_and_bad_input():
    state = film()
    stretched = state.copy()
    stretched.positions[:, :2] *= 2.0
    stretched.rims = ()
    areas = PointSurface(stretched, 6 * SPACING).areas
    with pytest.raises(ResampleBudgetError, match="budget of 100"):
        resample(stretched, areas, SPACING, max_particles=100)
    with pytest.raises(ValueError, match="spacing"):
        resample(stretched, areas, 0.0)
    with pytest.raises(ValueError, match="split_factor"):
        resample(stretched, areas, SPACING, split_factor=0.9)
    with pytest.raises(ValueError, match="areas"):
        resample(stretched, areas[:-1], SPACING)


def test_regular_film_is_left_alone():
    state = with_concentration(sample.square(0.01, SPACING, 5e-7), 4.1e-6)
    result = resample(state, PointSurface(state).areas, SPACING)
    assert result.inserted == result.merged == 0
    assert np.array_equal(result.state.positions, state.positions)
