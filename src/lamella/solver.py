"""``Simulation``: the one place that orders the stages of a film step.

A simulation is a frozen ``Model`` (parameters, force terms, wires, events), a ``SimState``
(exactly what a checkpoint holds) and the ``Workspace`` derived from it. One step (leapfrog:
forces from the positions at t, the velocities from t - dt_last / 2 to t + dt / 2, then the
positions to t + dt), in ``Simulation._step``:

1. forces: the model's terms (``lamella.terms``) summed in registry order: Marangoni (with the
   free-edge closure), viscosity, optional Trouton viscosity and thickness capillarity, gravity
   and scene forces, the capillary pressure along the normal; the normal part is divided by the
   film's mass plus the air's (``stages.forces``);
2. gas: the implicit excess pressure q of each bubble, a += q / (rho h + m_air) n
   (``stages.gas``);
3. integrate: kick v += (dt_last + dt) / 2 a, the regulariser (filter terms), wires'
   prescribed motion, obstacle contact, drift x += dt v (or the XSPH-smoothed velocity)
   (``stages.integrate``);
4. transport: surfactant diffusion, the advected thickness, particle shifting, drainage
   (``stages.transport``);
5. geometry: the workspace of the new film (``stages.geometry``), and the advected thickness
   scaled to the particles' liquid volume with the new areas;
6. topology: droplets, ruptures, transitions, resampling (``stages.topology``).

Checks for non-finite values and speeds above ``max_speed`` run inside the stages; a failing
step raises ``SimulationError`` naming the step, the quantity and the particle, and leaves the
state at the last good step.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time
from collections.abc import Callable, Sequence

import numpy as np

from lamella._validate import seed as as_seed
from lamella.backends.numba.fields import row_lengths
from lamella.droplets import DropletState, coalesce
from lamella.errors import SimulationError
from lamella.model import Boundaries, Model, Wire
from lamella.neighbors import NeighborCache
from lamella.params import FilmParameters
from lamella.physics import gas as gas_model
from lamella.physics.drainage import drainage_bounds
from lamella.physics.surfactant import free_energy
from lamella.physics.thickness import match_volume
from lamella.stages.forces import forces
from lamella.stages.gas import gas_pressure
from lamella.stages.geometry import geometry
from lamella.stages.integrate import integrate
from lamella.stages.topology import TOPOLOGY_EVENTS, change_topology, move_droplets
from lamella.stages.transport import transport
from lamella.state import Clock, FilmState, SimState
from lamella.terms import Term
from lamella.topology.params import Rupture, TopologyParameters
from lamella.workspace import Workspace

__all__ = ["STAGES", "TOPOLOGY_EVENTS", "Boundaries", "Simulation", "SimulationError", "Wire"]

STAGES: tuple[Callable, ...] = (forces, gas_pressure, integrate, transport, geometry,
                                change_topology)
"""The stages of a step, in order; ``Simulation.timings`` is keyed by their names."""

SOLVER_EVENTS = ("degenerate_frames", "failed_fits", "contacts")
"""The solver's own counts in ``Simulation.events``, beside ``TOPOLOGY_EVENTS``."""


