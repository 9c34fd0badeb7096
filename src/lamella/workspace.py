"""``Workspace``: what one step derives from the state, each quantity defined once.

The geometry stage (``lamella.stages.geometry``) builds a Workspace from the film; the terms and
the other stages read it, nothing writes to it. It may be thrown away and rebuilt from the state,
with one exception stated in ``SimState.fields``.

Two areas exist, on purpose:

- ``Workspace.areas`` is THE film area of a particle, A_i = V_i / h_i with the thickness h_i of
  ``Workspace.thickness`` (corrected for the kernel support a free edge cuts off). Terms,
  the gas and the diagnostics use it.
- ``PointSurface.areas`` is the quadrature weight of the SPH operators (V_i over the raw kernel
  sum); the operators (gradient, divergence, pair weights) use it internally. Both agree inside a
  film and differ only on free-edge particles.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from lamella.physics import viscosity
from lamella.surface import PointSurface

__all__ = ["Fields", "Workspace"]


@dataclass(frozen=True, eq=False)
class Fields:
    """The per-particle fields of one geometry (N particles).

    Attributes:
        thickness: film thickness from the particle distribution, edge-corrected, (N,) m.
        areas: film area A = V / thickness, (N,) m^2.
        mean_curvature: kappa = kappa1 + kappa2 of the height fit, (N,) 1/m (None in the
            topology stage's intermediate geometries, ``stages.geometry.with_curvature``).
        concentration: surfactant per area of one interface, Gamma = s / A, (N,) mol/m^2.
        surface_tension: gamma(Gamma) of the equation of state, per interface, (N,) N/m.
        edge_weight: free-edge weight in [0, 1] (0 inside a film and on wires), (N,).
        inward: unit direction into the film at free edges, (N, 3) (0 where undefined).
        defects: particles the topology stage must turn into droplets (no neighbours,
            Langmuir saturation, tension <= 0), (N,) bool.
    """

    thickness: np.ndarray
    areas: np.ndarray
    mean_curvature: np.ndarray | None
    concentration: np.ndarray
    surface_tension: np.ndarray
    edge_weight: np.ndarray
    inward: np.ndarray
    defects: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """The fields by name (for checkpoints)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, eq=False)
class Workspace(Fields):
    """The derived data of one step: the per-particle fields (those of ``Fields``, as
    attributes), the surface (neighbour lists, oriented frames, operators) and which particles
    are on wires.

    Attributes (besides the fields):
        surface: ``PointSurface`` of the film.
        wire: particles whose motion is prescribed (RIM or FIXED), (N,) bool.
    """

    surface: PointSurface
    wire: np.ndarray

    @classmethod
    def of(cls, surface: PointSurface, fields: Fields, wire: np.ndarray) -> Workspace:
        """The workspace of ``surface`` with the per-particle ``fields``."""
        return cls(surface=surface, wire=wire, **fields.arrays())

    @cached_property
    def central_rate(self) -> np.ndarray:
        """D_i of the central viscous operator (``physics.viscosity.central_rate``), 1/m^2,
        computed once per step for the viscosity's and the regulariser's limiters."""
        return viscosity.central_rate(self.surface, self.thickness, self.areas)

    @property
    def fields(self) -> Fields:
        """The per-particle fields alone (what ``SimState.fields`` stores)."""
        return Fields(**{f.name: getattr(self, f.name) for f in fields(Fields)})

    @property
    def normals(self) -> np.ndarray:
        """Unit normals of the oriented frames, (N, 3)."""
        return self.surface.normals

    @property
    def free(self) -> np.ndarray:
        """Particles that move by the film's forces (not on a wire), (N,) bool."""
        return ~self.wire
