"""The rest of Trouton's (extensional) viscosity of a sheet, optional: a = (mu / rho)
grad_s(div_s u) (``physics.viscosity.trouton_acceleration``). The ``Viscosity`` term's central
form carries the shear viscosity mu h and a dilatational 2 mu h; this adds the last mu h, so that
the sheet's stress is mu h (grad u + grad u^T) + 2 mu h (div u) I and a 1-D extension feels
Trouton's 4 mu h."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.physics.viscosity import trouton_acceleration, viscous_time_step
from lamella.terms.base import Term
from lamella.terms.viscosity import Viscosity

__all__ = ["TroutonViscosity"]


@dataclass(frozen=True)
class TroutonViscosity(Term):
    """The remaining in-plane dilatational viscous term, (N, 3) m/s^2. Its explicit step adds
    to the viscosity's diffusion, so it tightens the 'viscous' bound to that of nu + mu / rho
    (``physics.viscosity.viscous_time_step``)."""

    name = "trouton_viscosity"
    optional = True

    def acceleration(self, model, state, ws):
        p = model.params
        return trouton_acceleration(ws.surface, state.film.velocities, p.viscosity, p.density)

    def dt_bounds(self, model, state, ws):
        p = model.params
        shear = model.term(Viscosity)
        nu = (shear.kinematic_viscosity(model) if shear is not None else 0.0) \
            + p.viscosity / p.density
        return {"viscous": viscous_time_step(nu, model.spacing)} if nu > 0.0 else {}
