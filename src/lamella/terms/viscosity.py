"""Viscosity: a = (mu / rho + nu_art) C(v), the sheet's Boussinesq-Scriven stress in the central
pair form (``physics.viscosity.stress_divergence``): LB(u) + 2 grad(div u) in the continuum,
zero for rigid motions, no linear or angular momentum moved. Bound 'viscous': dx^2 / (48 nu),
the step for which the limiter makes the explicit term stable on any neighbourhood."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.parameters import parameter
from lamella.physics.viscosity import (
    VISCOUS_CEILING,
    limits,
    stress_divergence,
    viscous_time_step,
)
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
        limit = limits(ws.central_rate, VISCOUS_CEILING / model.spacing**2)
        return nu * stress_divergence(ws.surface, ws.thickness, ws.areas,
                                      state.film.velocities, limit)

    def dt_bounds(self, model, state, ws):
        nu = self.kinematic_viscosity(model)
        return {"viscous": viscous_time_step(nu, model.spacing)} if nu > 0.0 else {}
