"""Trouton (extensional) viscosity of a sheet, optional: a = (4 mu / rho) grad_s(div_s u)
(Trouton's 4 mu for a sheet; ``physics.viscosity.trouton_acceleration``)."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.physics.viscosity import trouton_acceleration
from lamella.terms.base import Term
from lamella.terms.viscosity import Viscosity

__all__ = ["TroutonViscosity"]


@dataclass(frozen=True)
class TroutonViscosity(Term):
    """The in-plane extensional viscous term, (N, 3) m/s^2. Its explicit step adds to the
    shear viscosity's diffusion, so it tightens the 'viscous' bound to dx^2 / (4 (nu + 4 mu /
    rho))."""

    name = "trouton_viscosity"
    optional = True

    def acceleration(self, model, state, ws):
        p = model.params
        return trouton_acceleration(ws.surface, state.film.velocities, p.viscosity, p.density)

    def dt_bounds(self, model, state, ws):
        p = model.params
        shear = model.term(Viscosity)
        nu = (shear.kinematic_viscosity(model) if shear is not None else 0.0) \
            + 4.0 * p.viscosity / p.density
        return {"viscous": model.spacing**2 / (4.0 * nu)} if nu > 0.0 else {}
