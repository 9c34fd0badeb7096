"""In-film pressure of the thickness profile, optional: a = (gamma / (2 rho)) grad_s(LB_s h)
(``physics.pressure``); bound 'thickness_capillarity' from its grid mode."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.physics.pressure import thickness_capillary_acceleration, thickness_capillary_bound
from lamella.terms.base import Term

__all__ = ["ThicknessCapillarity"]


@dataclass(frozen=True)
class ThicknessCapillarity(Term):
    """The two interfaces' Laplace pressures of a thickness ripple, (N, 3) m/s^2."""

    name = "thickness_capillarity"
    optional = True

    def acceleration(self, model, state, ws):
        return thickness_capillary_acceleration(ws.surface, ws.surface_tension, ws.thickness,
                                                model.params.density)

    def dt_bounds(self, model, state, ws):
        return {"thickness_capillarity": thickness_capillary_bound(
            model.spacing, float(ws.surface_tension.max()), model.params.density)}
