"""Parameters of the topology changes (rupture, film <-> droplet transitions, resampling) and the
scene's rupture events. SI units; every factor that is not physics is named here with its
meaning (docs/design/topology.md has the measurements behind the defaults)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["Rupture", "TopologyParameters"]


def _real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and \
        math.isfinite(float(value))


@dataclass(frozen=True)
class TopologyParameters:
    """How the film changes its topology.

    Physics:
        critical_thickness: a free film particle thinner than this ruptures (its liquid becomes
            a droplet and a hole opens), m (> 0; black films are 5-30 nm thick).
        air_density: air around the droplets, kg/m^3 (>= 0), for their drag.
        air_viscosity: air's dynamic viscosity, Pa s (>= 0), for the droplets' drag.

    Numerics:
        enabled: change topology at all (False: the film keeps its particles; free edges still
            feel their tension).
        shock_viscosity: alpha of the Monaghan artificial viscosity on approaching pairs in the
            free-edge band (the retracting rim is a shock, PHYSICS.md 3c), - (>= 0).
        rim_thickness_ratio: an edge particle thicker than this x the film's median thickness
            sheds its liquid as a droplet (rim liquid that piles up); an interior particle
            thicker than that keeps it and drips the rest, - (> 1).
        min_neighbors: a free particle with fewer film neighbours has left the film and becomes
            a droplet (>= 1).
        split_factor: a free particle whose spacing sqrt(A) exceeds this x the target spacing
            is split in two, - (> 1).
        merge_factor: free particles closer than this x the target spacing merge (collapsed
            pairs), - (0 < f < 1).
        resample_every: resample every this many steps (>= 1).
        max_particles: the particle budget; resampling beyond it stops the run with a message
            (None: 4 x the initial count).
        droplet_capture: a droplet merges back into the film when its centre is closer to a
            film particle (with a full film neighbourhood) than its radius plus this x the
            spacing, - (>= 0).
    """

    enabled: bool = True
    critical_thickness: float = 1e-8
    air_density: float = 1.2
    air_viscosity: float = 1.8e-5
    shock_viscosity: float = 1.0
    rim_thickness_ratio: float = 4.0
    min_neighbors: int = 3
    split_factor: float = 1.6
    merge_factor: float = 0.4
    resample_every: int = 1
    max_particles: int | None = None
    droplet_capture: float = 0.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled: {self.enabled!r}; allowed: true or false")
        rules = {
            "critical_thickness": (">", 0.0, "m"), "air_density": (">=", 0.0, "kg/m^3"),
            "air_viscosity": (">=", 0.0, "Pa s"), "shock_viscosity": (">=", 0.0, "-"),
            "rim_thickness_ratio": (">", 1.0, "-"),
            "split_factor": (">", 1.0, "-"), "droplet_capture": (">=", 0.0, "-"),
        }
        for name, (op, bound, unit) in rules.items():
            value = getattr(self, name)
            if not (_real(value) and (value > bound if op == ">" else value >= bound)):
                raise ValueError(f"{name}: {value!r}; allowed: a finite value {op} {bound} {unit}")
        if not (_real(self.merge_factor) and 0.0 < self.merge_factor < 1.0):
            raise ValueError(f"merge_factor: {self.merge_factor!r}; allowed: 0 < f < 1")
        for name in ("min_neighbors", "resample_every"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                    and value >= 1):
                raise ValueError(f"{name}: {value!r}; allowed: an integer >= 1")
        if self.max_particles is not None and not (
                isinstance(self.max_particles, numbers.Integral)
                and not isinstance(self.max_particles, bool) and self.max_particles >= 1):
            raise ValueError(f"max_particles: {self.max_particles!r}; allowed: an integer >= 1 "
                             "or None")

    def replace(self, **changes: object) -> TopologyParameters:
        """A copy with some fields changed (checked again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return TopologyParameters(**values)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Rupture:
    """A scene event: at ``time`` (s, >= 0) every free film particle within ``radius`` (m, > 0)
    of ``center`` (m, world frame) ruptures: its liquid becomes a droplet and a hole opens."""

    time: float
    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        if not (_real(self.time) and self.time >= 0.0):
            raise ValueError(f"time: {self.time!r}; allowed: a finite value >= 0 s")
        if not (_real(self.radius) and self.radius > 0.0):
            raise ValueError(f"radius: {self.radius!r}; allowed: a finite value > 0 m")
        center = np.asarray(self.center, dtype=np.float64)
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise ValueError(f"center: {self.center!r}; allowed: three finite numbers, m")
        object.__setattr__(self, "center", tuple(float(c) for c in center))
