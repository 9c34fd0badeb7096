"""``Simulation``: the one place that orders the stages of a film step.

Per step (symplectic Euler: forces from the state at t, then v(t + dt), then x(t + dt)):

1. geometry: ``PointSurface`` of the current particles (neighbours, frames oriented and
   transported from the last step's, tangential filter), thickness h from the particle
   distribution (rim-compensated), areas A = V / h, mean curvature kappa;
2. surfactant: Gamma = s / A, gamma(Gamma) from the equation of state;
3. accelerations: capillary -2 gamma kappa / (rho h) n; Marangoni (symmetric pair form of the
   2-D pressure 2 (gamma0 - gamma) + p_b); viscosity (mu / rho + nu_art) LB(v); optional
   thickness capillarity and Trouton viscosity; gravity and scene forces. Air loading divides
   the normal part by (rho h + m_air) instead of rho h;
4. enclosed gas: the implicit excess pressure q of each bubble, a += q / (rho h + m_air) n;
5. kick: v += dt a (wire particles take their prescribed velocity), obstacle contact;
6. drift: x += dt v (or the XSPH-smoothed velocity), wire particles to their prescribed place;
7. transport: surfactant diffusion (conservative pair flux), advected thickness (scaled to the
   particles' liquid volume with the areas of the new geometry);
8. checks: non-finite values, speeds above ``max_speed``; a failing step raises
   ``SimulationError`` naming the step, the quantity and the particle, and leaves ``state`` at
   the last good step.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lamella.boundary import (
    CircleRim,
    Fixed,
    Obstacle,
    PolygonRim,
    Rotation,
    ScriptedPath,
    Translation,
)
from lamella.params import FilmParameters, MarangoniForm
from lamella.physics import gas as gas_model
from lamella.physics.capillary import capillary_pressure
from lamella.physics.external import ExternalForce, external_acceleration
from lamella.physics.marangoni import pair_pressure_acceleration
from lamella.physics.pressure import thickness_capillary_acceleration, thickness_capillary_bound
from lamella.physics.surfactant import (
    EquationOfState,
    diffusion_rate,
    elasticity,
    surface_tension,
)
from lamella.physics.thickness import advect_thickness, match_volume, xsph_velocity
from lamella.physics.viscosity import hyperviscous_change, mass_laplacian, trouton_acceleration
from lamella.droplets import DropletState
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface
from lamella.topology.params import Rupture, TopologyParameters

__all__ = ["Boundaries", "Simulation", "SimulationError", "Wire"]

Motion = Fixed | Translation | Rotation | ScriptedPath
STAGES = ("forces", "gas", "integrate", "transport", "geometry", "topology")
TOPOLOGY_EVENTS = ("ruptures", "ruptured_particles", "film_to_droplet", "droplet_to_film",
                   "droplet_coalescence", "inserted", "merged", "gas_released")
"""The topology event counts of ``Simulation.events`` (``diagnostics()["events"]``)."""
"""The stages of a step, in order, as ``Simulation.timings`` names them."""


class SimulationError(RuntimeError):
    """A step went unstable. ``step``, ``quantity`` and ``particle`` say where; the simulation's
    ``state`` is still the last good one."""

    def __init__(self, step: int, quantity: str, particle: int, detail: str) -> None:
        self.step, self.quantity, self.particle, self.detail = step, quantity, particle, detail
        super().__init__(f"step {step}: {quantity} of particle {particle} {detail}; the state "
                         f"of step {step - 1} is kept")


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


class Simulation:
    """A film in motion.

    Args:
        state: the particles at t = 0 (copied).
        params: physical and numerical parameters (default: a soap film).
        boundaries: wires' motion, obstacles, scene forces.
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

    Attributes besides the arguments: ``state`` (the film), ``droplets`` (``DropletState``,
    the liquid that left the film), ``time``, ``steps``, ``events`` (counts), ``gas``.
    """

    def __init__(
        self,
        state: FilmState,
        params: FilmParameters | None = None,
        boundaries: Boundaries | None = None,
        *,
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
        self.params = FilmParameters() if params is None else params
        if not isinstance(self.params, FilmParameters):
            raise ValueError(f"params: {type(params).__name__}; allowed: FilmParameters")
        self.boundaries = Boundaries() if boundaries is None else boundaries
        self.state = state.copy()
        self.time = 0.0
        self.steps = 0
        self.dt = 0.0
        self.dt_bound = ""
        self.events: dict[str, int] = {"degenerate_frames": 0, "failed_fits": 0, "contacts": 0}
        self.events.update(dict.fromkeys(TOPOLOGY_EVENTS, 0))
        self.topology = TopologyParameters() if topology is None else topology
        if not isinstance(self.topology, TopologyParameters):
            raise ValueError(f"topology: {type(topology).__name__}; allowed: "
                             "TopologyParameters")
        self.ruptures = tuple(ruptures)
        for k, event in enumerate(self.ruptures):
            if not isinstance(event, Rupture):
                raise ValueError(f"ruptures[{k}]: {type(event).__name__}; allowed: Rupture")
        self.droplets = DropletState.empty()
        self.rng = np.random.default_rng(seed)
        self.timings: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        """Wall time spent in each stage of ``step``, s, accumulated."""
        self.spacing = state.nominal_spacing
        self.support_radius = self.params.support_factor * self.spacing
        self._wire = state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED)
        self._wires = self._resolve_wires(state)
        self._rims_rest = state.rims
        self._last_acceleration = 0.0
        try:
            self._surface = self._geometry(self.state, 0)
        except SimulationError as exc:
            field = "positions" if exc.quantity == "neighbour count" else "surfactant_amount"
            raise ValueError(f"{field}: particle {exc.particle}: its {exc.quantity} "
                             f"{exc.detail}") from None
        if isinstance(enclosed, str):
            if enclosed != "all":
                raise ValueError(f"enclosed: {enclosed!r}; allowed: 'all' or index arrays")
            enclosed = [np.arange(state.count)]
        self.gas: list[gas_model.EnclosedGas] = []
        for item in enclosed:
            if isinstance(item, gas_model.EnclosedGas):
                self.gas.append(item)
                continue
            idx = np.asarray(item)
            if not np.issubdtype(idx.dtype, np.integer) or idx.ndim != 1 or idx.size == 0 \
                    or idx.min() < 0 or idx.max() >= state.count:
                raise ValueError(f"enclosed: {idx.size} values of type {idx.dtype}; allowed: "
                                 f"integer particle indices in [0, {state.count})")
            idx = idx.astype(np.int64)
            f = self._fields
            laplace = float(np.sum(2.0 * f["tension"][idx] * f["kappa"][idx] * f["areas"][idx])
                            / np.sum(f["areas"][idx]))
            self.gas.append(gas_model.EnclosedGas.at_equilibrium(
                idx, state.positions, self._surface.normals, f["areas"], laplace,
                outside_pressure, adiabatic_index, gas_reference))

    @classmethod
    def from_scene(cls, scene) -> Simulation:
        """The simulation of a validated ``lamella.scene.Scene`` (``lamella.load_scene``)."""
        from lamella.scene.builders import build_simulation

        return build_simulation(scene)

    # --- geometry and fields ---------------------------------------------------------------

    def _geometry(self, state: FilmState, step: int) -> PointSurface:
        """The surface and fields of ``state``; they replace the current ones only if the state
        passes the checks (a particle without neighbours, a concentration at the Langmuir
        saturation, a tension <= 0 raise ``SimulationError`` for ``step``)."""
        p = self.params
        surface = PointSurface(state, self.support_radius, kernel=p.kernel)
        lonely = np.flatnonzero(surface.neighbor_counts <= 1)
        if lonely.size:
            raise SimulationError(step, "neighbour count", int(lonely[0]),
                                  "is 0 (the particle left the film)")
        thickness = surface.thickness()
        areas = state.volumes / thickness
        concentration = state.surfactant_amount / areas
        if p.equation_of_state is EquationOfState.LANGMUIR:
            over = np.flatnonzero(concentration >= p.saturation_concentration)
            if over.size:
                i = int(over[0])
                raise SimulationError(step, "surfactant concentration", i,
                                      f"is {concentration[i]:.4g} mol/m^2, at or above the "
                                      f"Langmuir saturation {p.saturation_concentration:.4g}")
        tension = surface_tension(concentration, p.equation_of_state, p.tension_clean,
                                  p.temperature, p.saturation_concentration)
        slack = np.flatnonzero(tension <= 0.0)
        if slack.size:
            i = int(slack[0])
            raise SimulationError(step, "surface tension", i,
                                  f"is {tension[i]:.4g} N/m at a concentration of "
                                  f"{concentration[i]:.4g} mol/m^2; allowed: > 0")
        self._fields = {
            "thickness": thickness,
            "areas": areas,
            "kappa": surface.mean_curvature(),
            "concentration": concentration,
            "tension": tension,
        }
        return surface

    # --- time step --------------------------------------------------------------------------

    def time_step_bounds(self) -> dict[str, float]:
        """Every stability bound on dt, s (before the Courant factor), by name."""
        p, f, dx = self.params, self._fields, self.spacing
        rho_h = p.density * f["thickness"].min()
        bounds = {}
        speed = float(np.sqrt((self.state.velocities**2).sum(axis=1)).max())
        if speed > 0.0:
            bounds["advection"] = dx / speed
        bounds["flexural"] = dx / math.sqrt(2.0 * f["tension"].max() / (rho_h + p.air_added_mass))
        modulus = float(elasticity(f["concentration"], p.equation_of_state, p.temperature,
                                   p.saturation_concentration).max()) + p.background_pressure
        if modulus > 0.0:
            bounds["marangoni"] = dx / math.sqrt(modulus / rho_h)
        diffusivity = max(p.viscosity / p.density + p.artificial_viscosity
                          + (4.0 * p.viscosity / p.density if p.trouton_viscosity else 0.0),
                          p.surface_diffusivity)
        if diffusivity > 0.0:
            bounds["viscous"] = dx * dx / (4.0 * diffusivity)
        if self._last_acceleration > 0.0:
            bounds["force"] = math.sqrt(dx / self._last_acceleration)
        if p.thickness_capillarity:
            bounds["thickness_capillarity"] = thickness_capillary_bound(
                dx, float(f["tension"].max()), p.density)
        return bounds

    def stable_dt(self) -> tuple[float, str]:
        """courant x the smallest bound, capped at ``max_dt``; and the bound's name."""
        bounds = self.time_step_bounds()
        name = min(bounds, key=bounds.get)
        dt = self.params.courant * bounds[name]
        if dt > self.params.max_dt:
            return self.params.max_dt, "max_dt"
        return dt, name

    # --- the step ---------------------------------------------------------------------------

    def _accelerations(self, surface: PointSurface) -> tuple[np.ndarray, np.ndarray]:
        """Tangential and normal-force accelerations (N, 3), m/s^2; the normal part is still
        per film mass (divided by rho h)."""
        p, f, state = self.params, self._fields, self.state
        kind = p.kernel.code
        rho_h = p.density * f["thickness"]
        normals = surface.normals
        normal_stress = capillary_pressure(f["tension"], f["kappa"])
        if p.marangoni_form is MarangoniForm.SYMMETRIC:
            # reference: the largest tension, so that P >= p_b with a mean close to p_b (the
            # discrete form's spurious stiffness grows with the mean of P)
            pressure = 2.0 * (f["tension"].max() - f["tension"]) + p.background_pressure
            acc = pair_pressure_acceleration(
                surface.neighbors.offsets, surface.neighbors.indices, state.positions,
                state.volumes, f["thickness"], pressure, state.positions, surface.tangent1,
                surface.tangent2, f["thickness"], pressure, p.density, surface.support_radius,
                kind)
            ghosts = surface.ghosts
            if ghosts is not None:
                g = ghosts.sources
                acc += pair_pressure_acceleration(
                    ghosts.neighbors.offsets, ghosts.neighbors.indices, ghosts.positions,
                    ghosts.volumes, f["thickness"][g], pressure[g], state.positions,
                    surface.tangent1, surface.tangent2, f["thickness"], pressure, p.density,
                    surface.support_radius, kind)
        else:
            acc = (2.0 / rho_h)[:, None] * surface.gradient(f["tension"])
        nu = p.viscosity / p.density + p.artificial_viscosity
        if nu > 0.0:
            acc += nu * mass_laplacian(surface, f["thickness"], f["areas"], state.velocities)
        if p.trouton_viscosity:
            acc += trouton_acceleration(surface, state.velocities, p.viscosity, p.density)
        if p.thickness_capillarity:
            acc += thickness_capillary_acceleration(surface, f["tension"], f["thickness"],
                                                    p.density)
        acc += external_acceleration(p.gravity, self.boundaries.forces, self.time, state)
        # split: the normal part feels the air's added mass as well
        an = np.einsum("ij,ij->i", acc, normals) + normal_stress / rho_h
        tangential = acc - np.einsum("ij,ij->i", acc, normals)[:, None] * normals
        return tangential, an

    def step(self, dt: float | None = None) -> float:
        """Advance one step of ``dt`` s (default: the stable dt); returns the dt taken."""
        stable, bound = self.stable_dt()
        if dt is None:
            return self._step(stable, bound)
        if not (isinstance(dt, numbers.Real) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: {dt!r}; allowed: a finite value > 0 s")
        return self._step(float(dt), "given")

    def _step(self, dt: float, bound: str) -> float:
        p, state = self.params, self.state
        surface, f = self._surface, self._fields
        step = self.steps + 1
        clock = [time.perf_counter()]
        normals = surface.normals
        rho_h = p.density * f["thickness"]
        inertia = rho_h + p.air_added_mass  # normal inertia per area, kg/m^2
        tangential, an = self._accelerations(surface)
        an = an * rho_h / inertia
        free = ~self._wire
        clock.append(time.perf_counter())
        for gas in self.gas:
            idx = gas.particles
            areas = f["areas"][idx]
            vn = np.einsum("ij,ij->i", state.velocities[idx], normals[idx]) + dt * an[idx]
            volume = gas_model.gas_volume(state.positions[idx], normals[idx], areas,
                                          gas.reference)
            mass = inertia[idx] * areas
            moving = free[idx]
            predicted = volume + dt * float(areas @ vn)
            compliance = dt * dt * float(np.sum((areas * areas / mass)[moving]))
            gas.volume = volume
            gas.pressure_excess = gas.solve(predicted, compliance)
            an[idx] += gas.pressure_excess / inertia[idx]
        acceleration = tangential + an[:, None] * normals
        velocities = state.velocities + dt * acceleration
        self._check(step, velocity=velocities)
        clock.append(time.perf_counter())
        if p.hyperviscosity > 0.0:
            change = hyperviscous_change(surface, f["thickness"], f["areas"], velocities,
                                         p.hyperviscosity, self.spacing)
            change[self._wire] = 0.0
            velocities -= change
        new_time = self.time + dt
        wire_x, wire_v = self._wire_kinematics(new_time)
        velocities[self._wire] = wire_v
        margin = (0.5 * self.spacing if self.boundaries.contact_margin is None
                  else self.boundaries.contact_margin)
        contacts = 0
        for obstacle in self.boundaries.obstacles:
            moving_v = velocities[free]
            contacts += obstacle.project(state.positions[free], moving_v, dt, margin)
            velocities[free] = moving_v
        drift = velocities
        if p.xsph > 0.0:
            drift = xsph_velocity(surface.neighbors.offsets, surface.neighbors.indices,
                                  state.positions, normals, state.volumes, f["thickness"],
                                  velocities, p.xsph, surface.support_radius, p.kernel.code)
            drift[self._wire] = wire_v
        positions = state.positions + dt * drift
        positions[self._wire] = wire_x
        clock.append(time.perf_counter())
        amounts = state.surfactant_amount
        if p.surface_diffusivity > 0.0 and amounts.any():
            amounts = amounts + dt * diffusion_rate(
                surface.neighbors.offsets, surface.neighbors.indices, surface.pair_weights,
                f["areas"], f["concentration"], p.surface_diffusivity)
        self._check(step, velocity=velocities, position=positions, surfactant_amount=amounts)
        divergence = surface.divergence(velocities)
        thickness = advect_thickness(state.thickness, f["thickness"], divergence, dt,
                                     p.thickness_blend_rate)
        self._check(step, thickness=thickness)
        new = FilmState(
            positions=positions, velocities=velocities, normals=normals,
            tangent1=surface.tangent1, volumes=state.volumes, thickness=thickness,
            surfactant_amount=amounts, flags=state.flags,
            rims=self._moved_rims(new_time), spacing=state.spacing,
        )
        clock.append(time.perf_counter())
        surface_next = self._geometry(new, step)
        new.thickness = match_volume(thickness, self._fields["thickness"], new.volumes)
        clock.append(time.perf_counter())
        for stage, start, end in zip(STAGES, clock[:-1], clock[1:], strict=True):
            self.timings[stage] += end - start
        self.state, self._surface = new, surface_next
        self.time = new_time
        self.steps = step
        self.dt, self.dt_bound = dt, bound
        self._last_acceleration = float(np.sqrt((acceleration**2).sum(axis=1))[free].max()
                                        if free.any() else 0.0)
        self.events["degenerate_frames"] += surface.degenerate_frames
        self.events["failed_fits"] += surface.failed_fits
        self.events["contacts"] += contacts
        return dt

    def _resolve_wires(self, state: FilmState) -> list[tuple[np.ndarray, np.ndarray, Motion]]:
        """(indices among the wire particles, rest positions, motion) per wire."""
        on_wire = np.flatnonzero(self._wire)
        slot = np.full(state.count, -1)
        slot[on_wire] = np.arange(on_wire.size)
        wires = self.boundaries.wires or (
            Wire(on_wire, self.boundaries.motion, tuple(range(len(state.rims)))),)
        resolved = []
        for k, wire in enumerate(wires):
            idx = np.asarray(wire.particles)
            if not np.issubdtype(idx.dtype, np.integer) or idx.ndim != 1 or (
                    idx.size and (idx.min() < 0 or idx.max() >= state.count
                                  or (slot[idx] < 0).any())):
                raise ValueError(f"wires[{k}].particles: allowed: indices of particles flagged "
                                 "RIM or FIXED")
            bad = [r for r in wire.rims if not 0 <= r < len(state.rims)]
            if bad:
                raise ValueError(f"wires[{k}].rims: {bad}; allowed: indices into the "
                                 f"{len(state.rims)} rims of the state")
            resolved.append((slot[idx], state.positions[idx].copy(), wire.motion))
        self._rim_motion = {r: wire.motion for wire in wires for r in wire.rims}
        self._wire_rest = state.positions[on_wire].copy()
        return resolved

    def _wire_kinematics(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m) and velocities (m/s) of all wire particles at ``time``."""
        x = self._wire_rest.copy()
        v = np.zeros_like(x)
        for slots, rest, motion in self._wires:
            x[slots], v[slots] = motion.at(rest, time)
        return x, v

    def _moved_rims(self, time: float):
        moved = []
        for k, rim in enumerate(self._rims_rest):
            motion = self._rim_motion.get(k)
            if motion is None or isinstance(motion, Fixed):
                moved.append(rim)
            elif isinstance(rim, CircleRim):
                x, _ = motion.at(np.array([rim.center, rim.center + rim.axis]), time)
                moved.append(CircleRim(x[0], rim.radius, x[1] - x[0]))
            else:
                moved.append(PolygonRim(motion.at(rim.vertices, time)[0], rim.closed))
        return tuple(moved)

    def _check(self, step: int, **fields: np.ndarray) -> None:
        """SimulationError for the first non-finite value of the named fields (in the order
        given) and for a speed above ``max_speed``."""
        for name, values in fields.items():
            bad = ~np.isfinite(values)
            if bad.any():
                i = int(np.argwhere(bad)[0][0])
                raise SimulationError(step, name.replace("_", " "), i, "is not finite")
        if "velocity" in fields:
            speed = np.sqrt((fields["velocity"] ** 2).sum(axis=1))
            i = int(np.argmax(speed))
            if speed[i] > self.params.max_speed:
                raise SimulationError(step, "speed", i, f"is {speed[i]:.4g} m/s, above "
                                      f"max_speed {self.params.max_speed} m/s")

    def advance(self, duration: float) -> int:
        """Advance by ``duration`` s in stable steps, the last one shortened so that the time
        lands exactly on the current time + ``duration``; returns the number of steps."""
        if not (isinstance(duration, numbers.Real) and math.isfinite(duration)
                and duration > 0.0):
            raise ValueError(f"duration: {duration!r}; allowed: a finite value > 0 s")
        target = self.time + duration
        taken = 0
        while self.time < target:
            stable, bound = self.stable_dt()
            remaining = target - self.time
            if remaining <= stable * (1.0 + 1e-9):
                self._step(remaining, "frame end")
                self.time = target
            elif remaining > 2.0 * stable:
                self._step(stable, bound)
            else:  # split the last two steps evenly rather than leave a sliver
                self._step(0.5 * remaining, bound)
            taken += 1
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
        self.time, self.steps = 0.0, 0
        for gas in self.gas:  # the relaxed film holds its gas at the pressure it settled to
            gas.constant = (gas.outside_pressure + gas.pressure_excess) * \
                gas.volume**gas.adiabatic_index

    # --- diagnostics ------------------------------------------------------------------------

    def diagnostics(self) -> dict:
        """Conserved quantities, energies, extremes and event counts of the current state."""
        state, f, p = self.state, self._fields, self.params
        speed = np.sqrt((state.velocities**2).sum(axis=1))
        mass = p.density * state.volumes
        return {
            "time": self.time,
            "steps": self.steps,
            "dt": self.dt,
            "dt_bound": self.dt_bound,
            "particle_count": state.count,
            "liquid_volume": float(state.volumes.sum()),
            "surfactant_amount": float(state.surfactant_amount.sum()),
            "kinetic_energy": float(0.5 * np.sum(mass * speed**2)),
            "momentum": (mass[:, None] * state.velocities).sum(axis=0),
            "max_speed": float(speed.max()),
            "gas_pressure_excess": [g.pressure_excess for g in self.gas],
            "gas_volume": [g.volume for g in self.gas],
            "mean_thickness": float(state.volumes.sum() / f["areas"].sum()),
            "min_thickness": float(f["thickness"].min()),
            "max_thickness": float(f["thickness"].max()),
            "events": dict(self.events),
        }
