"""Free-edge detection on a disk with a hole of radius 4 dx (dx = 0.3 mm, support 3 dx), from a
lattice and from a 0.2 dx jitter: the first moment |m| / r_c by ring, the edge weight (exactly 0
inside a lattice; on the 0.2 dx jitter a few interior particles in a thousand reach |m| / r_c
just above EDGE_LOW and get weights of a few per cent), and the edge length the traction uses,
sum of w sqrt(A) against the hole's perimeter. Prints measured values (docs/design/topology.md
quotes them)."""

import numpy as np
import pytest

from lamella import Simulation, sample
from lamella.topology.edges import EDGE_LOW, edge_moments
from lamella.topology.transitions import select_particles

SPACING, HOLE = 3e-4, 4  # m, spacings


def holed_disk(jitter):
    state = sample.disk(0.01, SPACING, jitter=jitter, seed=1)
    r = np.hypot(state.positions[:, 0], state.positions[:, 1])
    return select_particles(state, r > HOLE * SPACING)


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_edge_detection_on_a_hole(jitter):
    state = holed_disk(jitter)
    sim = Simulation(state)
    surface, f = sim.workspace.surface, sim.workspace
    moment, coverage = edge_moments(
        surface.neighbors.offsets, surface.neighbors.indices, state.positions, state.volumes,
        state.thickness, state.positions, surface.tangent1, surface.tangent2,
        surface.support_radius, 0)
    g = surface.ghosts  # the wire's ghosts complete the support at the rim
    m2, c2 = edge_moments(g.neighbors.offsets, g.neighbors.indices, g.positions, g.volumes,
                          state.thickness[g.sources], state.positions, surface.tangent1,
                          surface.tangent2, surface.support_radius, 0)
    m = np.linalg.norm(moment + m2, axis=1) / ((coverage + c2) * surface.support_radius)
    r = np.hypot(state.positions[:, 0], state.positions[:, 1]) / SPACING
    rows = {k: m[(r >= k - 0.5) & (r < k + 0.5)] for k in (4, 5, 6)}
    interior = r > 8  # up to the wire: its ghosts complete the support there
    length = float(np.sum(f.edge_weight * np.sqrt(f.areas)))
    perimeter = 2 * np.pi * HOLE * SPACING
    touched = f.edge_weight[interior] > 0.0
    print(f"\njitter {jitter} dx: |m|/r_c edge row mean {rows[4].mean():.3f} max "
          f"{rows[4].max():.3f}; next rows {rows[5].mean():.3f}, {rows[6].mean():.3f}; interior "
          f"max {m[interior].max():.4f} ({touched.sum()} of {touched.size} interior weights > 0, "
          f"largest {f.edge_weight[interior].max():.3f}); edge coverage "
          f"{np.mean((coverage + c2)[r < 4.5]):.2f}; sum w sqrt(A) / perimeter "
          f"{length / perimeter:.3f}")
    if jitter == 0.0:
        assert np.all(f.edge_weight[interior] == 0.0) and m[interior].max() < EDGE_LOW
    else:  # rare and weak inside a disordered film
        assert touched.mean() < 0.01 and f.edge_weight[interior].max() < 0.1
    assert np.mean(f.edge_weight[r < 4.5] > 0.5) > 0.8  # the edge row is an edge
    assert 0.8 < length / perimeter < 1.2
