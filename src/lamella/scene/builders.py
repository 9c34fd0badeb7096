"""From a validated ``Scene`` to a ready ``Simulation``: sample the geometry, perturb it, place
it, give it liquid and surfactant, and build its ``Model``: ``FilmParameters``, the force
terms and ``TopologyParameters`` from their generated tables (each parameter's scene key is in
its declaration), ``Boundaries`` and ``Rupture`` events from the scene's own tables.

``scene_problems`` holds the checks that need more than one table (or the particles): the loader
runs them with the file's name (``lamella validate`` and ``lamella run`` report them), and
``build_simulation`` raises them as a ``SceneError``."""

from __future__ import annotations

import math

import numpy as np

from lamella import sample
from lamella.analytic import coupled_shape_modes, shape_mode_displacement
from lamella.boundary import (
    BoxObstacle,
    CircleRim,
    Fixed,
    PlaneObstacle,
    PolygonRim,
    Rotation,
    SphereObstacle,
    Translation,
)
from lamella.model import Boundaries, Model, Wire
from lamella.parameters import parameters_of
from lamella.params import FilmParameters
from lamella.physics.air import bubble_added_mass
from lamella.physics.external import Poke
from lamella.physics.surfactant import EquationOfState, elasticity, surface_tension
from lamella.scene.load import SceneError
from lamella.scene.schema import Scene, parameter_owners, scene_key
from lamella.solver import Simulation
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface
from lamella.terms import Term
from lamella.topology.params import Rupture, TopologyParameters

__all__ = ["build_model", "build_parameters", "build_ruptures", "build_simulation",
           "build_state", "build_terms", "build_topology", "scene_problems"]


def _sampled(scene: Scene) -> FilmState:
    g, h = scene.geometry, scene.film.thickness
    common = {"seed": g.seed, "jitter": g.jitter}
    if g.kind == "sphere":
        return sample.sphere(g.radius, g.spacing, h, **common)
    if g.kind == "hemisphere":
        return sample.hemisphere(g.radius, g.spacing, h, **common)
    if g.kind == "disk":
        return sample.disk(g.radius, g.spacing, h, **common)
    if g.kind == "square":
        return sample.square(g.side, g.spacing, h, **common)
    if g.kind == "catenoid":
        return sample.catenoid(g.ring_radius, g.separation, g.spacing, h, **common)
    return sample.ellipsoid(g.semi_axes, g.spacing, h, **common)


def _rotation(degrees: tuple[float, float, float]) -> np.ndarray:
    """R = Rz Ry Rx for rotations about x, then y, then z."""
    ax, ay, az = (math.radians(d) for d in degrees)
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    return rz @ ry @ rx


def working_point(scene: Scene) -> tuple[float, float]:
    """Tension (N/m) and film elasticity (N/m) at the film's surfactant concentration."""
    s, c = scene.surfactant, np.array([scene.film.surfactant_concentration])
    eos = EquationOfState(s.equation_of_state)
    tension = surface_tension(c, eos, s.tension_clean, s.temperature,
                              s.saturation_concentration)[0]
    return float(tension), float(elasticity(c, eos, s.temperature,
                                            s.saturation_concentration)[0])


def air_added_mass_of(scene: Scene) -> float:
    air, g = scene.air, scene.geometry
    if air.model == "constant":
        return air.added_mass
    if air.model == "bubble":
        radius = g.radius or g.ring_radius or (max(g.semi_axes) if g.semi_axes else None)
        return bubble_added_mass(radius, air.degree)
    return 0.0


