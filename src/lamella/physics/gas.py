"""Enclosed gas of closed films (bubbles): p V = const (isothermal) or p V^k = const (adiabatic),
with the pressure advanced implicitly.

Gas volume from the surface's geometry (issue #12, item 3), not from the particles' areas: a
triangle mesh whose vertices are the gas's particles (``lamella.mesh.film_mesh``), its volume by
the divergence theorem about a point c, plus the cap between each flat triangle and the curved
film (for a surface whose second fundamental form is K, the quadratic interpolation error gives
(A_T / 24) sum_edges e . K e; with K taken as kappa / 2 at the edge's ends, exact on a sphere):

    V = sum_T (a - c) x (b - c) . (d - c) / 6
      + sum_T (A_T / 24) sum_edges (kappa_p + kappa_q) |e|^2 / 4.

Measured on R = 1.2 cm spheres with the fitted curvature (``pytest -s
tests/unit/test_physics_terms.py -k mesh``): the mesh volume with caps is 5.4e-6 (R/dx = 15)
and 7e-7 (R/dx = 25) above 4/3 pi R^3 and moves by 1.2e-7 between a lattice and a 0.2 dx
jitter; the SPH quadrature (1/3) sum_i A_i (x_i - c) . n_i with A_i = V_i / h_i is 0.6-0.8 %
low and moves by 5e-3 (its areas carry the arrangement's thickness bias), and a gas that stiff
turns 1e-5 of volume into about 1 Pa.

The mesh's connectivity is kept between re-meshings (every ``REMESH_STEPS`` steps, and after
a topology change), so V is a smooth function of the positions; at a re-meshing the new mesh's
volume at the same positions differs by the triangulation's change, which ``volume_offset``
absorbs so that V stays continuous. A mesh with holes is refused (the old one is kept; without
one, the SPH quadrature is used). A film closed by a plane wall (a half bubble) encloses the
right volume when c lies on the wall: the wall adds (x - c) . n = 0. The excess pressure q =
p_in - p_out pushes each particle along its normal with the force q A_i n_i.

Implicit step (PHYSICS.md 3b: an explicit gas caps dt near 1.4e-5 s at any resolution). With
the leapfrog step (``stages.integrate``), v' = v + dt_k (a + q A n / m) and x' = x + dt v',
dt_k = (dt_last + dt) / 2, so the volume after the step, linearised exactly as
dV = sum_i A_i (x'_i - x_i) . n_i, is V(q) = V* + K q with
V* = V + dt sum_i A_i (v_i + dt_k a_i) . n_i and K = dt dt_k sum_i A_i^2 / m_i (m_i the normal
inertia: film plus added air mass). The state law (p_out + q) V(q)^k = C is solved for q: in
closed form for k = 1, by Newton's method otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from lamella._validate import positive
from lamella.backends.numba.gas import mesh_area_sums, mesh_volume_sums
from lamella.mesh import film_mesh, mesh_boundary_edges

__all__ = ["REMESH_STEPS", "EnclosedGas", "gas_volume", "mesh_area", "mesh_volume"]

REMESH_STEPS = 32
"""Steps between re-meshings of a gas's film (at steps that are multiples of it)."""

ATMOSPHERE = 101_325.0  # Pa


def gas_volume(positions: np.ndarray, normals: np.ndarray, areas: np.ndarray,
               reference: np.ndarray | None = None) -> float:
    """Volume enclosed by a closed film, m^3 (positive with outward normals), by the divergence
    theorem about ``reference`` (m; default the particles' centroid). A film closed by a plane
    wall (a half bubble) encloses the right volume when the reference lies on the wall: the wall
    adds (x - c) . n = 0."""
    centre = positions.mean(axis=0) if reference is None else reference
    return float(np.einsum("ij,ij->i", positions - centre, normals) @ areas / 3.0)


