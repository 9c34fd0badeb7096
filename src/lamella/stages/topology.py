"""Topology stage: the droplets' motion, then ruptures, film -> droplet transitions, drips,
droplet capture and coalescence, and resampling, in the order of docs/design/topology.md.
Every transition is counted in ``events`` (``TOPOLOGY_EVENTS``)."""

from __future__ import annotations

import dataclasses

import numpy as np

from lamella.droplets import DropletState, coalesce, drag_factor
from lamella.errors import SimulationError
from lamella.model import Model, wire_mask
from lamella.neighbors import NeighborCache
from lamella.physics.gas import EnclosedGas
from lamella.physics.thickness import match_volume
from lamella.stages.geometry import geometry, with_curvature
from lamella.state import FilmState
from lamella.topology.edges import dilated
from lamella.topology.resample import ResampleBudgetError, resample
from lamella.topology.transitions import capture_droplets, drip, neighbourhood_stats, to_droplets
from lamella.workspace import Workspace

__all__ = ["TOPOLOGY_EVENTS", "change_topology", "move_droplets"]

TOPOLOGY_EVENTS = ("ruptures", "ruptured_particles", "film_to_droplet", "drips", "droplet_to_film",
                   "droplet_coalescence", "inserted", "merged", "gas_released")
"""The topology event counts of ``Simulation.events`` (``diagnostics()["events"]``)."""


def move_droplets(model: Model, drops: DropletState, time: float, dt: float) -> DropletState:
    """The droplets after a step of ``dt`` (s) from ``time`` (s): gravity at ``time``, the air's
    drag (implicit), obstacles."""
    drops = drops.copy()
    if drops.count == 0:
        return drops
    p, t = model.params, model.topology
    drops.velocities += dt * p.gravity_at(time)
    speed = np.sqrt((drops.velocities**2).sum(axis=1))
    drops.velocities *= drag_factor(drops.radii, speed, dt, t.air_density, t.air_viscosity,
                                    p.density)[:, None]
    for obstacle in model.boundaries.obstacles:
        obstacle.project(drops.positions, drops.velocities, dt, 0.0)
    drops.positions += dt * drops.velocities
    return drops