def build_state(scene: Scene) -> FilmState:
    """The particles of the scene at t = 0, in the world frame."""
    g, film = scene.geometry, scene.film
    state = _sampled(scene)
    # surfactant first, on the unperturbed film: a perturbation then stretches it physically
    areas = PointSurface(state, scene.solver.support_factor * state.nominal_spacing).areas
    concentration = np.full(state.count, film.surfactant_concentration)
    state.surfactant_amount = concentration * areas
    free = ~state.has_flag(ParticleFlag.RIM)
    if g.perturbation.kind == "l2_mode" and g.perturbation.amplitude > 0.0:
        tension, modulus = working_point(scene)
        film_mass = scene.fluid.density * film.thickness
        _, vectors = coupled_shape_modes(g.radius or 1.0, tension, modulus, film_mass,
                                         air_added_mass_of(scene))
        w, v = vectors[:, 0] / vectors[0, 0]
        shift = shape_mode_displacement(state.positions, w, v, g.perturbation.amplitude)
        state.positions = state.positions + np.where(free[:, None], shift, 0.0)
    elif g.perturbation.kind == "square_mode" and g.perturbation.amplitude > 0.0:
        half = 0.5 * (g.side or 1.0)
        x, y = state.positions[:, 0], state.positions[:, 1]
        bump = np.cos(0.5 * np.pi * x / half) * np.cos(0.5 * np.pi * y / half)
        state.positions[free, 2] += g.perturbation.amplitude * bump[free]
    rotation = _rotation(g.rotation)
    centre = np.asarray(g.center, dtype=np.float64)
    rims = []
    for rim in state.rims:
        if isinstance(rim, CircleRim):
            rims.append(CircleRim(rotation @ rim.center + centre, rim.radius, rotation @ rim.axis))
        else:
            rims.append(PolygonRim(rim.vertices @ rotation.T + centre, rim.closed))
    placed = FilmState(
        positions=state.positions @ rotation.T + centre,
        velocities=state.velocities,
        normals=state.normals @ rotation.T,
        tangent1=state.tangent1 @ rotation.T,
        volumes=state.volumes.copy(),
        thickness=state.thickness.copy(),
        surfactant_amount=state.surfactant_amount,
        flags=state.flags,
        rims=tuple(rims),
        spacing=state.spacing,
    )
    if film.upper_thickness is not None:
        upper = placed.positions[:, 2] > 0.0
        placed.volumes[upper] *= film.upper_thickness / film.thickness
        placed.thickness[upper] = film.upper_thickness
    spot = film.surfactant_spot
    if spot is not None:
        d = np.linalg.norm(placed.positions - np.asarray(spot.center), axis=1) / spot.radius
        bump = np.where(d < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.minimum(d, 1.0))), 0.0)
        concentration = film.surfactant_concentration + bump * (
            spot.concentration - film.surfactant_concentration)
        areas = PointSurface(placed, scene.solver.support_factor * placed.nominal_spacing).areas
        placed.surfactant_amount = concentration * areas
    return placed


def _scene_value(scene: Scene, key: str):
    node = scene
    for part in key.split("."):
        node = getattr(node, part)
    return node


def _from_scene(scene: Scene, owner: type, table: str, **extra):
    """An instance of the parameter dataclass ``owner`` with the values of its scene keys
    (``schema.scene_key``) and ``extra``."""
    values = {f.name: _scene_value(scene, key) for f in parameters_of(owner)
              if (key := scene_key(f, table)) is not None}
    return owner(**values, **extra)


def build_parameters(scene: Scene) -> FilmParameters:
    """FilmParameters from their scene keys (fluid, surfactant, forces, solver tables) and the
    air's added mass from [air]."""
    return _from_scene(scene, FilmParameters, "", air_added_mass=air_added_mass_of(scene))


def build_terms(scene: Scene) -> tuple[Term, ...]:
    """The force group of the scene: every registered term, in registry order, with the values
    of its scene keys; an optional term only where its ``enabled`` key is true."""
    terms = []
    for owner, table in parameter_owners():
        if not (isinstance(owner, type) and issubclass(owner, Term)):
            continue
        if owner.optional and not _scene_value(scene, f"{table}.enabled"):
            continue
        terms.append(_from_scene(scene, owner, table))
    return tuple(terms)


def _motion(spec):
    if spec.kind == "translation":
        return Translation(spec.velocity)
    if spec.kind == "rotation":
        return Rotation(spec.center, spec.axis, spec.angular_velocity)
    return Fixed()


def _boundaries(scene: Scene, state: FilmState) -> Boundaries:
    wire = np.flatnonzero(state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED))
    axis = _rotation(scene.geometry.rotation)[:, 2]  # the sampled frame's z in the world
    centre = np.asarray(scene.geometry.center)
    height = (state.positions[wire] - centre) @ axis
    rim_height = [float((rim.center - centre) @ axis) if isinstance(rim, CircleRim) else 0.0
                  for rim in state.rims]
    wires = []
    for spec in scene.boundaries.wires:
        pick = {"all": np.ones(wire.size, bool), "lower": height < 0, "upper": height > 0}
        rims = {"all": range(len(state.rims)),
                "lower": [k for k, h in enumerate(rim_height) if h < 0],
                "upper": [k for k, h in enumerate(rim_height) if h > 0]}
        wires.append(Wire(wire[pick[spec.which]], _motion(spec.motion), tuple(rims[spec.which])))
    obstacles = []
    for o in scene.boundaries.obstacles:
        if o.kind == "plane":
            obstacles.append(PlaneObstacle(o.point, o.normal))
        elif o.kind == "sphere":
            obstacles.append(SphereObstacle(o.center, o.radius))
        else:
            obstacles.append(BoxObstacle(o.lower, o.upper))
    pokes = tuple(Poke(p.time, p.duration, p.center, p.radius, p.acceleration)
                  for p in scene.forces.pokes)
    return Boundaries(wires=tuple(wires), obstacles=tuple(obstacles), forces=pokes)


