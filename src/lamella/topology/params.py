"""Parameters of the topology changes (rupture, film <-> droplet transitions, resampling) and the
scene's rupture events. SI units; every factor that is not physics is named here with its
meaning and bounds (docs/design/topology.md has the measurements behind the defaults)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from lamella.parameters import check, parameter

__all__ = ["Rupture", "TopologyParameters"]


def _real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and \
        math.isfinite(float(value))


@dataclass(frozen=True)
class TopologyParameters:
    """How the film changes its topology; each field's unit, bounds and description are in its
    declaration (scene table ``[topology]``, one key per field)."""

    enabled: bool = parameter(
        True, unit="", description="Change topology at all (false: the film keeps its "
        "particles; free edges still feel their tension).")
    critical_thickness: float = parameter(
        1e-8, unit="m", gt=0, description="A free film particle thinner than this ruptures (its "
        "liquid becomes a droplet and a hole opens); black films are 5-30 nm thick; below "
        "film.thickness.")
    air_density: float = parameter(1.2, unit="kg/m^3", ge=0,
                                   description="Air around the droplets, for their drag.")
    air_viscosity: float = parameter(1.8e-5, unit="Pa s", ge=0,
                                     description="Air's dynamic viscosity, for the droplets' "
                                     "drag.")
    shock_viscosity: float = parameter(
        1.0, unit="-", ge=0, description="Alpha of the Monaghan artificial viscosity on "
        "approaching pairs in the free-edge band (the retracting rim is a shock, PHYSICS.md "
        "3c).")
    rim_thickness_ratio: float = parameter(
        4.0, unit="-", gt=1, description="An interior particle (edge weight <= 1/2) thicker "
        "than this x the film's median thickness keeps that thickness and drips the rest as a "
        "droplet. A free edge's rim keeps the liquid it gathers (its momentum balance is "
        "Taylor-Culick's; docs/design/topology.md).")
    min_neighbors: int = parameter(
        3, unit="particles", ge=1, integer=True, description="A free particle with fewer film "
        "neighbours has left the film and becomes a droplet.")
    split_factor: float = parameter(
        1.6, unit="-", gt=1, description="A free particle whose spacing sqrt(A) exceeds this x "
        "the target spacing is split in two.")
    merge_factor: float = parameter(
        0.4, unit="-", gt=0, lt=1, description="Free particles closer than this x the target "
        "spacing merge (collapsed pairs).")
    resample_every: int = parameter(1, unit="steps", ge=1, integer=True,
                                    description="Resample every this many steps.")
    max_particles: int | None = parameter(
        None, unit="particles", ge=1, integer=True, optional=True,
        description="The particle budget: resampling beyond it stops the run with a message "
        "(default: 4 x the initial count).")
    droplet_capture: float = parameter(
        0.5, unit="-", ge=0, description="A droplet merges back into the film when its centre "
        "is closer to a film particle (with a full neighbourhood) than its radius plus this x "
        "the spacing.")

    def __post_init__(self) -> None:
        check(self)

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