def mesh_volume(positions: np.ndarray, curvature: np.ndarray, triangles: np.ndarray,
                reference: np.ndarray | None = None) -> float:
    """Volume enclosed by the triangle mesh ``triangles`` (T, 3) of ``positions`` (N, 3), m,
    plus the caps of the curved film above the triangles from the mean curvature ``curvature``
    (N,), 1/m (see the module docstring), m^3; about ``reference`` (default the centroid)."""
    centre = positions.mean(axis=0) if reference is None else reference
    flat, caps = mesh_volume_sums(np.ascontiguousarray(positions, dtype=np.float64),
                                  np.ascontiguousarray(curvature, dtype=np.float64),
                                  np.ascontiguousarray(triangles, dtype=np.int64),
                                  np.ascontiguousarray(centre, dtype=np.float64))
    return flat / 6.0 + caps / 96.0


def mesh_area(positions: np.ndarray, curvature: np.ndarray, triangles: np.ndarray) -> float:
    """Area of the curved film over the triangle mesh ``triangles`` (T, 3) of ``positions``
    (N, 3), m: the flat triangles plus each one's cap, the sphere of the mean curvature
    ``curvature`` (N,), 1/m, through its vertices (``backends.numba.gas.mesh_area_sums``), m^2.
    Exact to leading order on a sphere; unlike the sum of the SPH areas it does not move as the
    particles rearrange on a fixed surface."""
    flat, caps = mesh_area_sums(np.ascontiguousarray(positions, dtype=np.float64),
                                np.ascontiguousarray(curvature, dtype=np.float64),
                                np.ascontiguousarray(triangles, dtype=np.int64))
    return flat + caps