def change_topology(model: Model, film: FilmState, ws: Workspace, drops: DropletState,
                    gases: list[EnclosedGas], step: int, time: float, new_time: float,
                    events: dict[str, int], neighbor_cache: NeighborCache | None = None
                    ) -> tuple[FilmState, Workspace, DropletState, list[EnclosedGas]]:
    """The film, its workspace, the droplets and the gases after the topology changes of the
    step from ``time`` to ``new_time`` (s). Counts go into ``events``; ``events["film_gone"]``
    is set when no film is left. ``neighbor_cache``: as for ``stages.geometry.geometry``."""
    t, spacing = model.topology, model.spacing

    def rebuild(changed: FilmState) -> Workspace:
        """The workspace of ``changed`` without its height fit (``with_curvature`` adds it to
        the one returned)."""
        return geometry(model, changed, step, strict=False, neighbor_cache=neighbor_cache,
                        curvature=False)

    # a scene rupture acts in the step whose interval [t, t + dt) holds its time
    due = [e for e in model.ruptures if time <= e.time < new_time]
    nearest = None
    for _ in range(4):  # a conversion can leave neighbours without film: repeat
        f = ws
        free = ~wire_mask(film)
        convert = free & f.defects
        events["film_to_droplet"] += int(convert.sum())
        opened = np.zeros(film.count, dtype=bool)
        for event in due:
            opened |= free & (np.linalg.norm(film.positions - np.asarray(event.center),
                                             axis=1) <= event.radius)
            events["ruptures"] += 1
        due = []
        thin = free & (f.thickness < t.critical_thickness) & ~opened
        if thin.any():
            events["ruptures"] += 1
        opened |= thin
        events["ruptured_particles"] += int(opened.sum())
        nb = ws.surface.neighbors
        free_neighbors, nearest = neighbourhood_stats(nb.offsets, nb.indices, film.positions,
                                                      free)
        lonely = free & ~convert & (free_neighbors - 1 < t.min_neighbors)
        shed = lonely & ~opened & ~convert
        events["film_to_droplet"] += int(shed.sum())
        convert |= opened | shed
        if not convert.any():
            break
        if convert.all():  # no film is left: its largest particle stays, frozen
            convert[int(np.argmax(film.volumes))] = False
            events["film_gone"] = 1
        # a closed film with a hole holds no gas any more
        holes = convert & (ws.surface.neighbor_counts - 1 >= t.min_neighbors)
        kept = [g for g in gases if not holes[g.particles].any()]
        events["gas_released"] += len(gases) - len(kept)
        film, drops, origin = to_droplets(film, drops, convert)
        nearest = None  # of the particles before the conversion
        gases = remap_gases(kept, origin, convert.size, events)
        ws = rebuild(film)
        if events.get("film_gone"):
            return film, with_curvature(ws), drops, []
    # a closed film torn open without a conversion (its particles pulled apart) has a free
    # edge: it holds no gas any more either
    kept = [g for g in gases if not (ws.edge_weight[g.particles] > 0.5).any()]
    events["gas_released"] += len(gases) - len(kept)
    gases = kept
    f = ws
    free = ~wire_mask(film)
    nb = f.surface.neighbors  # a rim (an edge particle in the support) keeps its liquid
    inside = dilated(nb.offsets, nb.indices, f.edge_weight) <= 0.5
    if inside.any():  # liquid gathered beyond what a film particle holds drips off
        limit = t.rim_thickness_ratio * float(np.median(f.thickness[inside]))
        heavy = free & inside & (f.thickness > limit)
        if heavy.any():
            film, drops = drip(film, drops, f.thickness, np.full(film.count, limit), heavy)
            events["drips"] += int(heavy.sum())
            ws = rebuild(film)
            f = ws
    interior = (f.edge_weight == 0.0) & ~wire_mask(film)
    film, drops, captured = capture_droplets(film, drops, interior, spacing, t.droplet_capture)
    events["droplet_to_film"] += captured
    drops, merged = coalesce(drops)
    events["droplet_coalescence"] += merged
    # edge particles' areas are not measured well (their support is cut): never split
    areas = np.where(f.edge_weight > 0.0, np.minimum(f.areas, spacing**2), f.areas)
    if nearest is None:  # drips and captures move no particle: only conversions do
        nearest = neighbourhood_stats(ws.surface.neighbors.offsets, ws.surface.neighbors.indices,
                                      film.positions, ~wire_mask(film))[1]
    if step % t.resample_every == 0 and (
            (areas > (t.split_factor * spacing) ** 2).any()
            or (nearest < t.merge_factor * spacing).any()):
        try:
            result = resample(film, areas, spacing, split_factor=t.split_factor,
                              merge_factor=t.merge_factor, max_particles=model.budget)
        except ResampleBudgetError as exc:
            raise SimulationError(step, "particle count", -1, f"is over the budget: "
                                  f"{exc}") from None
        if result.inserted or result.merged:
            events["inserted"] += result.inserted
            events["merged"] += result.merged
            origin = result.origin.copy()
            origin[origin < 0] = result.merged_pairs[:, 0]
            gases = remap_gases(gases, origin, film.count, events)
            film = result.state
    if captured or events["inserted"] or events["merged"]:
        ws = rebuild(film)
    film.thickness = match_volume(film.thickness, ws.thickness, film.volumes)
    # the intermediate geometries above skip the height fit; the next step's forces need it
    return film, with_curvature(ws), drops, gases


def remap_gases(gases: list[EnclosedGas], origin: np.ndarray, old_count: int,
                events: dict[str, int]) -> list[EnclosedGas]:
    """The gases with their particle indices renumbered: new particle k belongs to a gas when
    the old particle it comes from (``origin[k]``) did. A gas left with fewer than 4 particles
    is released (counted in ``events``). Their meshes are dropped: the next gas stage meshes
    them anew, keeping the volume continuous."""
    remapped = []
    for gas in gases:
        member = np.zeros(old_count, dtype=bool)
        member[gas.particles] = True
        idx = np.flatnonzero(member[origin])
        if idx.size >= 4:
            remapped.append(dataclasses.replace(gas, particles=idx, triangles=None))
        else:
            events["gas_released"] += 1
    return remapped
