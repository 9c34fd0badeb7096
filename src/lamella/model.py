"""``Model``: what a simulation is made of and never changes while it runs.

Built once (``Model.build``) from the film at t = 0: the physical and numerical parameters, the
force terms (``lamella.terms``), the topology parameters and rupture events, the wires with their
rest positions and motions, obstacles and scene forces, the spacing, the support radius and the
particle budget. Frozen: stepping never writes to it. What changes is the ``SimState``
(``lamella.state``); what a step derives from the state lives in a ``Workspace``
(``lamella.workspace``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lamella.boundary import (
    CircleRim,
    Fixed,
    Obstacle,
    PolygonRim,
    Rim,
    Rotation,
    ScriptedPath,
    Translation,
)
from lamella.params import FilmParameters
from lamella.physics.external import ExternalForce
from lamella.state import FilmState, ParticleFlag
from lamella.terms import Term, default_terms
from lamella.topology.params import Rupture, TopologyParameters

__all__ = ["Boundaries", "Model", "Motion", "Wire", "wire_mask"]

Motion = Fixed | Translation | Rotation | ScriptedPath


@dataclass(frozen=True, eq=False)
class Wire:
    """A wire: the particles on it, how it moves, and the state's rims that move with it.

    Attributes:
        particles: indices of the particles on the wire (their positions at t = 0 are the rest
            positions of the motion).
        motion: ``Fixed()``, ``Translation``, ``Rotation`` or ``ScriptedPath``.
        rims: indices into ``FilmState.rims`` of the wire's geometry (for the rim ghosts).
    """

    particles: np.ndarray
    motion: Motion = field(default_factory=Fixed)
    rims: tuple[int, ...] = ()


@dataclass
class Boundaries:
    """What holds and pushes the film.

    Attributes:
        motion: how all wire particles (``ParticleFlag.RIM`` or ``FIXED``) and the state's rims
            move, when ``wires`` is empty.
        wires: wires moving each their own way (two rings pulled apart); wire particles in no
            listed wire stay fixed.
        obstacles: analytic solids the particles cannot enter (free slip).
        forces: scene forces, ``force(time, state) -> (N, 3)`` accelerations in m/s^2.
        contact_margin: distance from an obstacle at which contact starts, m (default: half the
            particle spacing).
    """

    motion: Motion = field(default_factory=Fixed)
    wires: tuple[Wire, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    forces: tuple[ExternalForce, ...] = ()
    contact_margin: float | None = None


def wire_mask(film: FilmState) -> np.ndarray:
    """The particles whose motion is prescribed (``RIM`` or ``FIXED``), (N,) bool."""
    return film.has_flag(ParticleFlag.RIM) | film.has_flag(ParticleFlag.FIXED)


@dataclass(frozen=True, eq=False)
class _ResolvedWire:
    slots: np.ndarray  # indices among the wire particles (in their order in the state)
    rest: np.ndarray  # (k, 3) rest positions, m
    motion: Motion


@dataclass(frozen=True, eq=False)
class Model:
    """The frozen description of a simulation (see the module docstring).

    Attributes:
        params: physical and numerical parameters of the film.
        terms: the force group: the terms summed each step, in order (``lamella.terms``).
        topology: rupture, transitions, resampling.
        boundaries: wires' motions, obstacles, scene forces.
        ruptures: scene events that open holes.
        spacing: the nominal particle spacing dx, m.
        support_radius: the kernel support r_c = support_factor x dx, m.
        budget: the most film particles resampling may make.
        wire_count: the number of wire particles (RIM or FIXED); they keep their order.
        rims: the rims at rest (t = 0).
    """

    params: FilmParameters
    terms: tuple[Term, ...]
    topology: TopologyParameters
    boundaries: Boundaries
    ruptures: tuple[Rupture, ...]
    spacing: float
    support_radius: float
    budget: int
    wire_count: int
    rims: tuple[Rim, ...]
    _wires: tuple[_ResolvedWire, ...]
    _wire_rest: np.ndarray
    _rim_motion: dict[int, Motion]

    @classmethod
    def build(cls, film: FilmState, params: FilmParameters | None = None,
              boundaries: Boundaries | None = None, *, terms: Sequence[Term] | None = None,
              topology: TopologyParameters | None = None,
              ruptures: Sequence[Rupture] = ()) -> Model:
        """The model of a simulation whose film at t = 0 is ``film``; checks every argument
        (ValueError naming it)."""
        params = FilmParameters() if params is None else params
        if not isinstance(params, FilmParameters):
            raise ValueError(f"params: {type(params).__name__}; allowed: FilmParameters")
        boundaries = Boundaries() if boundaries is None else boundaries
        topology = TopologyParameters() if topology is None else topology
        if not isinstance(topology, TopologyParameters):
            raise ValueError(f"topology: {type(topology).__name__}; allowed: "
                             "TopologyParameters")
        ruptures = tuple(ruptures)
        for k, event in enumerate(ruptures):
            if not isinstance(event, Rupture):
                raise ValueError(f"ruptures[{k}]: {type(event).__name__}; allowed: Rupture")
        terms = default_terms() if terms is None else tuple(terms)
        for k, term in enumerate(terms):
            if not isinstance(term, Term):
                raise ValueError(f"terms[{k}]: {type(term).__name__}; allowed: a "
                                 "lamella.terms.Term")
        typical = float(np.median(film.thickness))
        if topology.enabled and topology.critical_thickness >= typical:
            raise ValueError(f"topology.critical_thickness: {topology.critical_thickness!r}"
                             f" m; allowed: below the film's thickness ({typical:.4g} m, its "
                             "median), or the whole film ruptures at once")
        budget = 4 * film.count if topology.max_particles is None else topology.max_particles
        spacing = film.nominal_spacing
        wires, wire_rest, rim_motion = _resolve_wires(film, boundaries)
        moving = [type(w.motion).__name__ for w in wires if not isinstance(w.motion, Fixed)]
        if params.hold_particles and moving:
            raise ValueError(f"solver.hold_particles: true holds every particle, but a wire "
                             f"moves ({moving[0]}); allowed: fixed wires only")
        return cls(params=params, terms=terms, topology=topology, boundaries=boundaries,
                   ruptures=ruptures, spacing=spacing,
                   support_radius=params.support_factor * spacing, budget=budget,
                   wire_count=int(np.count_nonzero(wire_mask(film))), rims=film.rims,
                   _wires=wires, _wire_rest=wire_rest, _rim_motion=rim_motion)

    def term(self, kind: type[Term]) -> Term | None:
        """The model's term of class ``kind`` (None if the force group has none)."""
        return next((t for t in self.terms if isinstance(t, kind)), None)

    def wire_kinematics(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m) and velocities (m/s) of all wire particles at ``time`` (s)."""
        x = self._wire_rest.copy()
        v = np.zeros_like(x)
        for wire in self._wires:
            x[wire.slots], v[wire.slots] = wire.motion.at(wire.rest, time)
        return x, v

    def rims_at(self, time: float) -> tuple[Rim, ...]:
        """The rims moved with their wires to ``time`` (s)."""
        moved = []
        for k, rim in enumerate(self.rims):
            motion = self._rim_motion.get(k)
            if motion is None or isinstance(motion, Fixed):
                moved.append(rim)
            elif isinstance(rim, CircleRim):
                x, _ = motion.at(np.array([rim.center, rim.center + rim.axis]), time)
                moved.append(CircleRim(x[0], rim.radius, x[1] - x[0]))
            else:
                moved.append(PolygonRim(motion.at(rim.vertices, time)[0], rim.closed))
        return tuple(moved)

    def misfit(self, film: FilmState, gases, whose: str = "the model") -> str | None:
        """Why a film and its gases cannot continue this model (None if they can): its wire
        particles (RIM or FIXED) must be the model's, and every gas must index the film."""
        wires = int(np.count_nonzero(wire_mask(film)))
        if wires != self.wire_count:
            return f"{wires} wire particles (RIM or FIXED); {whose} has {self.wire_count}"
        for k, gas in enumerate(gases):
            particles = gas.particles
            if particles.size and not 0 <= particles.min() <= particles.max() < film.count:
                return f"gases[{k}].particles: indices outside the {film.count} particles"
        return None

    @property
    def contact_margin(self) -> float:
        """Distance from an obstacle at which contact starts, m."""
        margin = self.boundaries.contact_margin
        return 0.5 * self.spacing if margin is None else margin


