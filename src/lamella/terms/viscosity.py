"""Viscosity: a = (mu / rho + nu_art) LB(v) in the momentum-conserving pair form
(``physics.viscosity.mass_laplacian``); bound 'viscous': dx^2 / (4 nu)."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.parameters import parameter
from lamella.physics.viscosity import mass_laplacian
from lamella.terms.base import Term

__all__ = ["Viscosity"]


@dataclass(frozen=True)
class Viscosity(Term):
    """The liquid's viscosity (``FilmParameters.viscosity``) plus an optional artificial
    kinematic viscosity, (N, 3) m/s^2."""

    name = "viscosity"

    artificial_viscosity: float = parameter(
        0.0, unit="m^2/s", ge=0, scene="solver.artificial_viscosity",
        description="Extra kinematic viscosity nu_art added to mu / rho (off by default).")

    def kinematic_viscosity(self, model) -> float:
        """nu = mu / rho + nu_art, m^2/s."""
        return model.params.viscosity / model.params.density + self.artificial_viscosity

    def acceleration(self, model, state, ws):
        nu = self.kinematic_viscosity(model)
        if nu <= 0.0:
            return None
        return nu * mass_laplacian(ws.surface, ws.thickness, ws.areas, state.film.velocities)

    def dt_bounds(self, model, state, ws):
        nu = self.kinematic_viscosity(model)
        return {"viscous": model.spacing**2 / (4.0 * nu)} if nu > 0.0 else {}
