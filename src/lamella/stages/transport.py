"""Transport stage: surfactant diffusion (the conservative pair flux of ``physics.surfactant``)
and the advected thickness (``physics.thickness``), giving the film at t + dt."""

from __future__ import annotations

import numpy as np

from lamella.model import Model
from lamella.physics.surfactant import diffusion_rate
from lamella.physics.thickness import advect_thickness
from lamella.stages.checks import check_fields
from lamella.state import FilmState, SimState
from lamella.workspace import Workspace

__all__ = ["transport"]


def transport(model: Model, state: SimState, ws: Workspace, positions: np.ndarray,
              velocities: np.ndarray, dt: float, step: int) -> FilmState:
    """The film at t + dt: the integrated ``positions`` (m) and ``velocities`` (m/s), the
    surfactant after diffusion, the advected thickness (before its volume match, which needs
    the new geometry), the frames of ``ws`` and the rims moved to t + dt."""
    p, film, surface = model.params, state.film, ws.surface
    amounts = film.surfactant_amount
    if p.surface_diffusivity > 0.0 and amounts.any():
        nb = surface.neighbors
        amounts = amounts + dt * diffusion_rate(nb.offsets, nb.indices, surface.pair_weights,
                                                ws.areas, ws.concentration,
                                                p.surface_diffusivity)
    check_fields(step, p.max_speed, velocity=velocities, position=positions,
                 surfactant_amount=amounts)
    divergence = surface.divergence(velocities)
    thickness = advect_thickness(film.thickness, ws.thickness, divergence, dt,
                                 p.thickness_blend_rate)
    check_fields(step, p.max_speed, thickness=thickness)
    return FilmState(
        positions=positions, velocities=velocities, normals=ws.normals,
        tangent1=surface.tangent1, volumes=film.volumes, thickness=thickness,
        surfactant_amount=amounts, flags=film.flags,
        rims=model.rims_at(state.clock.time + dt), spacing=film.spacing, ids=film.ids,
        next_id=film.next_id,
    )
