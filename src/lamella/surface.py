"""``PointSurface``: the geometry and operators of a film's particles, for researchers who bring
their own point clouds (and for the solver, which builds one per step)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lamella import geometry, operators
from lamella._validate import as_array, parse_enum, positive, require_finite
from lamella.boundary import mirror_ghosts
from lamella.kernels import KernelKind
from lamella.neighbors import (
    NeighborCache,
    NeighborList,
    build_grid,
    query_radius,
    self_neighbors,
    tangential_filter,
)
from lamella.operators import DivergenceForm, GradientForm, LaplacianForm
from lamella.physics.thickness import projected_density
from lamella.state import FilmState

__all__ = ["DEFAULT_MAX_NORMAL_ANGLE", "SUPPORT_FACTOR", "Ghosts", "PointSurface"]

SUPPORT_FACTOR = 3.0
"""Default kernel support radius in particle spacings: about 27 neighbours (PHYSICS.md 3a)."""

DEFAULT_MAX_NORMAL_ANGLE = math.radians(60.0)
"""Neighbours whose normals differ by more are not tangential neighbours, rad."""


@dataclass(frozen=True, eq=False)
class Ghosts:
    """Mirror ghosts of the particles near the rims (``lamella.boundary.mirror_ghosts``).

    ``sources[g]`` is the particle ghost g mirrors (it carries that particle's fields);
    ``neighbors`` lists each particle's ghosts within the support radius.
    """

    positions: np.ndarray  # (G, 3) m
    volumes: np.ndarray  # (G,) m^3
    sources: np.ndarray  # (G,) int64
    neighbors: NeighborList


class PointSurface:
    """Frames, neighbours, thickness, curvature and surface operators of a ``FilmState``.

    Construction runs the neighbour search (a cell grid with cells of the support radius), the
    oriented PCA frames (oriented like, and with tangents transported from, the state's frame) and
    the tangential filter. Thickness, curvature and operators are computed on request.

    Args:
        state: the particles.
        support_radius: kernel support radius r_c, m; default ``SUPPORT_FACTOR`` (3) times the
            state's nominal spacing.
        kernel: ``"wendland_c2"`` (default) or ``"cubic_spline"``.
        max_normal_angle: the largest angle between neighbours' normals, rad (default 60 deg).
        rim_compensation: add the mirror ghosts of the state's rims to the thickness sum.
        neighbor_cache: a ``NeighborCache`` to take the neighbour search from (the solver keeps
            one across steps); the lists are the same as without it.
    """

    def __init__(
        self,
        state: FilmState,
        support_radius: float | None = None,
        *,
        kernel: KernelKind | str = KernelKind.WENDLAND_C2,
        max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE,
        rim_compensation: bool = True,
        neighbor_cache: NeighborCache | None = None,
    ) -> None:
        if not isinstance(state, FilmState):
            raise ValueError(f"state: {type(state).__name__}; allowed: a lamella.FilmState")
        if support_radius is None:
            support_radius = SUPPORT_FACTOR * state.nominal_spacing
        self.state = state
        self.support_radius = positive("support_radius", support_radius, "m")
        self.kernel = KernelKind.parse(kernel)
        if not 0.0 < max_normal_angle <= math.pi:
            raise ValueError(f"max_normal_angle: {max_normal_angle!r} rad; allowed: (0, pi]")
        self.max_normal_angle = float(max_normal_angle)
        self.rim_compensation = bool(rim_compensation)
        if neighbor_cache is None:
            self.candidates: NeighborList = self_neighbors(
                build_grid(state.positions, self.support_radius))
        else:
            self.candidates = neighbor_cache.neighbors(state.positions, state.ids,
                                                       self.support_radius)
        self.normals, self.tangent1, self.tangent2, degenerate = geometry.pca_frames(
            self.candidates.offsets, self.candidates.indices, state.positions, state.normals,
            state.tangent1, self.support_radius, math.cos(self.max_normal_angle),
            self.kernel.code,
        )
        self.degenerate_frames = int(degenerate.sum())
        """Particles whose neighbourhood could not define a frame (they kept the state's)."""
        self.neighbors: NeighborList = tangential_filter(
            self.candidates, state.positions, self.normals, self.support_radius,
            self.max_normal_angle,
        )
        self.failed_fits = 0
        """Particles whose last height fit failed (too few neighbours or a bad pivot)."""

    @property
    def neighbor_counts(self) -> np.ndarray:
        """Tangential neighbours of each particle, self included, (N,) int."""
        return self.neighbors.counts

    @cached_property
    def _max_row(self) -> int:
        return geometry.max_row_length(self.neighbors.offsets)

    def _args(self) -> tuple:
        return (self.neighbors.offsets, self.neighbors.indices, self.state.positions,
                self.tangent1, self.tangent2)

    def thickness(self, *, compensated: bool | None = None) -> np.ndarray:
        """Film thickness from the particle distribution, m: h_i = V_i sigma_i with the number
        density sigma_i = sum_j W(|P_i x_ij|) (self included; 1/m^2), the multiphase-SPH form
        (Hu and Adams 2006). With equal volumes it is sum_j V_j W(|P_i x_ij|), the paper's; with
        unequal ones (a film twice as thick above as below, merged particles) each particle keeps
        its own thickness instead of one smoothed across the step, so its area V_i / h_i =
        1 / sigma_i, its concentration and its tension are not falsified in a band along the
        step (issue #12, item 7).

        ``compensated`` (default: the surface's ``rim_compensation``) adds the rims' mirror ghosts
        (each counts as its volume over its particle's).
        """
        if compensated is None:
            compensated = self.rim_compensation
        return self._thickness_compensated if compensated else self._thickness_raw

    @cached_property
    def _number_density(self) -> np.ndarray:
        state = self.state
        return projected_density(self.neighbors.offsets, self.neighbors.indices,
                                 state.positions, np.ones(state.count), state.positions,
                                 self.normals, self.support_radius, self.kernel.code)

    @cached_property
    def _thickness_raw(self) -> np.ndarray:
        return self.state.volumes * self._number_density

    @cached_property
    def ghosts(self) -> Ghosts | None:
        """The rims' mirror ghosts and each particle's ghost neighbours (None without rims)."""
        state = self.state
        if not state.rims:
            return None
        positions, volumes, sources = mirror_ghosts(state.positions, state.volumes, state.rims,
                                                    self.support_radius)
        if positions.shape[0] == 0:
            return None
        neighbors = query_radius(build_grid(positions, self.support_radius), state.positions)
        return Ghosts(positions, volumes, sources, neighbors)

    def source_sum(self, kernel, source_fields: tuple[np.ndarray, ...], *args):
        """A pair sum over every particle's sources: its tangential neighbours and, near a
        wire, its rims' mirror ghosts, which carry the fields of the particles they mirror.
        This is the one place the ghosts enter a pair sum.

        ``kernel(offsets, indices, source_positions, source_volumes, *source_fields, *args)``
        is a back-end pair kernel (CSR lists of sources per particle; positions in m, volumes
        in m^3); ``source_fields`` are per-particle arrays (N, ...) that the ghosts take from
        their particles. Returns the kernel's array, or tuple of arrays, summed over both
        source sets.
        """
        nb, state = self.neighbors, self.state
        total = kernel(nb.offsets, nb.indices, state.positions, state.volumes, *source_fields,
                       *args)
        ghosts = self.ghosts
        if ghosts is None:
            return total
        g = ghosts.sources
        extra = kernel(ghosts.neighbors.offsets, ghosts.neighbors.indices, ghosts.positions,
                       ghosts.volumes, *(f[g] for f in source_fields), *args)
        if isinstance(total, tuple):
            return tuple(a + b for a, b in zip(total, extra, strict=True))
        return total + extra

    @cached_property
    def _thickness_compensated(self) -> np.ndarray:
        state, ghosts = self.state, self.ghosts
        density = self._number_density
        if ghosts is not None:
            density = density + projected_density(
                ghosts.neighbors.offsets, ghosts.neighbors.indices, ghosts.positions,
                ghosts.volumes / state.volumes[ghosts.sources], state.positions, self.normals,
                self.support_radius, self.kernel.code)
        return state.volumes * density

    @cached_property
    def areas(self) -> np.ndarray:
        """Film area of each particle, A_i = V_i / h_i with the measured thickness, m^2."""
        return self.state.volumes / self.thickness()

    @cached_property
    def pair_weights(self) -> np.ndarray:
        """S_ij of the conservative pair Laplacian for every neighbour entry, 1/m^4
        (``operators.pair_weights``)."""
        return operators.pair_weights(*self._args(), self.areas, self.support_radius,
                                      self.kernel.code)

    def mean_curvature(self) -> np.ndarray:
        """Mean curvature kappa = kappa1 + kappa2 from the height-function fit, 1/m (2/R on a
        sphere with outward normals; 0 where the fit failed, counted in ``failed_fits``)."""
        kappa, failed = geometry.height_fit_curvature(
            self.neighbors.offsets, self.neighbors.indices, self.state.positions, self.normals,
            self.tangent1, self.tangent2, self.support_radius, self.kernel.code, self._max_row,
        )
        self.failed_fits = int(failed.sum())
        return kappa

    def _field(self, name: str, values: object) -> tuple[np.ndarray, bool]:
        array = np.asarray(values, dtype=np.float64)
        n = self.state.count
        if array.ndim == 1 and array.shape[0] == n:
            array = array[:, None]
            scalar = True
        elif array.ndim == 2 and array.shape[0] == n:
            scalar = False
        else:
            raise ValueError(f"{name}: shape {array.shape}; allowed: ({n},) or ({n}, m)")
        array = np.ascontiguousarray(array)
        require_finite(name, array)
        return array, scalar

    def gradient(self, f: object, form: GradientForm | str = GradientForm.CORRECTED) -> np.ndarray:
        """Surface gradient of a scalar field f (N,), in world coordinates (N, 3), units of f / m.

        A field of m components (N, m) gives (N, m, 3). ``form``: "corrected" (default, exact for
        linear fields), "difference" or "symmetric" (the paper's).
        """
        values, scalar = self._field("f", f)
        tangent = operators.gradient(
            parse_enum(GradientForm, form, "form"), *self._args(), self.areas, self.thickness(),
            self.support_radius, self.kernel.code, values,
        )
        world = (tangent[:, :, 0, None] * self.tangent1[:, None, :]
                 + tangent[:, :, 1, None] * self.tangent2[:, None, :])
        return world[:, 0, :] if scalar else world

    def divergence(self, u: object,
                   form: DivergenceForm | str = DivergenceForm.CORRECTED) -> np.ndarray:
        """Surface divergence tr(P grad u) of a vector field u (N, 3), (N,), units of u / m.

        ``form``: "corrected" (default) or "paper". For the normals, it is the mean curvature.
        """
        vectors = as_array("u", u, ndim=2, width=3, count=self.state.count)
        require_finite("u", vectors)
        return operators.divergence(
            parse_enum(DivergenceForm, form, "form"), *self._args(), self.areas,
            self.support_radius, self.kernel.code, vectors,
        )

    def laplacian(self, f: object,
                  form: LaplacianForm | str = LaplacianForm.CORRECTED) -> np.ndarray:
        """Laplace-Beltrami of f (N,) or per component of (N, m), same shape, units of f / m^2.

        ``form``: "corrected" (default: gradient-corrected, second-moment normalised), "fit"
        (least-squares quadratic) or "brookshaw" (the paper's).
        """
        values, scalar = self._field("f", f)
        out = operators.laplacian(
            parse_enum(LaplacianForm, form, "form"), *self._args(), self.areas, self.support_radius,
            self.kernel.code, values, self._max_row,
        )
        return out[:, 0] if scalar else out
