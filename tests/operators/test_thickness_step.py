"""A thickness step (particles of unequal volume at one spacing: the Rayleigh-Taylor films) is
not smoothed into the areas, concentrations and tensions (issue #12, item 7): the number-density
thickness h_i = V_i sum_j W_ij keeps each particle's own thickness, and a uniform 2-D pressure
pushes nothing across the step. With h = sum_j V_j W_ij (before) the particles within two
spacings of the step read thicknesses up to 26 % off and tensions of 0.0307 (thick side) and
0.0287 N/m (thin side)."""

import numpy as np

from lamella.scene import load_scene
from lamella.scene.builders import build_simulation


def test_tension_is_continuous_across_a_thickness_step():
    sim = build_simulation(load_scene("rayleigh_taylor_square", {"geometry.jitter": 0.0,
                                                                  "solver.relax_time": 0.0}))
    ws, film = sim.workspace, sim.state
    z = film.positions[:, 2]
    thick = film.volumes > 1.5 * film.volumes.min()
    near = (np.abs(z) < 2 * sim.spacing) & ~ws.wire
    upper, lower = ws.surface_tension[near & thick], ws.surface_tension[near & ~thick]
    expected = film.thickness  # the sampled thickness of each particle
    error = np.abs(ws.thickness[near] / expected[near] - 1.0).max()
    print(f"\nthickness step 1 um over 500 nm: tension next to the step {upper.mean():.5f} "
          f"(thick side) and {lower.mean():.5f} N/m (thin side); thickness against the "
          f"sampled one: max {error:.2%} off (the lattice bias is +0.5 %)")
    assert abs(upper.mean() - lower.mean()) < 1e-4
    assert error < 0.01
