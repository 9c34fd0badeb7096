"""Geometry stage: the ``Workspace`` of a film, a pure function of the film (and the model).

The surface (neighbours, oriented frames, tangential filter; ``PointSurface``), the thickness
from the particle distribution (rim-compensated, and divided by the kernel coverage on free
edges), the areas A = V / h, the mean curvature, the surfactant concentration Gamma = s / A, the
tension gamma(Gamma), the free-edge weights and directions (``topology.edges``) and the defects.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lamella.backends.numba.fields import row_lengths
from lamella.errors import SimulationError
from lamella.model import Model, wire_mask
from lamella.neighbors import NeighborCache
from lamella.physics.surfactant import EquationOfState, surface_tension
from lamella.state import FilmState
from lamella.surface import PointSurface
from lamella.topology.edges import edge_moments, edge_weight
from lamella.workspace import Fields, Workspace

__all__ = ["edges", "geometry", "with_curvature"]


def geometry(model: Model, film: FilmState, step: int, *, strict: bool = True,
             neighbor_cache: NeighborCache | None = None, curvature: bool = True) -> Workspace:
    """The workspace of ``film`` (its neighbour search from ``neighbor_cache`` if given: the
    same lists, found faster; without ``curvature`` its ``mean_curvature`` is None until
    ``with_curvature``, for the topology stage's intermediate geometries). A particle
    without neighbours, a concentration at the Langmuir saturation (more than a full
    monolayer) or, without a minimum tension (``FilmParameters.minimum_tension`` = 0), a
    tension <= 0 raise ``SimulationError`` for ``step``; with ``strict`` False such particles
    are listed in ``Fields.defects`` instead, for the topology stage to turn into droplets
    (liquid that has left the film or piled up beyond what a film particle represents)."""
    p = model.params
    surface = PointSurface(film, model.support_radius, kernel=p.kernel,
                           neighbor_cache=neighbor_cache)
    wire = wire_mask(film)
    defects = np.zeros(film.count, dtype=bool)
    lonely = surface.neighbor_counts <= 1
    if lonely.any() and strict:
        raise SimulationError(step, "neighbour count", int(np.flatnonzero(lonely)[0]),
                              "is 0 (the particle left the film)")
    defects |= lonely
    thickness = surface.thickness()
    weight, inward, coverage = edges(surface, film, wire, p.kernel.code)
    if weight.any():  # the kernel sum misses the support beyond a free edge
        thickness = thickness / (1.0 - weight * (1.0 - np.clip(coverage, 0.3, 1.0)))
    areas = film.volumes / thickness
    concentration = film.surfactant_amount / areas
    if p.equation_of_state is EquationOfState.LANGMUIR:
        over = concentration >= p.saturation_concentration
        if over.any() and strict:
            i = int(np.flatnonzero(over)[0])
            raise SimulationError(step, "surfactant concentration", i,
                                  f"is {concentration[i]:.4g} mol/m^2, at or above the "
                                  f"Langmuir saturation {p.saturation_concentration:.4g}")
        defects |= over
        concentration = np.minimum(concentration, 0.999 * p.saturation_concentration)
    tension = surface_tension(concentration, p.equation_of_state, p.tension_clean,
                              p.temperature, p.saturation_concentration, p.minimum_tension)
    slack = ~(tension > 0.0)
    if slack.any() and strict:
        i = int(np.flatnonzero(slack)[0])
        raise SimulationError(step, "surface tension", i,
                              f"is {tension[i]:.4g} N/m at a concentration of "
                              f"{concentration[i]:.4g} mol/m^2; allowed: > 0")
    defects |= slack
    fields = Fields(thickness=thickness, areas=areas,
                    mean_curvature=surface.mean_curvature() if curvature else None,
                    concentration=concentration, surface_tension=tension, edge_weight=weight,
                    inward=inward, defects=defects)
    return Workspace.of(surface, fields, wire)


def with_curvature(ws: Workspace) -> Workspace:
    """``ws`` with its mean curvature (the same bits as ``geometry`` computes: the same
    surface's height fit), if ``geometry`` left it out."""
    if ws.mean_curvature is not None:
        return ws
    return dataclasses.replace(ws, mean_curvature=ws.surface.mean_curvature())


def edges(surface: PointSurface, film: FilmState, wire: np.ndarray, kind: int
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edge weight (N,), unit direction into the film (N, 3) and kernel coverage (N,) of every
    particle (``topology.edges``); the rims' mirror ghosts count as neighbours, and wire
    particles are never edges. ``kind``: the kernel code."""
    moment, coverage = surface.source_sum(edge_moments, (film.thickness,), film.positions,
                                          surface.tangent1, surface.tangent2,
                                          surface.support_radius, kind)
    length = row_lengths(moment)
    weight = edge_weight(moment, coverage, surface.support_radius, length)
    weight[wire] = 0.0
    inward = moment / np.where(length > 0.0, length, 1.0)[:, None]
    return weight, inward, coverage
