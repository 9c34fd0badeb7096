"""Free film edges: where a particle's kernel support is incomplete, and the tension they feel.

Detection (PHYSICS.md 3c): the first moment of the neighbour distribution with area weights,

    m_i = sum_j A_j W_ij (x_j - x_i)_t / (r_c sum_j A_j W_ij),     A_j = V_j / h_j,

is ~0 inside a film (lattice or disordered) and grows where the support is cut off by a free
edge; the rims' mirror ghosts complete the support at wires, so a film on a wire has no edge
there. The coverage c_i = sum_j A_j W_ij is ~1 inside and falls towards 1/2 on the edge line
(0.79 on the edge row of particles, docs/design/topology.md).

The edge weight w_i = smoothstep((|m_i| - EDGE_LOW) / (EDGE_HIGH - EDGE_LOW)) is exactly 0
inside a lattice or a mildly disordered film, so nothing below acts on a film without free
edges; on a 0.2 dx jitter a few interior particles in a thousand get weights of a few per cent
(tests/operators/test_edges.py).

Edge tension (docs/design/topology.md): the film's tangential force is the pair form of the 2-D
pressure P = 2 (gamma_max - gamma) + p_b (``terms.marangoni``): the real stress 2 gamma minus
the uniform 2 gamma_max + p_b, which has no force inside a film but a wrong one on a free edge,
where the pair form pushes outward instead of pulling in. The traction put back on edge
particles (``edge_traction``),

    a_i = w_i (-P_i U_i + 2 gamma_i n_i / (rho h_i sqrt(A_i))),

cancels the pair form's push of i's own pressure and pulls with the edge's tension instead.
U_i is the pair form's acceleration of i when i and its film neighbours all have the pressure 1
(``physics.marangoni.pair_pressure_acceleration`` on the rows of edge particles only, without
mirror ghosts), n_i the unit first moment m_i / |m_i| (``Workspace.inward``, into the film),
and sqrt(A_i) the edge length particle i holds, so that the pull on a particle of mass
rho h_i A_i is 2 gamma_i sqrt(A_i). On a film without wires the total force sum_i m_i a_i is
then removed, shared by the edge particles in proportion to w_i m_i, so that momentum is
conserved exactly (the continuous traction integrates to zero around every closed edge); a film
on wires passes its tension to them, and keeps the traction as it is.

The retracting rim is a shock (it outruns the Marangoni waves), so approaching pairs in the edge
band feel Monaghan's artificial viscosity with signal speed sqrt(2 gamma_max / (rho h)) and
strength ``shock_viscosity`` (PHYSICS.md 3c: alpha = 1 worked), as a symmetric pair force.

Units: gamma (``surface_tension``) and P in N/m, rho in kg/m^3, h (``thickness``) in m, A in
m^2, r_c (``support_radius``) in m, accelerations in m/s^2. The Numba kernels ``edge_moments``
and ``shock_viscosity_acceleration`` live in ``lamella.backends.numba.edges`` and are
re-exported here; the edge weight and traction are NumPy.
"""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.edges import edge_moments, shock_viscosity_acceleration

__all__ = ["EDGE_HIGH", "EDGE_LOW", "edge_moments", "edge_weight", "shock_viscosity_acceleration"]

EDGE_LOW = 0.04
"""|m_i| below which a particle is interior (w = 0): a lattice's interior is at 2e-4, a 0.2 dx
jittered one at most 0.045 (a few particles in a thousand above this)."""
EDGE_HIGH = 0.10
"""|m_i| above which a particle is an edge particle (w = 1)."""


def edge_weight(moment: np.ndarray, coverage: np.ndarray, support_radius: float) -> np.ndarray:
    """(N,) edge weight in [0, 1] from the raw moment and coverage of ``edge_moments``."""
    m = np.sqrt((moment**2).sum(axis=1)) / (np.maximum(coverage, 1e-300) * support_radius)
    t = np.clip((m - EDGE_LOW) / (EDGE_HIGH - EDGE_LOW), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def rows_subset(offsets: np.ndarray, indices: np.ndarray, rows: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """The CSR lists of ``rows`` only (offsets and indices into the same sources)."""
    counts = offsets[rows + 1] - offsets[rows]
    sub_offsets = np.zeros(rows.size + 1, dtype=offsets.dtype)
    np.cumsum(counts, out=sub_offsets[1:])
    starts = np.repeat(offsets[rows] - sub_offsets[:-1], counts)
    return sub_offsets, indices[np.arange(sub_offsets[-1]) + starts]


def edge_traction(weight: np.ndarray, inward: np.ndarray, push: np.ndarray,
                  tension: np.ndarray, thickness: np.ndarray, areas: np.ndarray,
                  density: float, conserve: bool = True) -> np.ndarray:
    """(N, 3) accelerations of the free-edge tension, m/s^2 (see the module docstring):
    a_i = w_i (-push_i + 2 gamma_i n_i / (rho h_i sqrt(A_i))), the edge length of particle i
    taken as sqrt(A_i); with ``conserve``, then a_i -= w_i F / sum_k w_k m_k, F = sum_k m_k a_k
    and m_k = rho h_k A_k, so that the total force is zero.

    Args: weight (N,) w, -; inward (N, 3) n, unit directions into the film; push (N, 3): P_i U_i,
    the pair form's acceleration of i were i and its neighbours all at i's pressure P_i, m/s^2;
    tension (N,), N/m; thickness (N,), m; areas (N,), m^2; density: rho, kg/m^3; conserve:
    remove the total (a film held by wires passes it to them instead).
    """
    acc = weight[:, None] * (-push + (2.0 * tension / (density * thickness * np.sqrt(areas)))
                             [:, None] * inward)
    if not conserve:
        return acc
    mass = density * thickness * areas
    carrier = weight * mass
    total = (mass[:, None] * acc).sum(axis=0)
    acc -= weight[:, None] * (total / carrier.sum())[None, :]
    return acc