def build_topology(scene: Scene) -> TopologyParameters:
    """TopologyParameters from the [topology] table (its keys are the dataclass's fields)."""
    return _from_scene(scene, TopologyParameters, "topology")


def build_ruptures(scene: Scene) -> tuple[Rupture, ...]:
    """The Rupture events of [[events.ruptures]], in file order."""
    return tuple(Rupture(r.time, r.center, r.radius) for r in scene.events.ruptures)


def scene_problems(scene: Scene, state: FilmState | None = None) -> list[str]:
    """What makes ``scene`` unusable beyond its tables' own checks, one ``key: message`` line
    each (empty if nothing): the topology against the film and the ruptures against the film
    and the scene's duration. ``state``: the scene's particles at t = 0 (default: built, only
    if there are ruptures to place on the film)."""
    problems = []
    try:
        build_topology(scene)
    except ValueError as exc:  # a bound the schema does not mirror
        problems.append(f"topology.{exc}")
    film, critical = scene.film, scene.topology.critical_thickness
    thinnest_key, thinnest = "film.thickness", film.thickness
    if film.upper_thickness is not None and film.upper_thickness < thinnest:
        thinnest_key, thinnest = "film.upper_thickness", film.upper_thickness
    if critical >= thinnest:
        problems.append(f"topology.critical_thickness: {critical!r} m is not below the film's "
                        f"thickness {thinnest!r} m ({thinnest_key}): the whole film would "
                        "rupture at once")
    end = scene.output.frames * scene.output.frame_time
    placed = []  # the ruptures to place on the film
    for k, spec in enumerate(scene.events.ruptures):
        key = f"events.ruptures.{k}"
        try:
            Rupture(spec.time, spec.center, spec.radius)
        except ValueError as exc:  # a bound the schema does not mirror
            problems.append(f"{key}.{exc}")
            continue
        if spec.time > end * (1.0 + 1e-12):
            problems.append(f"{key}.time: {spec.time!r} s never happens: the scene ends at "
                            f"{end:.6g} s (output.frames x output.frame_time)")
        placed.append((key, spec))
    if not placed:
        return problems
    if state is None:
        try:
            state = build_state(scene)
        except ValueError:  # a geometry that cannot be sampled: build_simulation says why
            return problems
    free = ~(state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED))
    film_positions = state.positions[free]
    for key, spec in placed:
        offsets = film_positions - np.asarray(spec.center)
        distance = float(np.sqrt(np.min(np.einsum("ij,ij->i", offsets, offsets)))
                         ) if len(offsets) else math.inf
        if distance > spec.radius:
            problems.append(f"{key}.center: {list(spec.center)!r} m is outside the film: the "
                            f"nearest free film particle is {distance:.4g} m away, more than "
                            f"the radius {spec.radius!r} m")
    return problems


def build_model(scene: Scene, state: FilmState) -> Model:
    """The ``Model`` of ``scene`` whose film at t = 0 is ``state`` (``build_state``)."""
    return Model.build(state, build_parameters(scene), _boundaries(scene, state),
                       terms=build_terms(scene), topology=build_topology(scene),
                       ruptures=build_ruptures(scene))


def build_simulation(scene: Scene) -> Simulation:
    """The Simulation of ``scene`` at t = 0 (after the scene's relaxation run, if any).

    Raises SceneError (``key: message`` lines) if ``scene_problems`` finds any."""
    state = build_state(scene)
    problems = scene_problems(scene, state)
    if problems:
        raise SceneError("\n".join(problems))
    model = build_model(scene, state)
    sim = Simulation.from_model(
        model, state, enclosed="all" if scene.gas.enclosed else (),
        outside_pressure=scene.gas.outside_pressure, adiabatic_index=scene.gas.adiabatic_index,
        gas_reference=scene.gas.reference_point, seed=scene.geometry.seed)
    if scene.solver.relax_time > 0.0:
        sim.relax(scene.solver.relax_time, scene.solver.relax_damping_time)
    return sim
