"""Forces stage: the model's terms summed in registry order, split into the tangential and the
normal part; the normal part feels the air's added mass as well as the film's."""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.integrate import normal_component, tangential_part
from lamella.model import Model
from lamella.state import SimState
from lamella.workspace import Workspace

__all__ = ["forces"]


def forces(model: Model, state: SimState, ws: Workspace
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(tangential acceleration (N, 3) m/s^2, normal acceleration (N,) m/s^2 per normal
    inertia, the normal inertia rho h + m_air (N,) kg/m^2)."""
    total = None
    normal = []
    for term in model.terms:
        if term.kind == "force":
            a = term.acceleration(model, state, ws)
            if a is not None:
                total = a.copy() if total is None else total + a
        elif term.kind == "normal":
            normal.append(term.acceleration(model, state, ws))
    if total is None:
        total = np.zeros((state.film.count, 3))
    normals = ws.normals
    an = normal_component(total, normals)
    for a in normal:
        an = an + a
    tangential = tangential_part(total, normals)
    rho_h = model.params.density * ws.thickness
    inertia = rho_h + model.params.air_added_mass  # normal inertia per area, kg/m^2
    return tangential, an * rho_h / inertia, inertia
