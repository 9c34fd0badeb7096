"""Integration stage (leapfrog): the kick v(t + dt / 2) = v(t - dt_last / 2) + (dt_last + dt) / 2
a(t), the regularising filters, the wires' prescribed motion, obstacle contact, and the drift
x(t + dt) = x + dt v(t + dt / 2) (or the XSPH-smoothed velocity).

The kick spans the mean of the last step and this one (the first kick is dt: the initial
velocities count as half a step before the start). Kicking by dt itself (symplectic Euler
with a varying step) is first order in the step's changes: dt follows the film's thinnest
particle, which rises and falls with an oscillation, and that correlation pumped energy into a
ringing bubble (issue #12, item 2; ``docs/design/dynamics.md``, Energy)."""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.integrate import compose, drift, kick
from lamella.model import Model
from lamella.physics.thickness import xsph_velocity
from lamella.stages.checks import check_fields
from lamella.state import SimState
from lamella.workspace import Workspace

__all__ = ["integrate"]


def integrate(model: Model, state: SimState, ws: Workspace, tangential: np.ndarray,
              normal: np.ndarray, kick_dt: float, dt: float, step: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(positions (N, 3) m and velocities (N, 3) m/s at t + dt, the acceleration used (N, 3)
    m/s^2, the number of obstacle contacts). ``tangential`` (N, 3) and ``normal`` (N,): the
    accelerations of the forces and gas stages, m/s^2; ``kick_dt``: the velocities' step, dt:
    the positions', s."""
    p, film, normals, wire, free = model.params, state.film, ws.normals, ws.wire, ws.free
    acceleration = compose(tangential, normal, normals)
    velocities = kick(film.velocities, acceleration, kick_dt)
    check_fields(step, p.max_speed, velocity=velocities)
    for term in model.terms:
        if term.kind == "filter":
            change = term.velocity_change(model, state, ws, velocities)
            if change is not None:
                velocities -= change
    wire_x, wire_v = model.wire_kinematics(state.clock.time + dt)
    velocities[wire] = wire_v
    contacts = 0
    for obstacle in model.boundaries.obstacles:
        moving_v = velocities[free]
        contacts += obstacle.project(film.positions[free], moving_v, dt, model.contact_margin)
        velocities[free] = moving_v
    moving = velocities
    if p.xsph > 0.0:
        nb = ws.surface.neighbors
        moving = xsph_velocity(nb.offsets, nb.indices, film.positions, normals, film.volumes,
                               ws.thickness, velocities, p.xsph, ws.surface.support_radius,
                               p.kernel.code)
        moving[wire] = wire_v
    positions = drift(film.positions, moving, dt)
    positions[wire] = wire_x
    return positions, velocities, acceleration, contacts
