"""Transport stage: surfactant diffusion (the conservative pair flux of ``physics.surfactant``),
the advected thickness (``physics.thickness``), the particle shifts with their remap of volume,
surfactant and momentum (``physics.shifting``, computed on the step's starting geometry and
added to the drifted positions) and drainage (``physics.drainage``), giving the film at t + dt."""

from __future__ import annotations

import numpy as np

from lamella.errors import SimulationError
from lamella.model import Model
from lamella.physics.drainage import drainage_rate
from lamella.physics.shifting import remap, shift_displacements
from lamella.physics.surfactant import diffusion_rate
from lamella.physics.thickness import MAX_STRAIN, advect_thickness
from lamella.stages.checks import check_fields
from lamella.state import FilmState, SimState
from lamella.workspace import Workspace

__all__ = ["drain", "transport"]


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
    volumes = film.volumes
    if p.shifting > 0.0 and not p.hold_particles:
        shifts = shift_displacements(surface, film, ws.thickness, ws.edge_weight, ws.wire,
                                     p.shifting, model.spacing, p.kernel.code)
        new_volumes, amounts, shifted = remap(surface, film.positions, shifts, ws.areas,
                                              ws.thickness, ws.concentration, volumes, amounts,
                                              velocities, p.kernel.code)
        if not new_volumes.min() > 0.0:
            i = int(np.argmin(new_volumes))
            raise SimulationError(step, "volume", i, f"is {new_volumes[i]:.4g} m^3 after the "
                                  "shifts' remap; allowed: > 0")
        shifted[ws.wire] = velocities[ws.wire]
        positions = positions + shifts
        velocities = shifted
        thickness = thickness * (new_volumes / volumes) * np.exp(
            -np.clip(surface.divergence(shifts), -MAX_STRAIN, MAX_STRAIN))
        volumes = new_volumes
    if p.drainage:
        volumes, thickness = drain(model, state, ws, thickness, dt, step, volumes)
    check_fields(step, p.max_speed, thickness=thickness)
    return FilmState(
        positions=positions, velocities=velocities, normals=ws.normals,
        tangent1=surface.tangent1, volumes=volumes, thickness=thickness,
        surfactant_amount=amounts, flags=film.flags,
        rims=model.rims_at(state.clock.time + dt), spacing=film.spacing, ids=film.ids,
        next_id=film.next_id,
    )


def drain(model: Model, state: SimState, ws: Workspace, thickness: np.ndarray, dt: float,
          step: int, volumes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(``volumes`` (N,) m^3, advected ``thickness`` (N,) m) after ``dt`` s of drainage
    (``physics.drainage``, on the geometry of ``ws`` at the step's start): each particle's
    thickness scales with its volume. A volume driven to <= 0 (a step far beyond the drainage
    bound) stops the run as unstable."""
    p, film, surface = model.params, state.film, ws.surface
    nb = surface.neighbors
    new = volumes + dt * drainage_rate(
        nb.offsets, nb.indices, surface.pair_weights, ws.areas, ws.thickness, ws.surface_tension,
        film.positions, p.gravity_at(state.clock.time), p.density, p.viscosity)
    if not new.min() > 0.0:
        i = int(np.argmin(new))
        raise SimulationError(step, "volume", i, f"is {new[i]:.4g} m^3 after drainage; "
                              "allowed: > 0 (the step is beyond the drainage bound)")
    return new, thickness * (new / volumes)
