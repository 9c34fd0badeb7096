"""The tangential regulariser (PHYSICS.md 3d): after the kick, v -= eps (dx / pi)^4 P L(L(P v))
with the momentum-conserving pair Laplacian L (``physics.viscosity.hyperviscous_change``). It
removes the fraction eps of a grid-scale tangential mode (wavelength 2 dx) per step and
(2 dx / lambda)^4 eps of a mode of wavelength lambda. Wire particles are not filtered."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.parameters import parameter
from lamella.physics.viscosity import hyperviscous_change
from lamella.terms.base import Term

__all__ = ["Hyperviscosity"]


@dataclass(frozen=True)
class Hyperviscosity(Term):
    """The regulariser, a velocity change (N, 3) m/s."""

    name = "hyperviscosity"
    kind = "filter"

    factor: float = parameter(
        0.3, unit="-", ge=0, scene="solver.hyperviscosity",
        description="eps: the fraction of a grid-scale tangential mode the regulariser removes "
        "per step (0.3: PHYSICS.md 3d; 0 switches it off).")

    def velocity_change(self, model, state, ws, velocities):
        if self.factor <= 0.0:
            return None
        change = hyperviscous_change(ws.surface, ws.thickness, ws.areas, velocities,
                                     self.factor, model.spacing)
        change[ws.wire] = 0.0
        return change
