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
where the pair form pushes outward instead of pulling in. Let U_i be the pair form's
acceleration of i when i and its film neighbours all have the pressure 1
(``physics.marangoni.pair_pressure_acceleration`` on the rows near edges only, without mirror
ghosts): 0 inside a lattice, and on a free edge the kernel's missing support, pointing out of
the film, whose sum over a column across the edge band is one edge length per unit pressure
whatever the band's width and the particles' sizes (the pair form's total on a region is the
integral of the pressure over its boundary). The traction put back (``edge_traction``),

    a_i = omega_i (-P_i U_i + 2 gamma_i max(-U_i . n_i, 0) n_i),

removes the pair form's push of i's own pressure and pulls with i's tension 2 gamma_i over the
same edge length, along n_i, the unit first moment m_i / |m_i| (``Workspace.inward``, into
the film): the stress of the edge particle becomes its physical 2 gamma_i, and the pull is
smooth where U_i carries the disorder of a jittered film (-2 gamma_i U_i itself would be a
tensile pair force, which clumps particles). omega_i is
the edge weight dilated over the support (the largest w_j among i's neighbours, i included),
so that every row of a rim the edge band spans gets its whole correction: a rim that has
gathered liquid is 3-4 spacings wide, and with w_i alone, or with a pull 2 gamma_i sqrt(A_i)
per particle, the pull summed to 1.2-1.4 times the physical 2 gamma per length (issue #12 item
4, docs/design/dynamics.md). On a film without wires the total force sum_i m_i a_i is then
removed, shared by the particles in proportion to omega_i m_i, so that momentum is conserved
exactly (the continuous traction integrates to zero around every closed edge); a film on wires
passes its tension to them, and keeps the traction as it is.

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

from lamella.backends.numba.edges import (
    dilated_max,
    edge_moments,
    shock_viscosity_acceleration,
)
from lamella.backends.numba.fields import row_lengths

__all__ = ["EDGE_HIGH", "EDGE_LOW", "dilated", "edge_moments", "edge_traction", "edge_weight",
           "shock_viscosity_acceleration"]

EDGE_LOW = 0.04
"""|m_i| below which a particle is interior (w = 0): a lattice's interior is at 2e-4, a 0.2 dx
jittered one at most 0.045 (a few particles in a thousand above this)."""
EDGE_HIGH = 0.10
"""|m_i| above which a particle is an edge particle (w = 1)."""


def edge_weight(moment: np.ndarray, coverage: np.ndarray, support_radius: float,
                length: np.ndarray | None = None) -> np.ndarray:
    """(N,) edge weight in [0, 1] from the raw moment and coverage of ``edge_moments``
    (``length``: the moment's row lengths, if the caller has them)."""
    if length is None:
        length = row_lengths(moment)
    m = length / (np.maximum(coverage, 1e-300) * support_radius)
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


def dilated(offsets: np.ndarray, indices: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """(N,) the largest ``weight`` over each particle's CSR neighbour list and itself."""
    return dilated_max(offsets, indices, weight)


def edge_traction(omega: np.ndarray, unit_push: np.ndarray, inward: np.ndarray,
                  pressure: np.ndarray,
                  tension: np.ndarray, thickness: np.ndarray, areas: np.ndarray,
                  density: float, conserve: bool = True) -> np.ndarray:
    """(N, 3) accelerations of the free-edge tension, m/s^2 (see the module docstring):
    a_i = omega_i (-P_i U_i + 2 gamma_i max(-U_i . n_i, 0) n_i); with ``conserve``, then
    a_i -= omega_i F / sum_k omega_k m_k, F = sum_k m_k a_k and m_k = rho h_k A_k, so that the
    total force is zero.

    Args: omega (N,) the dilated edge weight, -; unit_push (N, 3) U, the pair form's
    acceleration of i were i and its neighbours all at the pressure 1 N/m, m/s^2 per N/m;
    inward (N, 3) n, unit directions into the film; pressure (N,) P, N/m; tension (N,), N/m;
    thickness (N,), m; areas (N,), m^2; density: rho, kg/m^3; conserve: remove the total (a
    film held by wires passes it to them instead).
    """
    length = np.maximum(-(unit_push * inward).sum(axis=1), 0.0)
    acc = (omega[:, None] * (-pressure[:, None] * unit_push
                             + (2.0 * tension * length)[:, None] * inward))
    if not conserve:
        return acc
    mass = density * thickness * areas
    carrier = omega * mass
    total = (mass[:, None] * acc).sum(axis=0)
    acc -= omega[:, None] * (total / carrier.sum())[None, :]
    return acc