def _resolve_wires(film: FilmState, boundaries: Boundaries):
    """(wires resolved to slots among the wire particles, their rest positions, the motion of
    each rim)."""
    on_wire = np.flatnonzero(wire_mask(film))
    slot = np.full(film.count, -1)
    slot[on_wire] = np.arange(on_wire.size)
    wires = boundaries.wires or (
        Wire(on_wire, boundaries.motion, tuple(range(len(film.rims)))),)
    resolved = []
    for k, wire in enumerate(wires):
        idx = np.asarray(wire.particles)
        if not np.issubdtype(idx.dtype, np.integer) or idx.ndim != 1 or (
                idx.size and (idx.min() < 0 or idx.max() >= film.count
                              or (slot[idx] < 0).any())):
            raise ValueError(f"wires[{k}].particles: allowed: indices of particles flagged "
                             "RIM or FIXED")
        bad = [r for r in wire.rims if not 0 <= r < len(film.rims)]
        if bad:
            raise ValueError(f"wires[{k}].rims: {bad}; allowed: indices into the "
                             f"{len(film.rims)} rims of the state")
        resolved.append(_ResolvedWire(slot[idx], film.positions[idx].copy(), wire.motion))
    rim_motion = {r: wire.motion for wire in wires for r in wire.rims}
    return tuple(resolved), film.positions[on_wire].copy(), rim_motion
