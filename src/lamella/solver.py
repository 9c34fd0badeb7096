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

import dataclasses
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
from lamella.droplets import DropletState, coalesce, drag_factor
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
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface
from lamella.topology.edges import (
    edge_moments,
    edge_traction,
    edge_weight,
    rows_subset,
    shock_viscosity_acceleration,
)
from lamella.topology.params import Rupture, TopologyParameters
from lamella.topology.resample import ResampleBudgetError, resample
from lamella.topology.transitions import (
    capture_droplets,
    drip,
    neighbourhood_stats,
    to_droplets,
)

__all__ = ["Boundaries", "Simulation", "SimulationError", "Wire"]

Motion = Fixed | Translation | Rotation | ScriptedPath
STAGES = ("forces", "gas", "integrate", "transport", "geometry", "topology")
TOPOLOGY_EVENTS = ("ruptures", "ruptured_particles", "film_to_droplet", "drips", "droplet_to_film",
                   "droplet_coalescence", "inserted", "merged", "gas_released")
"""The topology event counts of ``Simulation.events`` (``diagnostics()["events"]``)."""
"""The stages of a step, in order, as ``Simulation.timings`` names them."""


class SimulationError(RuntimeError):
    """A step went unstable. ``step``, ``quantity`` and ``particle`` (-1: the whole film) say
    where; the simulation's ``state`` is still the last good one."""

    def __init__(self, step: int, quantity: str, particle: int, detail: str) -> None:
        self.step, self.quantity, self.particle, self.detail = step, quantity, particle, detail
        where = f"{quantity} of particle {particle}" if particle >= 0 else quantity
        super().__init__(f"step {step}: {where} {detail}; the state of step {step - 1} is kept")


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
        self.film_gone = False
        """True once the whole film has turned into droplets: steps move only the droplets."""
        typical = float(np.median(self.state.thickness))
        if self.topology.enabled and self.topology.critical_thickness >= typical:
            raise ValueError(f"topology.critical_thickness: {self.topology.critical_thickness!r}"
                             f" m; allowed: below the film's thickness ({typical:.4g} m, its "
                             "median), or the whole film ruptures at once")
        self._budget = (4 * state.count if self.topology.max_particles is None
                        else self.topology.max_particles)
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

    def _geometry(self, state: FilmState, step: int, *, strict: bool = True) -> PointSurface:
        """The surface and fields of ``state``; they replace the current ones only if the state
        passes the checks (a particle without neighbours, a concentration at the Langmuir
        saturation, a tension <= 0 raise ``SimulationError`` for ``step``). With ``strict``
        False such particles are listed in the field "defects" instead, for the topology stage
        to turn into droplets (liquid that has left the film or piled up beyond what a film
        particle represents)."""
        p = self.params
        surface = PointSurface(state, self.support_radius, kernel=p.kernel)
        defects = np.zeros(state.count, dtype=bool)
        lonely = surface.neighbor_counts <= 1
        if lonely.any() and strict:
            raise SimulationError(step, "neighbour count", int(np.flatnonzero(lonely)[0]),
                                  "is 0 (the particle left the film)")
        defects |= lonely
        thickness = surface.thickness()
        edge, inward, coverage = self._edges(surface, state)
        if edge.any():  # the kernel sum misses the support beyond a free edge
            thickness = thickness / (1.0 - edge * (1.0 - np.clip(coverage, 0.3, 1.0)))
        areas = state.volumes / thickness
        concentration = state.surfactant_amount / areas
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
                                  p.temperature, p.saturation_concentration)
        slack = ~(tension > 0.0)
        if slack.any() and strict:
            i = int(np.flatnonzero(slack)[0])
            raise SimulationError(step, "surface tension", i,
                                  f"is {tension[i]:.4g} N/m at a concentration of "
                                  f"{concentration[i]:.4g} mol/m^2; allowed: > 0")
        defects |= slack
        self._fields = {
            "thickness": thickness,
            "areas": areas,
            "kappa": surface.mean_curvature(),
            "concentration": concentration,
            "tension": tension,
            "edge": edge,
            "inward": inward,
            "defects": defects,
        }
        return surface

    def _edges(self, surface: PointSurface, state: FilmState
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edge weight (N,), unit direction into the film (N, 3) and kernel coverage (N,) of
        every particle (``topology.edges``)."""
        args = (state.positions, surface.tangent1, surface.tangent2, surface.support_radius,
                self.params.kernel.code)
        nb = surface.neighbors
        moment, coverage = edge_moments(nb.offsets, nb.indices, state.positions,
                                        state.volumes, state.thickness, *args)
        ghosts = surface.ghosts
        if ghosts is not None:
            g = ghosts.sources
            m2, c2 = edge_moments(ghosts.neighbors.offsets, ghosts.neighbors.indices,
                                  ghosts.positions, ghosts.volumes, state.thickness[g], *args)
            moment += m2
            coverage += c2
        weight = edge_weight(moment, coverage, surface.support_radius)
        weight[self._wire_mask(state)] = 0.0
        length = np.sqrt((moment**2).sum(axis=1))
        inward = moment / np.where(length > 0.0, length, 1.0)[:, None]
        return weight, inward, coverage

    @staticmethod
    def _wire_mask(state: FilmState) -> np.ndarray:
        return state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED)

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
        if self.film_gone:  # droplets only: a spacing per step at the fastest droplet
            speed = float(np.sqrt((self.droplets.velocities**2).sum(axis=1)).max(initial=0.0))
            if speed > 0.0 and self.spacing / speed < self.params.max_dt:
                return self.params.courant * self.spacing / speed, "droplet advection"
            return self.params.max_dt, "max_dt"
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
            acc += self._free_edge_acceleration(surface, pressure)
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

    def _free_edge_acceleration(self, surface: PointSurface, pressure: np.ndarray
                                ) -> np.ndarray:
        """Tension on free edges and the rim's shock viscosity (``topology.edges``), (N, 3)
        m/s^2; zero on films without free edges."""
        p, f, state = self.params, self._fields, self.state
        weight = f["edge"]
        rows = np.flatnonzero(weight > 0.0)
        acc = np.zeros((state.count, 3))
        if rows.size == 0:
            return acc
        nb = surface.neighbors
        offsets, indices = rows_subset(nb.offsets, nb.indices, rows)
        # the pair form's push of a uniform pressure P_i on i: P_i x its push at P = 1
        push = np.zeros((state.count, 3))
        push[rows] = pressure[rows, None] * pair_pressure_acceleration(
            offsets, indices, state.positions, state.volumes, f["thickness"],
            np.ones(state.count), state.positions[rows], surface.tangent1[rows],
            surface.tangent2[rows], f["thickness"][rows], np.ones(rows.size), p.density,
            surface.support_radius, p.kernel.code)
        acc += edge_traction(weight, f["inward"], push, f["tension"], f["thickness"],
                             f["areas"], p.density, conserve=not self._wire.any())
        alpha = self.topology.shock_viscosity
        if alpha > 0.0:
            signal = np.sqrt(2.0 * f["tension"].max() / (p.density * f["thickness"]))
            acc += shock_viscosity_acceleration(
                nb.offsets, nb.indices, state.positions, state.velocities, surface.tangent1,
                surface.tangent2, state.volumes, f["thickness"], weight, signal, alpha,
                0.5 * surface.support_radius, surface.support_radius, p.kernel.code)
        return acc

    def step(self, dt: float | None = None) -> float:
        """Advance one step of ``dt`` s (default: the stable dt); returns the dt taken."""
        stable, bound = self.stable_dt()
        if dt is None:
            return self._step(stable, bound)
        if not (isinstance(dt, numbers.Real) and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt: {dt!r}; allowed: a finite value > 0 s")
        return self._step(float(dt), "given")

    def _step(self, dt: float, bound: str) -> float:
        if self.film_gone:
            return self._droplet_step(dt, bound)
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
        enabled = self.topology.enabled
        surface_next = self._geometry(new, step, strict=not enabled)
        new.thickness = match_volume(thickness, self._fields["thickness"], new.volumes)
        clock.append(time.perf_counter())
        events = dict.fromkeys(TOPOLOGY_EVENTS, 0)
        drops = self._move_droplets(dt)
        gases = list(self.gas)
        if enabled:
            new, surface_next, drops, gases = self._change_topology(
                new, surface_next, drops, gases, step, new_time, events)
        clock.append(time.perf_counter())
        for stage, start, end in zip(STAGES, clock[:-1], clock[1:], strict=True):
            self.timings[stage] += end - start
        self.state, self._surface, self.droplets, self.gas = new, surface_next, drops, gases
        self._wire = self._wire_mask(new)
        self.film_gone = bool(events.pop("film_gone", 0))
        for name, count in events.items():
            self.events[name] += count
        self.time = new_time
        self.steps = step
        self.dt, self.dt_bound = dt, bound
        self._last_acceleration = float(np.sqrt((acceleration**2).sum(axis=1))[free].max()
                                        if free.any() else 0.0)  # of the step's particles
        self.events["degenerate_frames"] += surface.degenerate_frames
        self.events["failed_fits"] += surface.failed_fits
        self.events["contacts"] += contacts
        return dt

    # --- topology ---------------------------------------------------------------------------

    def _droplet_step(self, dt: float, bound: str) -> float:
        """A step once the whole film has turned into droplets: the droplets move and coalesce,
        the film's last particle stays as it was (``film_gone``)."""
        start = time.perf_counter()
        drops, merged = coalesce(self._move_droplets(dt))
        self.droplets = drops
        self.events["droplet_coalescence"] += merged
        self.time += dt
        self.steps += 1
        self.dt, self.dt_bound = dt, bound
        self.timings["topology"] += time.perf_counter() - start
        return dt

    def _move_droplets(self, dt: float) -> DropletState:
        """The droplets after a step of ``dt``: gravity, the air's drag (implicit), obstacles."""
        drops = self.droplets.copy()
        if drops.count == 0:
            return drops
        p, t = self.params, self.topology
        drops.velocities += dt * np.asarray(p.gravity)
        speed = np.sqrt((drops.velocities**2).sum(axis=1))
        drops.velocities *= drag_factor(drops.radii, speed, dt, t.air_density, t.air_viscosity,
                                        p.density)[:, None]
        for obstacle in self.boundaries.obstacles:
            obstacle.project(drops.positions, drops.velocities, dt, 0.0)
        drops.positions += dt * drops.velocities
        return drops

    def _change_topology(self, state, surface, drops, gases, step, new_time, events):
        """Ruptures, film -> droplet transitions, droplet capture and coalescence, resampling
        (the order of docs/design/topology.md); returns the film, its surface, the droplets
        and the gases after them. Counts go into ``events``."""
        t = self.topology
        # a scene rupture acts in the step whose interval [t, t + dt) holds its time
        due = [e for e in self.ruptures if self.time <= e.time < new_time]
        for _ in range(4):  # a conversion can leave neighbours without film: repeat
            f = self._fields
            free = ~self._wire_mask(state)
            convert = free & f["defects"]
            events["film_to_droplet"] += int(convert.sum())
            opened = np.zeros(state.count, dtype=bool)
            for event in due:
                opened |= free & (np.linalg.norm(state.positions - np.asarray(event.center),
                                                 axis=1) <= event.radius)
                events["ruptures"] += 1
            due = []
            thin = free & (f["thickness"] < t.critical_thickness) & ~opened
            if thin.any():
                events["ruptures"] += 1
            opened |= thin
            events["ruptured_particles"] += int(opened.sum())
            nb = surface.neighbors
            free_neighbors, nearest = neighbourhood_stats(nb.offsets, nb.indices,
                                                          state.positions, free)
            lonely = free & ~convert & (free_neighbors - 1 < t.min_neighbors)
            edge = f["edge"]
            interior = edge == 0.0
            if interior.any():
                reference = float(np.median(f["thickness"][interior]))
                rim = free & (edge > 0.5) & (f["thickness"] > t.rim_thickness_ratio * reference)
            else:
                rim = np.zeros(state.count, dtype=bool)
            shed = (lonely | rim) & ~opened & ~convert
            events["film_to_droplet"] += int(shed.sum())
            convert |= opened | shed
            if not convert.any():
                break
            if convert.all():  # no film is left: its largest particle stays, frozen
                convert[int(np.argmax(state.volumes))] = False
                events["film_gone"] = 1
            # a closed film with a hole holds no gas any more
            holes = convert & (surface.neighbor_counts - 1 >= t.min_neighbors)
            kept = [g for g in gases if not holes[g.particles].any()]
            events["gas_released"] += len(gases) - len(kept)
            state, drops, origin = to_droplets(state, drops, convert)
            nearest = None  # of the particles before the conversion
            gases = self._remap_gases(kept, origin, convert.size, events)
            surface = self._geometry(state, step, strict=False)
            if events.get("film_gone"):
                return state, surface, drops, []
        f = self._fields
        free = ~self._wire_mask(state)
        inside = f["edge"] <= 0.5
        if inside.any():  # liquid gathered beyond what a film particle holds drips off
            limit = t.rim_thickness_ratio * float(np.median(f["thickness"][inside]))
            heavy = free & inside & (f["thickness"] > limit)
            if heavy.any():
                state, drops = drip(state, drops, f["thickness"], np.full(state.count, limit),
                                    heavy)
                events["drips"] += int(heavy.sum())
                surface = self._geometry(state, step, strict=False)
                f = self._fields
        interior = (f["edge"] == 0.0) & ~self._wire_mask(state)
        state, drops, captured = capture_droplets(state, drops, interior, self.spacing,
                                                  t.droplet_capture)
        events["droplet_to_film"] += captured
        drops, merged = coalesce(drops)
        events["droplet_coalescence"] += merged
        # edge particles' areas are not measured well (their support is cut): never split
        areas = np.where(self._fields["edge"] > 0.0,
                         np.minimum(self._fields["areas"], self.spacing**2),
                         self._fields["areas"])
        if nearest is None:  # drips and captures move no particle: only conversions do
            nearest = neighbourhood_stats(surface.neighbors.offsets, surface.neighbors.indices,
                                          state.positions, ~self._wire_mask(state))[1]
        if step % t.resample_every == 0 and (
                (areas > (t.split_factor * self.spacing) ** 2).any()
                or (nearest < t.merge_factor * self.spacing).any()):
            try:
                result = resample(state, areas, self.spacing,
                                  split_factor=t.split_factor, merge_factor=t.merge_factor,
                                  max_particles=self._budget)
            except ResampleBudgetError as exc:
                raise SimulationError(step, "particle count", -1, f"is over the budget: "
                                      f"{exc}") from None
            if result.inserted or result.merged:
                events["inserted"] += result.inserted
                events["merged"] += result.merged
                origin = result.origin.copy()
                origin[origin < 0] = result.merged_pairs[:, 0]
                gases = self._remap_gases(gases, origin, state.count, events)
                state = result.state
        if captured or events["inserted"] or events["merged"]:
            surface = self._geometry(state, step, strict=False)
        state.thickness = match_volume(state.thickness, self._fields["thickness"], state.volumes)
        return state, surface, drops, gases

    @staticmethod
    def _remap_gases(gases, origin: np.ndarray, old_count: int, events: dict):
        """The gases with their particle indices renumbered: new particle k belongs to a gas
        when the old particle it comes from (``origin[k]``) did. A gas left with fewer than 4
        particles is released (counted in ``events``)."""
        remapped = []
        for gas in gases:
            member = np.zeros(old_count, dtype=bool)
            member[gas.particles] = True
            idx = np.flatnonzero(member[origin])
            if idx.size >= 4:
                remapped.append(dataclasses.replace(gas, particles=idx))
            else:
                events["gas_released"] += 1
        return remapped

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
        """Conserved quantities, energies, extremes and event counts of the current state.

        ``liquid_volume`` and ``surfactant_amount`` are the film's, ``droplet_volume`` and
        ``droplet_surfactant_amount`` the droplets'; ``momentum`` and ``kinetic_energy`` are of
        film and droplets together."""
        state, f, p, drops = self.state, self._fields, self.params, self.droplets
        speed = np.sqrt((state.velocities**2).sum(axis=1))
        mass = p.density * state.volumes
        drop_mass = p.density * drops.volumes
        drop_speed = np.sqrt((drops.velocities**2).sum(axis=1))
        return {
            "time": self.time,
            "steps": self.steps,
            "dt": self.dt,
            "dt_bound": self.dt_bound,
            "particle_count": state.count,
            "liquid_volume": float(state.volumes.sum()),
            "surfactant_amount": float(state.surfactant_amount.sum()),
            "droplet_count": drops.count,
            "droplet_volume": float(drops.volumes.sum()),
            "droplet_surfactant_amount": float(drops.surfactant_amount.sum()),
            "kinetic_energy": float(0.5 * np.sum(mass * speed**2)
                                    + 0.5 * np.sum(drop_mass * drop_speed**2)),
            "momentum": (mass[:, None] * state.velocities).sum(axis=0)
            + (drop_mass[:, None] * drops.velocities).sum(axis=0),
            "max_speed": float(speed.max()),
            "gas_pressure_excess": [g.pressure_excess for g in self.gas],
            "gas_volume": [g.volume for g in self.gas],
            "mean_thickness": float(state.volumes.sum() / f["areas"].sum()),
            "min_thickness": float(f["thickness"].min()),
            "max_thickness": float(f["thickness"].max()),
            "events": dict(self.events),
        }