class Simulation:
    """A film in motion.

    Args:
        state: the particles at t = 0 (copied).
        params: physical and numerical parameters (default: a soap film).
        boundaries: wires' motion, obstacles, scene forces.
        terms: the force group (default ``lamella.terms.default_terms()``; e.g.
            ``default_terms(Hyperviscosity(factor=0.0), TroutonViscosity())``).
        enclosed: the closed films that hold gas: a sequence of particle index arrays (or
            ``EnclosedGas`` objects), or "all" for a state that is one bubble. A gas given as
            indices starts at rest with its Laplace pressure q = 2 <gamma kappa>.
        outside_pressure: p_out around the bubbles, Pa.
        adiabatic_index: 1 for isothermal gas, 1.4 for adiabatic air.
        gas_reference: point of the gas volume's divergence theorem, m (on the wall for a half
            bubble; default the particles' centroid).
        seed: seed of ``rng``, the random stream of stochastic scene forces (checkpointed).
        topology: rupture, film <-> droplet transitions and resampling (default: on, with the
            documented defaults of ``TopologyParameters``).
        ruptures: scene events that open holes (``Rupture``: time, centre, radius).

    ``model`` is the frozen description, ``sim_state`` the ``SimState`` (what a checkpoint
    holds), ``workspace`` the fields derived from it. The properties ``state`` (the film),
    ``droplets``, ``gas``, ``time``, ``steps``, ``dt``, ``dt_bound``, ``events``, ``rng`` and
    ``film_gone`` read the SimState; ``snapshot()`` and ``restore()`` copy and set it.
    """

    def __init__(
        self,
        state: FilmState,
        params: FilmParameters | None = None,
        boundaries: Boundaries | None = None,
        *,
        terms: Sequence[Term] | None = None,
        enclosed: str | Sequence[np.ndarray | gas_model.EnclosedGas] = (),
        outside_pressure: float = gas_model.ATMOSPHERE,
        adiabatic_index: float = 1.0,
        gas_reference: np.ndarray | None = None,
        seed: int = 0,
        topology: TopologyParameters | None = None,
        ruptures: Sequence[Rupture] = (),
    ) -> None:
        if not isinstance(state, FilmState):
            raise ValueError(f"state: {type(state).__name__}; allowed: a lamella.FilmState")
        model = Model.build(state, params, boundaries, terms=terms, topology=topology,
                            ruptures=ruptures)
        self._setup(model, state, enclosed, outside_pressure, adiabatic_index, gas_reference,
                    seed)

    @classmethod
    def from_model(cls, model: Model, state: FilmState, *,
                   enclosed: str | Sequence[np.ndarray | gas_model.EnclosedGas] = (),
                   outside_pressure: float = gas_model.ATMOSPHERE, adiabatic_index: float = 1.0,
                   gas_reference: np.ndarray | None = None, seed: int = 0) -> Simulation:
        """The simulation of ``model`` (``Model.build(state, ...)``) starting from the film
        ``state`` at t = 0; the other arguments as for ``Simulation``."""
        sim = cls.__new__(cls)
        sim._setup(model, state, enclosed, outside_pressure, adiabatic_index, gas_reference,
                   seed)
        return sim

    def _setup(self, model: Model, state: FilmState, enclosed, outside_pressure: float,
               adiabatic_index: float, gas_reference, seed: int) -> None:
        seed = as_seed(seed)
        film = state.copy()
        self.neighbor_cache = NeighborCache()
        """The neighbour search kept across steps (a Verlet list with a skin: the same lists as
        a fresh search; ``searches`` and ``reuses`` count how often each happened)."""
        try:
            ws = geometry(model, film, 0, neighbor_cache=self.neighbor_cache)
        except SimulationError as exc:
            field = "positions" if exc.quantity == "neighbour count" else "surfactant_amount"
            raise ValueError(f"{field}: particle {exc.particle}: its {exc.quantity} "
                             f"{exc.detail}") from None
        gases = _initial_gases(enclosed, film, ws, outside_pressure, adiabatic_index,
                               gas_reference)
        events = dict.fromkeys(SOLVER_EVENTS + TOPOLOGY_EVENTS, 0)
        self.model = model
        self.timings: dict[str, float] = {stage.__name__: 0.0 for stage in STAGES}
        """Wall time spent in each stage of ``step``, s, accumulated."""
        self._state = SimState(film=film, gases=gases, events=events,
                               rng=np.random.default_rng(seed), fields=ws.fields)
        self._workspace = ws

    # --- the state and what it is made of ---------------------------------------------------

    @property
    def sim_state(self) -> SimState:
        """The current ``SimState`` (not a copy: do not change it; ``snapshot`` copies)."""
        return self._state

    @property
    def workspace(self) -> Workspace:
        """The fields derived from the current state (surface, thickness, areas, ...)."""
        return self._workspace

    def snapshot(self) -> SimState:
        """A deep copy of the current state, for ``restore``."""
        return self._state.copy()

    def restore(self, state: SimState, workspace: Workspace | None = None) -> None:
        """Make ``state`` the current state (it is not copied). Its workspace is rebuilt from
        the film (a pure function of it) unless given, and takes the state's stored ``fields``
        where they exist (``SimState.fields`` says why). ValueError if the film's wire
        particles are not the model's or a gas indexes outside the film."""
        film = state.film
        problem = self.model.misfit(film, state.gases)
        if problem is not None:
            raise ValueError(f"state: {problem}")
        if workspace is None:
            workspace = geometry(self.model, film, state.clock.steps,
                                 strict=not self.model.topology.enabled,
                                 neighbor_cache=self.neighbor_cache)
            if state.fields is not None:
                workspace = Workspace.of(workspace.surface, state.fields, workspace.wire)
        state.fields = workspace.fields
        self._state, self._workspace = state, workspace

    @property
    def state(self) -> FilmState:
        """The film's particles."""
        return self._state.film

    @property
    def droplets(self) -> DropletState:
        """The liquid that has left the film."""
        return self._state.droplets

    @property
    def gas(self) -> list[gas_model.EnclosedGas]:
        """The enclosed gases."""
        return self._state.gases

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._state.clock.time

    @property
    def steps(self) -> int:
        """Steps taken since t = 0."""
        return self._state.clock.steps

    @property
    def dt(self) -> float:
        """The last step's dt, s."""
        return self._state.clock.dt

    @property
    def dt_bound(self) -> str:
        """The name of the bound that set the last dt."""
        return self._state.clock.dt_bound

    @property
    def events(self) -> dict[str, int]:
        """Counts: degenerate frames, failed fits, obstacle contacts and the topology events."""
        return self._state.events

    @property
    def rng(self) -> np.random.Generator:
        """The random stream of stochastic scene forces (checkpointed)."""
        return self._state.rng

    @property
    def film_gone(self) -> bool:
        """True once the whole film has turned into droplets: steps move only the droplets."""
        return self._state.film_gone

    @property
    def params(self) -> FilmParameters:
        return self.model.params

    @property
    def topology(self) -> TopologyParameters:
        return self.model.topology

    @property
    def boundaries(self) -> Boundaries:
        return self.model.boundaries

    @property
    def ruptures(self) -> tuple[Rupture, ...]:
        return self.model.ruptures

    @property
    def spacing(self) -> float:
        """The nominal particle spacing, m."""
        return self.model.spacing

    @property
    def support_radius(self) -> float:
        """The kernel support radius, m."""
        return self.model.support_radius

    # --- time step --------------------------------------------------------------------------

    def time_step_bounds(self) -> dict[str, float]:
        """Every stability bound on dt, s (before the Courant factor), by name: advection,
        the terms' bounds (flexural, marangoni, viscous, ...), surfactant diffusion, drainage
        and the last step's force (with ``hold_particles``: diffusion and drainage only)."""
        model, state, ws, dx = self.model, self._state, self._workspace, self.model.spacing
        bounds = {}
        p = model.params
        if not p.hold_particles:  # held particles feel no force: only transport's bounds
            speed = float(row_lengths(state.film.velocities).max())
            if speed > 0.0:
                bounds["advection"] = dx / speed
            for term in model.terms:
                for name, value in term.dt_bounds(model, state, ws).items():
                    bounds[name] = min(value, bounds.get(name, math.inf))
        if p.surface_diffusivity > 0.0:
            bounds["diffusion"] = dx * dx / (4.0 * p.surface_diffusivity)
        if p.drainage:
            bounds.update(drainage_bounds(ws.thickness, ws.surface_tension,
                                          p.gravity_at(state.clock.time), p.density,
                                          p.viscosity, dx))
        if state.clock.last_acceleration > 0.0:
            bounds["force"] = math.sqrt(dx / state.clock.last_acceleration)
        return bounds

    def stable_dt(self) -> tuple[float, str]:
        """courant x the smallest bound, capped at ``max_dt``; and the bound's name."""
        p = self.params
        if self.film_gone:  # droplets only: a spacing per step at the fastest droplet
            speed = float(np.sqrt((self.droplets.velocities**2).sum(axis=1)).max(initial=0.0))
            if speed > 0.0 and self.spacing / speed < p.max_dt:
                return p.courant * self.spacing / speed, "droplet advection"
            return p.max_dt, "max_dt"
        bounds = self.time_step_bounds()
        if not bounds:  # held particles without drainage or diffusion: nothing bounds dt
            return p.max_dt, "max_dt"
        name = min(bounds, key=bounds.get)
        dt = p.courant * bounds[name]
        if dt > p.max_dt:
            return p.max_dt, "max_dt"
        return dt, name

    # --- the step ---------------------------------------------------------------------------

    def step(self, dt: float | None = None) -> float:
        """Advance one step of ``dt`` s (default: the stable dt); returns the dt taken."""
        stable, bound = self.stable_dt()
        if dt is None:
            return self._step(stable, bound)
        if not (isinstance(dt, numbers.Real) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: {dt!r}; allowed: a finite value > 0 s")
        return self._step(float(dt), "given")

    def _timed(self, stage: Callable, *args, **kwargs):
        start = time.perf_counter()
        result = stage(*args, **kwargs)
        self.timings[stage.__name__] += time.perf_counter() - start
        return result

    def _step(self, dt: float, bound: str) -> float:
        model, state, ws = self.model, self._state, self._workspace
        if state.film_gone:
            return self._droplet_step(dt, bound)
        step, new_time = state.clock.steps + 1, state.clock.time + dt
        run = self._timed
        # leapfrog: the velocities live half a step behind the positions, so the kick that
        # carries them from t - dt_last / 2 to t + dt / 2 spans the mean of the two steps (the
        # initial velocities count as half a step before t = 0: the first kick is dt)
        last = state.clock.dt
        kick_dt = 0.5 * (last + dt) if last > 0.0 else dt
        if model.params.hold_particles:  # no forces, no motion: the film as it is
            positions, gases, contacts = state.film.positions.copy(), state.gases, 0
            velocities = np.zeros_like(state.film.velocities)
            acceleration = velocities
        else:
            tangential, normal, inertia = run(forces, model, state, ws)
            normal, gases = run(gas_pressure, state, ws, normal, inertia, kick_dt, dt)
            positions, velocities, acceleration, contacts = run(
                integrate, model, state, ws, tangential, normal, kick_dt, dt, step)
        film = run(transport, model, state, ws, positions, velocities, dt, step)
        enabled = model.topology.enabled
        cache = self.neighbor_cache
        ws_next = run(geometry, model, film, step, strict=not enabled, neighbor_cache=cache)
        film.thickness = match_volume(film.thickness, ws_next.thickness, film.volumes)
        events = dict.fromkeys(TOPOLOGY_EVENTS, 0)
        drops = move_droplets(model, state.droplets, state.clock.time, dt)
        if enabled:
            film, ws_next, drops, gases = run(change_topology, model, film, ws_next, drops,
                                              gases, step, state.clock.time, new_time, events,
                                              neighbor_cache=cache)
        free = ws.free
        counts = dict(state.events)
        for name, count in events.items():
            if name != "film_gone":
                counts[name] += count
        counts["degenerate_frames"] += ws.surface.degenerate_frames
        counts["failed_fits"] += ws.surface.failed_fits
        counts["contacts"] += contacts
        clock = Clock(time=new_time, steps=step, dt=dt, dt_bound=bound,
                      last_acceleration=float(row_lengths(acceleration)[free].max()
                                              if free.any() else 0.0))
        self._state = SimState(film=film, droplets=drops, gases=gases, clock=clock,
                               events=counts, rng=state.rng,
                               film_gone=bool(events.get("film_gone", 0)),
                               fields=ws_next.fields)
        self._workspace = ws_next
        return dt

    def _droplet_step(self, dt: float, bound: str) -> float:
        """A step once the whole film has turned into droplets: the droplets move and coalesce,
        the film's last particle stays as it was (``film_gone``)."""
        start = time.perf_counter()
        state = self._state
        drops, merged = coalesce(move_droplets(self.model, state.droplets, state.clock.time, dt))
        events = dict(state.events)
        events["droplet_coalescence"] += merged
        clock = dataclasses.replace(state.clock, time=state.clock.time + dt,
                                    steps=state.clock.steps + 1, dt=dt, dt_bound=bound)
        self._state = dataclasses.replace(state, droplets=drops, events=events, clock=clock)
        self.timings[change_topology.__name__] += time.perf_counter() - start
        return dt

    def advance(self, duration: float, between_steps: Callable[[], None] | None = None) -> int:
        """Advance by ``duration`` s in stable steps of equal length: each step splits what is
        left of ``duration`` into the fewest steps no longer than the stable one, so that the
        time lands exactly on the current time + ``duration``; returns the number of steps.
        Equal steps matter: a leapfrog whose step alternates between a full and a cut one (a
        frame's last step shortened to land on the frame's time) is not stable up to the
        Courant bound, and ``validation_flexural_wave`` run frame by frame (6 steps of 0.1 ms
        frames at Courant 0.8) blew up after 10 ms that way (``docs/design/dynamics.md``).
        ``between_steps`` is called after every step but the last (the runner checks for
        interrupts there)."""
        if not (isinstance(duration, numbers.Real) and math.isfinite(duration)
                and duration > 0.0):
            raise ValueError(f"duration: {duration!r}; allowed: a finite value > 0 s")
        target = self.time + duration
        taken = 0
        while self.time < target:
            stable, bound = self.stable_dt()
            remaining = target - self.time
            count = max(1, math.ceil(remaining / (stable * (1.0 + 1e-9))))
            if count == 1:
                self._step(remaining, "frame end")
                self._state.clock.time = target
            else:
                self._step(remaining / count, bound)
            taken += 1
            if between_steps is not None and self.time < target:
                between_steps()
        return taken

    def relax(self, duration: float, damping_time: float) -> None:
        """A damped run before t = 0: velocities decay with ``damping_time`` (s) while the
        particles settle for ``duration`` (s); then velocities, time and step count are reset.
        The film's shape stays as its own forces hold it (gas, wires), and its volume is exact."""
        for name, value in (("duration", duration), ("damping_time", damping_time)):
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: {value!r}; allowed: a finite value > 0 s")
        end = self.time + duration
        while self.time < end:
            dt = self.step()
            self.state.velocities *= math.exp(-dt / damping_time)
        self.state.velocities[:] = 0.0
        self._state.clock.time, self._state.clock.steps = 0.0, 0
        for gas in self.gas:  # the relaxed film holds its gas at the pressure it settled to
            gas.constant = (gas.outside_pressure + gas.pressure_excess) * \
                gas.volume**gas.adiabatic_index

    def _repr_png_(self) -> bytes:
        """A preview of the current state (Jupyter shows it inline): ``lamella.preview``."""
        import io

        from lamella.render.frames import preview

        buffer = io.BytesIO()
        preview(self).save(buffer, format="PNG")
        return buffer.getvalue()

    # --- diagnostics ------------------------------------------------------------------------

    def diagnostics(self) -> dict:
        """Conserved quantities, energies, extremes and event counts of the current state.

        ``liquid_volume`` and ``surfactant_amount`` are the film's, ``droplet_volume`` and
        ``droplet_surfactant_amount`` the droplets'; ``momentum`` and ``kinetic_energy`` are of
        film and droplets together. Energies in J: ``air_kinetic_energy`` of the air's added
        mass on normal motion, ``surface_energy`` sum_i 2 A_i f(s_i / A_i) (``physics.surfactant.
        free_energy``), ``gas_energy`` (``EnclosedGas.energy``, up to a constant), and
        ``energy`` their sum with ``kinetic_energy``. The areas A_i of the particles that close
        a gas are their SPH areas scaled to the curved area of the gas's mesh
        (``physics.gas.mesh_area``): on a sphere the SPH areas' sum reads 0.6-1.7 % low and
        moves by 5e-3 between a lattice and a 0.2 dx jitter, and 2 gamma x that is far more
        than a ringing mode's energy; other particles keep their SPH areas."""
        film, ws, p, drops = self.state, self._workspace, self.params, self.droplets
        speed = np.sqrt((film.velocities**2).sum(axis=1))
        mass = p.density * film.volumes
        drop_mass = p.density * drops.volumes
        drop_speed = np.sqrt((drops.velocities**2).sum(axis=1))
        kinetic = float(0.5 * np.sum(mass * speed**2) + 0.5 * np.sum(drop_mass * drop_speed**2))
        normal = np.einsum("ij,ij->i", film.velocities, ws.normals)
        air = float(0.5 * p.air_added_mass * np.sum(ws.areas * normal**2))
        areas = ws.areas.copy()
        for g in self.gas:  # a closed gas mesh gives the geometric area (see the docstring)
            if g.triangles is not None and g.reference is None:
                idx = g.particles
                areas[idx] *= gas_model.mesh_area(film.positions[idx], ws.mean_curvature[idx],
                                                  g.triangles) / areas[idx].sum()
        surface = float(2.0 * areas @ free_energy(
            film.surfactant_amount / areas, p.equation_of_state, p.tension_clean,
            p.temperature, p.saturation_concentration, p.minimum_tension))
        gas = float(sum(g.energy() for g in self.gas))
        return {
            "time": self.time,
            "steps": self.steps,
            "dt": self.dt,
            "dt_bound": self.dt_bound,
            "particle_count": film.count,
            "liquid_volume": float(film.volumes.sum()),
            "surfactant_amount": float(film.surfactant_amount.sum()),
            "droplet_count": drops.count,
            "droplet_volume": float(drops.volumes.sum()),
            "droplet_surfactant_amount": float(drops.surfactant_amount.sum()),
            "kinetic_energy": kinetic,
            "air_kinetic_energy": air,
            "surface_energy": surface,
            "gas_energy": gas,
            "energy": kinetic + air + surface + gas,
            "momentum": (mass[:, None] * film.velocities).sum(axis=0)
            + (drop_mass[:, None] * drops.velocities).sum(axis=0),
            "max_speed": float(speed.max()),
            "gas_pressure_excess": [g.pressure_excess for g in self.gas],
            "gas_volume": [g.volume for g in self.gas],
            "mean_thickness": float(film.volumes.sum() / ws.areas.sum()),
            "min_thickness": float(ws.thickness.min()),
            "max_thickness": float(ws.thickness.max()),
            "events": dict(self.events),
        }


def _initial_gases(enclosed, film: FilmState, ws: Workspace, outside_pressure: float,
                   adiabatic_index: float, reference: np.ndarray | None
                   ) -> list[gas_model.EnclosedGas]:
    """The gases of ``enclosed`` (see ``Simulation``), those given as indices at rest with
    their Laplace pressure 2 <gamma kappa>."""
    if isinstance(enclosed, str):
        if enclosed != "all":
            raise ValueError(f"enclosed: {enclosed!r}; allowed: 'all' or index arrays")
        enclosed = [np.arange(film.count)]
    gases = []
    for item in enclosed:
        if isinstance(item, gas_model.EnclosedGas):
            gases.append(item)
            continue
        idx = np.asarray(item)
        if not np.issubdtype(idx.dtype, np.integer) or idx.ndim != 1 or idx.size == 0 \
                or idx.min() < 0 or idx.max() >= film.count:
            raise ValueError(f"enclosed: {idx.size} values of type {idx.dtype}; allowed: "
                             f"integer particle indices in [0, {film.count})")
        idx = idx.astype(np.int64)
        laplace = float(np.sum(2.0 * ws.surface_tension[idx] * ws.mean_curvature[idx]
                               * ws.areas[idx]) / np.sum(ws.areas[idx]))
        gases.append(gas_model.EnclosedGas.at_equilibrium(
            idx, film.positions, ws.normals, ws.areas, ws.mean_curvature,
            ws.surface.support_radius, laplace, outside_pressure, adiabatic_index, reference))
    return gases
