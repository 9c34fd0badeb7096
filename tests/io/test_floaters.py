"""A run folder's film mesh (``lamella.mesh.run_mesh``): the floaters of a burst (a few rim
particles meshed apart from the film) are dropped, small meshes of patches are kept."""

import numpy as np

from lamella.mesh import drop_floaters, film_mesh, mesh_support_radius, run_mesh
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation


def _pieces(triangles, count):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = len(triangles)
    incidence = coo_matrix((np.ones(3 * t), (np.repeat(np.arange(t), 3), triangles.ravel())),
                           shape=(t, count)).tocsr()
    _, labels = connected_components(incidence @ incidence.T, directed=False)
    return np.bincount(labels)


def test_a_burst_mesh_has_no_floaters():
    scene = load_scene("bubble_burst", {"output.usd": False})
    sim = build_simulation(scene)
    sim.advance(3e-3)  # the scene's end: the rim has shed droplets and left scraps
    film, ws = sim.state, sim.workspace
    raw = film_mesh(film.positions, ws.normals, mesh_support_radius(ws.areas))
    kept = run_mesh(film.positions, ws.normals, ws.areas)
    before, after = _pieces(raw, film.count), _pieces(kept, film.count)
    print(f"pieces before {sorted(before)[:6]}..., after {sorted(after)}")
    assert (before < 8).sum() > 0  # the raw mesh has floaters here
    assert np.all((after >= 8) | (after >= 0.01 * len(kept)))
    assert len(raw) - len(kept) == before[before < 8].sum()  # only the floaters went
    assert set(map(tuple, kept.tolist())) <= set(map(tuple, raw.tolist()))


def test_a_mesh_of_small_patches_keeps_them():
    square = np.array([[0, 1, 2], [0, 2, 3]])
    patches = np.concatenate([square + 4 * k for k in range(5)])  # five 2-triangle pieces
    np.testing.assert_array_equal(drop_floaters(patches, 20), patches)
    assert len(drop_floaters(np.zeros((0, 3), dtype=np.int64), 3)) == 0
