"""Capillary pressure: the normal acceleration -2 gamma kappa / (rho h) of a film whose two
interfaces pull with the tension gamma each (``lamella.physics.capillary``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from lamella.physics.capillary import capillary_pressure
from lamella.terms.base import Term

__all__ = ["Capillary"]


@dataclass(frozen=True)
class Capillary(Term):
    """Normal capillary stress per film mass, (N,) m/s^2; bound 'flexural': dx / c_flex with
    c_flex = sqrt(2 gamma_max / (rho h_min + m_air)), the grid mode's flexural wave speed."""

    name = "capillary"
    kind = "normal"

    def acceleration(self, model, state, ws):
        rho_h = model.params.density * ws.thickness
        return capillary_pressure(ws.surface_tension, ws.mean_curvature) / rho_h

    def dt_bounds(self, model, state, ws):
        p = model.params
        rho_h = p.density * ws.thickness.min()
        return {"flexural": model.spacing / math.sqrt(
            2.0 * ws.surface_tension.max() / (rho_h + p.air_added_mass))}
