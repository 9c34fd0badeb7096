"""The tangential regulariser (PHYSICS.md 3d): after the kick, v -= alpha C(C(v)) with the
central pair operator C of ``physics.viscosity`` and alpha = eps (dx / pi)^4 / 9. A
compressional mode of wavelength lambda loses eps (2 dx / lambda)^4 of its amplitude per step,
a shear mode a ninth of that; rigid motions (translation, rotation) are untouched, no linear or
angular momentum moves, and the limiter bounds the step's amplification to [0, 1] on any
neighbourhood. Wire particles are not filtered."""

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
        description="eps: the fraction of a compressional mode of wavelength 2 dx the "
        "regulariser removes per step in the long-wave limit, eps (2 dx / lambda)^4 at "
        "wavelength lambda (0.3: PHYSICS.md 3d; 0 switches it off).")

    def velocity_change(self, model, state, ws, velocities):
        if self.factor <= 0.0:
            return None
        return hyperviscous_change(ws.surface, ws.thickness, ws.areas, velocities,
                                   self.factor, model.spacing, ws.wire, ws.central_rate)
