"""Neighbour search against scipy's cKDTree, and the tangential filter against brute force."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lamella.neighbors import build_grid, query_radius, radius_neighbors, tangential_filter


def reference(points, radius, queries=None):
    queries = points if queries is None else queries
    if len(points) == 0:
        return [set() for _ in range(len(queries))]
    tree = cKDTree(points)
    return [set(row) for row in tree.query_ball_point(queries, radius)]


def as_sets(neighbors):
    return [set(neighbors.row(i).tolist()) for i in range(len(neighbors))]


def assert_same(points, radius, queries=None):
    found = radius_neighbors(points, radius, queries)
    rows = as_sets(found)
    # no duplicates: each row's length equals the size of its set
    assert np.array_equal(found.counts, [len(s) for s in rows])
    assert rows == reference(points, radius, queries)
    return found


RNG = np.random.default_rng(12345)

SHELL = RNG.normal(size=(4000, 3))
CASES = {
    "random cube": (RNG.random((3000, 3)), 0.07),
    "random anisotropic": (RNG.random((2000, 3)) * [1.0, 0.01, 1e-4], 0.03),
    "cubic lattice": (np.stack(np.meshgrid(*[np.arange(12) * 0.1] * 3), -1).reshape(-1, 3) + 1e-3,
                      0.1501),
    "sphere shell": (SHELL / np.linalg.norm(SHELL, axis=1)[:, None], 0.1),
    "duplicate points": (np.repeat(RNG.random((50, 3)), 4, axis=0), 0.2),
    "all in one cell": (RNG.random((300, 3)) * 1e-3, 0.5),
    "far apart": (np.concatenate([RNG.random((200, 3)), RNG.random((200, 3)) + 1e6]), 0.15),
    "radius larger than the cloud": (RNG.random((100, 3)), 10.0),
    "negative coordinates": (RNG.normal(size=(1000, 3)) * 100.0, 20.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_matches_ckdtree(name):
    points, radius = CASES[name]
    assert_same(points, radius)


def test_empty_and_single_point():
    empty = radius_neighbors(np.zeros((0, 3)), 1.0)
    assert len(empty) == 0 and empty.indices.size == 0
    single = assert_same(np.array([[1.0, 2.0, 3.0]]), 0.5)
    assert single.row(0).tolist() == [0]
    none_found = radius_neighbors(np.zeros((0, 3)), 1.0, queries=np.ones((3, 3)))
    assert none_found.counts.tolist() == [0, 0, 0]


def test_separate_queries_match_ckdtree():
    points = RNG.random((2000, 3))
    queries = RNG.random((500, 3)) * 1.4 - 0.2  # some outside the points' box
    assert_same(points, 0.08, queries)


def test_query_radius_below_the_cell_size():
    points = RNG.random((1500, 3))
    grid = build_grid(points, 0.1)
    found = query_radius(grid, points, 0.06)
    assert as_sets(found) == reference(points, 0.06)


@pytest.mark.parametrize(
    ("points", "radius", "message"),
    [
        (np.zeros((3, 2)), 1.0, r"points: shape \(3, 2\)"),
        (np.array([[0.0, np.nan, 0.0]]), 1.0, "points: non-finite"),
        (np.zeros((3, 3)), 0.0, "radius: 0.0"),
        (np.zeros((3, 3)), -1.0, "radius: -1.0"),
        (np.zeros((3, 3)), float("inf"), "radius: inf"),
        (np.array([[0.0, 0, 0], [1e300, 0, 0]]), 1e-10, "radius: .* too small"),
    ],
)
def test_bad_input_is_a_value_error(points, radius, message):
    with pytest.raises(ValueError, match=message):
        radius_neighbors(points, radius)


def test_query_radius_above_the_cell_size_is_an_error():
    grid = build_grid(RNG.random((10, 3)), 0.1)
    with pytest.raises(ValueError, match="exceeds the grid's cell size"):
        query_radius(grid, RNG.random((2, 3)), 0.2)


def test_tangential_filter_matches_brute_force():
    # two parallel sheets 0.05 apart, normals +z and -z, plus a tilted sheet
    count = 600
    xy = RNG.random((count, 2))
    lower = np.column_stack([xy, np.zeros(count)])
    upper = np.column_stack([RNG.random((count, 2)), np.full(count, 0.05)])
    tilted = RNG.random((count, 3)) * [1, 1, 0] + [0, 0, 0.02]
    tilted[:, 2] += 0.3 * tilted[:, 0]
    points = np.concatenate([lower, upper, tilted])
    normals = np.concatenate([
        np.tile([0.0, 0.0, 1.0], (count, 1)),
        np.tile([0.0, 0.0, -1.0], (count, 1)),
        np.tile(np.array([-0.3, 0.0, 1.0]) / np.hypot(0.3, 1.0), (count, 1)),
    ])
    radius, angle = 0.08, np.radians(10.0)
    candidates = radius_neighbors(points, radius)
    kept = as_sets(tangential_filter(candidates, points, normals, radius, angle))
    within = reference(points, radius)
    for i in range(len(points)):
        offsets = points - points[i]
        projected = offsets - np.outer(offsets @ normals[i], normals[i])
        expected = {
            j for j in within[i] if j == i or (
                normals[i] @ normals[j] >= np.cos(angle)
                and np.linalg.norm(projected[j]) <= radius
            )
        }
        assert kept[i] == expected
    # the sheets with opposite normals never mix
    assert all(j < count for i in range(count) for j in kept[i])
    # symmetric lists: j lists i whenever i lists j
    assert all(i in kept[j] for i in range(len(points)) for j in kept[i])


def test_tangential_filter_bad_angle():
    points = RNG.random((5, 3))
    nbrs = radius_neighbors(points, 0.5)
    with pytest.raises(ValueError, match="max_normal_angle"):
        tangential_filter(nbrs, points, np.tile([0, 0, 1.0], (5, 1)), 0.5, 0.0)


def test_rows_are_in_index_order():
    points, radius = CASES["random cube"]
    found = radius_neighbors(points, radius)
    assert all((np.diff(found.row(i)) > 0).all() for i in range(len(found)))


def _fresh(points, radius):
    from lamella.neighbors import self_neighbors

    return self_neighbors(build_grid(points, radius))


def _assert_identical(a, b):
    assert np.array_equal(a.offsets, b.offsets) and np.array_equal(a.indices, b.indices)


def test_neighbor_cache_gives_a_fresh_search_lists():
    """Reused while no point has moved half the skin, renumbered when points are removed,
    searched anew when one moved farther or a new one came: the lists are a fresh search's,
    array for array."""
    from lamella.neighbors import NeighborCache

    rng = np.random.default_rng(3)
    points, radius = RNG.random((3000, 3)), 0.07
    ids = np.arange(points.shape[0]) + 10
    cache = NeighborCache(skin=0.2)
    _assert_identical(cache.neighbors(points, ids, radius), _fresh(points, radius))
    for _ in range(3):  # moves of up to 0.09 radius: within half the skin (0.1 radius)
        moved = points + rng.uniform(-1, 1, points.shape) * 0.09 * radius / np.sqrt(3)
        _assert_identical(cache.neighbors(moved, ids, radius), _fresh(moved, radius))
    assert (cache.searches, cache.subsets, cache.reuses) == (1, 0, 3)
    keep = rng.random(points.shape[0]) > 0.3  # a conversion removes some particles
    _assert_identical(cache.neighbors(moved[keep], ids[keep], radius),
                      _fresh(moved[keep], radius))
    assert (cache.searches, cache.subsets) == (1, 1)
    added = np.vstack([moved[keep], [[0.5, 0.5, 0.5]]])  # an inserted particle
    added_ids = np.append(ids[keep], ids.max() + 1)
    _assert_identical(cache.neighbors(added, added_ids, radius), _fresh(added, radius))
    assert cache.searches == 2
    far = added.copy()
    far[0] += 0.11 * radius  # beyond half the skin
    _assert_identical(cache.neighbors(far, added_ids, radius), _fresh(far, radius))
    assert cache.searches == 3


def test_neighbor_cache_searches_again_before_a_pair_can_be_missed():
    """Two points 1.25 radius apart, each moving 0.14 radius towards the other (more than half
    of a 0.2 skin): they end up 0.97 radius apart and must be neighbours."""
    from lamella.neighbors import NeighborCache

    radius = 1.0
    start = np.array([[0.0, 0.0, 0.0], [1.25, 0.0, 0.0], [5.0, 5.0, 5.0]])
    cache = NeighborCache(skin=0.2)
    assert cache.neighbors(start, np.arange(3), radius).row(0).tolist() == [0]
    end = start + np.array([[0.14, 0, 0], [-0.14, 0, 0], [0, 0, 0]])
    assert cache.neighbors(end, np.arange(3), radius).row(0).tolist() == [0, 1]
    assert cache.searches == 2


def test_neighbor_cache_bad_skin():
    from lamella.neighbors import NeighborCache

    with pytest.raises(ValueError, match=r"^skin:"):
        NeighborCache(skin=-0.1)