@dataclass
class EnclosedGas:
    """The gas inside one closed film.

    Attributes:
        particles: indices of the film particles that enclose it.
        outside_pressure: p_out, Pa (> 0).
        constant: C of the state law p V^k = C, Pa m^(3k); set by ``at_equilibrium`` or given.
        adiabatic_index: k = 1 (isothermal, default) or the gas's heat-capacity ratio (1.4 air).
        pressure_excess: q = p_in - p_out of the last step, Pa.
        volume: V of the last step, m^3.
        reference: point of the divergence theorem, m (None: the particles' centroid).
        triangles: (T, 3) the mesh the volume is measured on, indices into ``particles``' order
            (None: none yet; ``measure`` makes one).
        volume_offset: V minus the mesh's volume, m^3: the triangulation changes of the
            re-meshings, absorbed so that V stays continuous.
    """

    particles: np.ndarray
    outside_pressure: float = ATMOSPHERE
    constant: float = 0.0
    adiabatic_index: float = 1.0
    pressure_excess: float = 0.0
    volume: float = 0.0
    reference: np.ndarray | None = None
    triangles: np.ndarray | None = None
    volume_offset: float = 0.0

    def __post_init__(self) -> None:
        self.particles = np.asarray(self.particles, dtype=np.int64)
        if self.triangles is not None:
            self.triangles = np.asarray(self.triangles, dtype=np.int64)
            if self.triangles.ndim != 2 or self.triangles.shape[1] != 3 or (
                    self.triangles.size and (self.triangles.min() < 0 or
                                             self.triangles.max() >= self.particles.size)):
                raise ValueError(f"triangles: shape {self.triangles.shape}; allowed: (T, 3) "
                                 f"indices in [0, {self.particles.size}) (give triangles=None "
                                 "with new particles: the gas meshes them)")
        if self.particles.ndim != 1 or self.particles.size < 4:
            raise ValueError(f"particles: {self.particles.size} given; allowed: >= 4 indices")
        self.outside_pressure = positive("outside_pressure", self.outside_pressure, "Pa")
        if self.reference is not None:
            self.reference = np.asarray(self.reference, dtype=np.float64).reshape(3)
        if not 1.0 <= self.adiabatic_index <= 5.0 / 3.0:
            raise ValueError(f"adiabatic_index: {self.adiabatic_index!r}; allowed: 1 to 5/3")

    @classmethod
    def at_equilibrium(cls, particles: np.ndarray, positions: np.ndarray, normals: np.ndarray,
                       areas: np.ndarray, curvature: np.ndarray, support_radius: float,
                       pressure_excess: float, outside_pressure: float = ATMOSPHERE,
                       adiabatic_index: float = 1.0,
                       reference: np.ndarray | None = None) -> EnclosedGas:
        """Gas filling the film's current volume at p_out + ``pressure_excess`` (Pa), e.g. the
        Laplace pressure 4 gamma / R of a bubble at rest. Arrays of the whole film: positions
        (N, 3) m, normals (N, 3), areas (N,) m^2, mean curvature (N,) 1/m; ``support_radius``
        (m) bounds the mesh's edges."""
        gas = cls(particles, outside_pressure, adiabatic_index=adiabatic_index,
                  reference=reference).measure(positions, normals, areas, curvature,
                                               support_radius, remesh=True)
        volume = gas.volume
        if not volume > 0.0:
            raise ValueError(f"particles: they enclose a volume of {volume!r} m^3; allowed: > 0 "
                             "(a closed film with outward normals)")
        gas.pressure_excess = float(pressure_excess)
        gas.constant = (outside_pressure + pressure_excess) * volume**adiabatic_index
        return gas

    def measure(self, positions: np.ndarray, normals: np.ndarray, areas: np.ndarray,
                curvature: np.ndarray, support_radius: float, remesh: bool) -> EnclosedGas:
        """This gas with ``volume`` (and ``triangles``, ``volume_offset``) measured on the film
        now: arrays of the whole film as in ``at_equilibrium``. With ``remesh`` (or without a
        mesh) the film is meshed anew; the volume then stays continuous with the last one
        measured, unless there was none (see the module docstring)."""
        idx = self.particles
        x, kappa = positions[idx], curvature[idx]
        triangles, offset = self.triangles, self.volume_offset
        if remesh or triangles is None:
            fresh = film_mesh(x, normals[idx], support_radius)
            if self.reference is None and mesh_boundary_edges(fresh).size:
                fresh = None  # holes: not a closed film's mesh
            if fresh is not None:
                if triangles is not None:
                    offset += (mesh_volume(x, kappa, triangles, self.reference)
                               - mesh_volume(x, kappa, fresh, self.reference))
                elif self.volume > 0.0:
                    offset = self.volume - mesh_volume(x, kappa, fresh, self.reference)
                triangles = fresh
        if triangles is None:
            volume, offset = gas_volume(x, normals[idx], areas[idx], self.reference), 0.0
        else:
            volume = mesh_volume(x, kappa, triangles, self.reference) + offset
        return dataclasses.replace(self, volume=volume, triangles=triangles,
                                   volume_offset=offset)

    def energy(self) -> float:
        """The gas's energy with the outside air's work, J, up to a constant: p_out V - C ln V
        (isothermal) or p_out V + C V^(1 - k) / (k - 1), whose derivative in V is -q."""
        v, c, k = self.volume, self.constant, self.adiabatic_index
        if k == 1.0:
            return self.outside_pressure * v - c * math.log(v)
        return self.outside_pressure * v + c * v ** (1.0 - k) / (k - 1.0)

    def solve(self, volume_predicted: float, compliance: float) -> float:
        """q with (p_out + q) (V* + K q)^k = C, Pa; V* (m^3) and K (m^3/Pa) as in the module doc.

        The left side grows monotonically in q where both factors are positive, so the root is
        unique there: in closed form (without cancellation) for k = 1, else by Newton's method
        safeguarded by bisection inside that bracket.
        """
        p_out, c, k = self.outside_pressure, self.constant, self.adiabatic_index
        if compliance <= 0.0:
            return c / volume_predicted**k - p_out
        b = volume_predicted + compliance * p_out
        disc = b * b - 4.0 * compliance * (p_out * volume_predicted - c)
        root = 2.0 * (c - p_out * volume_predicted) / (b + math.sqrt(max(disc, 0.0)))
        if k == 1.0:
            return root

        def residual(q: float) -> tuple[float, float]:
            v = volume_predicted + compliance * q
            return (p_out + q) * v**k - c, v**k + (p_out + q) * k * v ** (k - 1.0) * compliance

        lo = max(-p_out, -volume_predicted / compliance)
        hi = max(root, 1.0)
        while residual(hi)[0] < 0.0:
            hi = 2.0 * hi + p_out
        q = min(max(root, lo), hi)
        for _ in range(200):
            g, dg = residual(q)
            if abs(g) <= 1e-14 * c:
                break
            if g > 0.0:
                hi = q
            else:
                lo = q
            step = q - g / dg
            q = step if lo < step < hi else 0.5 * (lo + hi)
        return q
