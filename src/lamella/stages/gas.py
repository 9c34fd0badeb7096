"""Gas stage: the implicit excess pressure q of each enclosed gas (``physics.gas``) and its
normal push q / (rho h + m_air)."""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.integrate import normal_component
from lamella.physics.gas import REMESH_STEPS, EnclosedGas
from lamella.state import SimState
from lamella.workspace import Workspace

__all__ = ["gas_pressure"]


def gas_pressure(state: SimState, ws: Workspace, normal: np.ndarray, inertia: np.ndarray,
                 kick_dt: float, dt: float) -> tuple[np.ndarray, list[EnclosedGas]]:
    """(the normal acceleration with the gases' push, (N,) m/s^2; the gases with this step's
    volume and pressure). ``normal``: the forces' normal acceleration, m/s^2; ``inertia``: the
    normal inertia per area, kg/m^2; ``kick_dt`` the velocities' step and ``dt`` the
    positions', s (``stages.integrate``). The state's gases are not changed."""
    film, normals, free = state.film, ws.normals, ws.free
    normal = normal.copy()
    gases = []
    remesh = state.clock.steps % REMESH_STEPS == 0
    for gas in state.gases:
        idx = gas.particles
        areas = ws.areas[idx]
        vn = normal_component(film.velocities[idx], normals[idx]) + kick_dt * normal[idx]
        gas = gas.measure(film.positions, normals, ws.areas, ws.mean_curvature,
                          ws.surface.support_radius, remesh)
        mass = inertia[idx] * areas
        predicted = gas.volume + dt * float(areas @ vn)
        compliance = dt * kick_dt * float(np.sum((areas * areas / mass)[free[idx]]))
        gas.pressure_excess = gas.solve(predicted, compliance)
        normal[idx] += gas.pressure_excess / inertia[idx]
        gases.append(gas)
    return normal, gases
