"""Free film edges: where a particle's kernel support is incomplete, and the tension they feel.

Detection (PHYSICS.md 3c): the first moment of the neighbour distribution with area weights,

    m_i = sum_j A_j W_ij (x_j - x_i)_t / (r_c sum_j A_j W_ij),     A_j = V_j / h_j,

is ~0 inside a film (lattice or disordered) and grows where the support is cut off by a free
edge; the rims' mirror ghosts complete the support at wires, so a film on a wire has no edge
there. The coverage c_i = sum_j A_j W_ij is ~1 inside and ~1/2 on an edge.

The edge weight w_i = smoothstep((|m_i| - EDGE_LOW) / (EDGE_HIGH - EDGE_LOW)) is exactly 0
inside a lattice or a mildly disordered film, so nothing below acts on a film without free
edges; on a 0.2 dx jitter a few interior particles in a thousand get weights of a few per cent
(tests/operators/test_edges.py).

Edge tension (docs/design/topology.md): the film's tangential force is the pair form of the 2-D
pressure P = 2 (gamma_max - gamma) + p_b (``physics.marangoni``): the real stress 2 gamma minus
the uniform 2 gamma_max + p_b, which has no force inside a film but a wrong one on a free edge,
where the pair form pushes outward with about 2 P per length (the symmetric form counts an edge
twice). The traction put back on edge particles,

    a_i = w_i (sigma_i / (rho h_i^2)) sum_j V_j grad_w_ij,     sigma_i = 2 gamma_i + 2 P_i,

(sum_j V_j grad_w_ij = grad of the raw thickness sum, pointing into the film) makes the net
force per edge length 2 gamma_i, pulling into the film. Its sum over the edge particles is
removed (mass-weighted, edge particles only) so that the total momentum of a film without wires
is conserved exactly (the continuous traction integrates to zero around every closed edge); a
film on wires passes its tension to them, and keeps the traction as it is.

The retracting rim is a shock (it outruns the Marangoni waves), so approaching pairs in the edge
band feel Monaghan's artificial viscosity with signal speed sqrt(2 gamma_max / (rho h)) and
strength ``shock_viscosity`` (PHYSICS.md 3c: alpha = 1 worked), as a symmetric pair force.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lamella.kernels import kernel_gradient, kernel_value

__all__ = ["EDGE_HIGH", "EDGE_LOW", "edge_moments", "edge_weight", "shock_viscosity_acceleration"]

EDGE_LOW = 0.04
"""|m_i| below which a particle is interior (w = 0): a lattice's interior is at 2e-4, a 0.2 dx
jittered one at most 0.045 (a few particles in a thousand above this)."""
EDGE_HIGH = 0.10
"""|m_i| above which a particle is an edge particle (w = 1)."""


@njit(cache=True, parallel=True)
def edge_moments(offsets, indices, source_positions, source_volumes, source_thickness,
                 positions, tangent1, tangent2, support_radius, kind):
    """Raw sums over each particle's sources (CSR rows): (N, 3) sum_j A_j W_ij (x_j - x_i)_t,
    m^3 (the area-weighted first moment, world frame), and (N,) the coverage
    sum_j A_j W_ij, -.

    Args: offsets, indices: CSR source lists; source_positions (M, 3), m; source_volumes (M,),
    m^3; source_thickness (M,), m (A_j = V_j / h_j); positions (N, 3), m; tangent1, tangent2
    (N, 3); support_radius, m; kind: kernel code.
    """
    n = positions.shape[0]
    moment = np.zeros((n, 3))
    coverage = np.zeros(n)
    for i in prange(n):
        mu = 0.0
        mv = 0.0
        c = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            ex = source_positions[j, 0] - positions[i, 0]
            ey = source_positions[j, 1] - positions[i, 1]
            ez = source_positions[j, 2] - positions[i, 2]
            u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
            v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
            aw = source_volumes[j] / source_thickness[j] * kernel_value(
                kind, 2, math.sqrt(u * u + v * v), support_radius)
            c += aw
            mu += aw * u
            mv += aw * v
        coverage[i] = c
        for d in range(3):
            moment[i, d] = mu * tangent1[i, d] + mv * tangent2[i, d]
    return moment, coverage


def edge_weight(moment: np.ndarray, coverage: np.ndarray, support_radius: float) -> np.ndarray:
    """(N,) edge weight in [0, 1] from the raw moment and coverage of ``edge_moments``."""
    m = np.sqrt((moment**2).sum(axis=1)) / (np.maximum(coverage, 1e-300) * support_radius)
    t = np.clip((m - EDGE_LOW) / (EDGE_HIGH - EDGE_LOW), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


@njit(cache=True, parallel=True)
def shock_viscosity_acceleration(offsets, indices, positions, velocities, tangent1, tangent2,
                                 volumes, thickness, weight, signal_speed, alpha,
                                 smoothing_length, support_radius, kind):
    """Monaghan's artificial viscosity between approaching pairs, scaled by the pairs' mean
    edge weight, (N, 3) tangential accelerations, m/s^2 (symmetric: momentum-conserving).

        a_i = sum_j (w_i + w_j)/2 V_j alpha c_ij mu_ij / h_ij grad_w_ij,
        mu_ij = l (v_ij . x_ij) / (r^2 + 0.01 l^2) < 0,

    c_ij and h_ij the pair means of ``signal_speed`` (m/s) and ``thickness`` (m), l the
    smoothing length (m).
    """
    n = positions.shape[0]
    out = np.zeros((n, 3))
    ell2 = smoothing_length * smoothing_length
    for i in prange(n):
        if weight[i] <= 0.0:
            has = False
            for k in range(offsets[i], offsets[i + 1]):
                if weight[indices[k]] > 0.0:
                    has = True
                    break
            if not has:
                continue
        ax = 0.0
        ay = 0.0
        az = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            wij = 0.5 * (weight[i] + weight[j])
            if wij <= 0.0 or j == i:
                continue
            ex = positions[i, 0] - positions[j, 0]
            ey = positions[i, 1] - positions[j, 1]
            ez = positions[i, 2] - positions[j, 2]
            u = ex * tangent1[i, 0] + ey * tangent1[i, 1] + ez * tangent1[i, 2]
            v = ex * tangent2[i, 0] + ey * tangent2[i, 1] + ez * tangent2[i, 2]
            r2 = u * u + v * v
            if r2 <= 0.0:
                continue
            dvx = velocities[i, 0] - velocities[j, 0]
            dvy = velocities[i, 1] - velocities[j, 1]
            dvz = velocities[i, 2] - velocities[j, 2]
            du = dvx * tangent1[i, 0] + dvy * tangent1[i, 1] + dvz * tangent1[i, 2]
            dv = dvx * tangent2[i, 0] + dvy * tangent2[i, 1] + dvz * tangent2[i, 2]
            approach = du * u + dv * v
            if approach >= 0.0:
                continue
            r = math.sqrt(r2)
            mu = smoothing_length * approach / (r2 + 0.01 * ell2)
            c = 0.5 * (signal_speed[i] + signal_speed[j])
            h = 0.5 * (thickness[i] + thickness[j])
            f = -kernel_gradient(kind, 2, r, support_radius) / r  # grad_w_ij = f (x_j - x_i)
            s = wij * volumes[j] * alpha * c * mu / h * f
            # (x_j - x_i) = -(u, v) in i's tangent frame
            gu = -u * s
            gv = -v * s
            ax += gu * tangent1[i, 0] + gv * tangent2[i, 0]
            ay += gu * tangent1[i, 1] + gv * tangent2[i, 1]
            az += gu * tangent1[i, 2] + gv * tangent2[i, 2]
        out[i, 0] = ax
        out[i, 1] = ay
        out[i, 2] = az
    return out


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
    w_i (-push_i + 2 gamma_i n_i / (rho h_i sqrt(A_i))), the edge length of particle i taken
    as sqrt(A_i), with the mass-weighted total removed over the edge particles.

    Args: weight (N,), -; inward (N, 3) unit directions into the film; push (N, 3): the pair
    form's acceleration from the uniform part of its pressure, m/s^2; tension (N,), N/m;
    thickness (N,), m; areas (N,), m^2; density: rho, kg/m^3; conserve: remove the total (a
    film held by wires passes it to them instead).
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
