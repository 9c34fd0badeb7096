"""From a validated ``Scene`` to a ready ``Simulation``: sample the geometry, perturb it, place
it, give it liquid and surfactant, and build its ``Model``: ``FilmParameters``, the force
terms and ``TopologyParameters`` from their generated tables (each parameter's scene key is in
its declaration), ``Boundaries`` and ``Rupture`` events from the scene's own tables.

``scene_problems`` holds the checks that need more than one table (or the particles): the loader
runs them with the file's name, and ``prepare_simulation`` (what ``lamella validate`` runs, and
``build_simulation`` before the relaxation run, so ``lamella run`` too) runs them and those of
the built simulation, raising a ``SceneError`` with one line per problem. Whatever the builders
or the solver refuse beyond these checks is a ``SceneError`` line too, never a traceback."""

from __future__ import annotations

import math

import numpy as np

from lamella import initial, sample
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
from lamella.model import Boundaries, Model, Wire, wire_mask
from lamella.parameters import parameters_of
from lamella.params import FilmParameters
from lamella.physics.air import bubble_added_mass
from lamella.physics.external import Poke
from lamella.physics.surfactant import (
    GAS_CONSTANT,
    EquationOfState,
    collapse_concentration,
    elasticity,
    surface_tension,
)
from lamella.scene.load import SceneError
from lamella.scene.schema import BYTES_PER_PARTICLE, Scene, parameter_owners, scene_key
from lamella.solver import Simulation
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface
from lamella.terms import Term
from lamella.topology.params import Rupture, TopologyParameters

__all__ = ["build_model", "build_parameters", "build_ruptures", "build_simulation",
           "build_state", "build_terms", "build_topology", "estimated_particles",
           "initial_velocities", "prepare_simulation", "scene_problems"]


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
        ids=state.ids,
        next_id=state.next_id,
    )
    if film.upper_thickness is not None:
        upper = placed.positions[:, 2] > 0.0
        placed.volumes[upper] *= film.upper_thickness / film.thickness
        placed.thickness[upper] = film.upper_thickness
    noise = film.thickness_noise
    if noise is not None:
        field, _ = initial.noise_field(placed.positions, noise.correlation_length, noise.seed)
        factor = initial.thickness_factor(field, placed.volumes, noise.amplitude)
        placed.volumes *= factor
        placed.thickness *= factor
    placed.velocities = initial_velocities(scene, placed.positions, placed.normals,
                                           ~wire_mask(placed), areas)
    spot = film.surfactant_spot
    if spot is not None:
        d = np.linalg.norm(placed.positions - np.asarray(spot.center), axis=1) / spot.radius
        bump = np.where(d < 1.0, 0.5 * (1.0 + np.cos(np.pi * np.minimum(d, 1.0))), 0.0)
        concentration = film.surfactant_concentration + bump * (
            spot.concentration - film.surfactant_concentration)
        areas = PointSurface(placed, scene.solver.support_factor * placed.nominal_spacing).areas
        placed.surfactant_amount = concentration * areas
    return placed


def initial_velocities(scene: Scene, positions: np.ndarray, normals: np.ndarray,
                       free: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """The film's tangential velocity at t = 0, (N, 3) m/s, from [[film.vortices]],
    [film.random_vortices] and [film.velocity_noise] (``lamella.initial``): n x grad psi of
    their summed stream functions, 0 on wire particles (``free`` false). ``areas`` (N,) m^2
    weight the noise's rms speed."""
    film = scene.film
    gradient = np.zeros_like(positions)
    for vortex in film.vortices:
        gradient += initial.vortex_stream_gradient(positions, vortex.center, vortex.radius,
                                                   vortex.circulation)
    spec = film.random_vortices
    if spec is not None:
        centres, signs = initial.random_vortex_centres(positions[free], spec.count, spec.seed)
        for centre, sign in zip(centres, signs, strict=True):
            gradient += initial.vortex_stream_gradient(positions, centre, spec.radius,
                                                       sign * spec.circulation)
    velocities = initial.surface_curl(normals, gradient)
    noise = film.velocity_noise
    if noise is not None:
        _, stream = initial.noise_field(positions, noise.correlation_length, noise.seed)
        extra = initial.surface_curl(normals, stream)
        rms = initial.weighted_rms(extra[free], areas[free])
        velocities += extra * (noise.speed / rms if rms > 0.0 else 0.0)
    velocities[~free] = 0.0
    return velocities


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
    wire = np.flatnonzero(wire_mask(state))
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


_SIZE_KEY = {"sphere": "radius", "hemisphere": "radius", "disk": "radius", "square": "side",
             "catenoid": "ring_radius", "ellipsoid": "semi_axes"}
_WIRED = ("hemisphere", "disk", "square", "catenoid")  # the kinds held by a wire
_HOLDS_GAS = ("sphere", "ellipsoid", "hemisphere")  # a hemisphere: a half bubble on a wall
_PERTURBED = {"l2_mode": "sphere", "square_mode": "square"}  # the kind each perturbation fits
RESOLVED_SPACINGS = 2.0
"""The shortest length of an initial pattern (noise correlation length, vortex core), in
particle spacings: below it the pattern varies between neighbours."""


def _size(g) -> float:
    """The length the spacing must be below (the sampler's rule), m."""
    return min(g.semi_axes) if g.kind == "ellipsoid" else getattr(g, _SIZE_KEY[g.kind])


def _film_area(g) -> float:
    """The sampled film's area, m^2 (the samplers' cells included; inf where it overflows; the
    ellipsoid's by Thomsen's formula, within 1.1 %)."""
    s = g.spacing
    try:
        if g.kind in ("sphere", "hemisphere"):
            return (4.0 if g.kind == "sphere" else 2.0) * math.pi * g.radius * g.radius
        if g.kind == "disk":
            return math.pi * (g.radius + 0.5 * s) * (g.radius + 0.5 * s)
        if g.kind == "square":
            return (g.side + s) * (g.side + s)
        if g.kind == "catenoid":
            a = sample.catenoid_parameter(g.ring_radius, g.separation)
            t = a * math.sinh(0.5 * g.separation / a)  # half the meridian's length
            return 2.0 * math.pi * (t * math.sqrt(a * a + t * t) + a * a * math.asinh(t / a))
        a, b, c = g.semi_axes
        q = 1.6075
        return 4.0 * math.pi * (((a * b) ** q + (a * c) ** q + (b * c) ** q) / 3.0) ** (1.0 / q)
    except OverflowError:
        return math.inf


def estimated_particles(scene: Scene) -> float:
    """The film's particle count at t = 0 estimated before sampling: its area / spacing^2
    (inf where that overflows)."""
    g = scene.geometry
    try:
        return max(4.0, _film_area(g) / (g.spacing * g.spacing))
    except OverflowError:
        return math.inf


def _memory(count: float) -> str:
    size = count * BYTES_PER_PARTICLE
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024.0 or unit == "PiB":
            return f"{size:.3g} {unit}"
        size /= 1024.0
    return ""  # unreachable


def _many(count: float) -> str:
    return f"about {count:.3g}" if math.isfinite(count) else "more than 1e308"


def _particles_text(count: float) -> str:
    if not math.isfinite(count):
        return "more than 1e308 particles (its area overflows a float)"
    return f"about {count:.3g} particles (about {_memory(count)} of memory)"


def _geometry_problems(scene: Scene) -> list[str]:
    """The geometry against the samplers and the particle limit: empty if it can be sampled."""
    g, problems = scene.geometry, []
    size_key = f"geometry.{_SIZE_KEY[g.kind]}"
    size = _size(g)
    if g.spacing >= size:
        what = "min(geometry.semi_axes)" if g.kind == "ellipsoid" else size_key
        problems.append(f"geometry.spacing: {g.spacing!r} m; allowed: < {what} = {size!r} m (a "
                        "film needs more than one particle across)")
    if g.kind == "catenoid":
        limit = sample.CATENOID_MAX_ASPECT * g.ring_radius
        if g.separation > limit:
            problems.append(f"geometry.separation: {g.separation!r} m; allowed: <= {limit:.6g} m "
                            f"({sample.CATENOID_MAX_ASPECT:.4f} x geometry.ring_radius): beyond "
                            "it no catenoid joins the rings")
    if problems:
        return problems
    count, limit = estimated_particles(scene), scene.limits.particles
    if count > limit:
        problems.append(f"geometry.spacing: {g.spacing!r} m on a {g.kind} of {size_key} "
                        f"{_size_text(g)} gives {_particles_text(count)}; allowed: at most "
                        f"limits.particles = {limit} (a coarser spacing, or raise it with --set "
                        "limits.particles=N)")
    return problems


def _size_text(g) -> str:
    return f"{list(g.semi_axes)!r} m" if g.kind == "ellipsoid" else f"{_size(g)!r} m"


def _tension(scene: Scene, concentration: float) -> float:
    """The tension of one interface at ``concentration`` (mol/m^2), N/m (-inf at or above the
    Langmuir saturation)."""
    s = scene.surfactant
    rt = GAS_CONSTANT * s.temperature
    if EquationOfState(s.equation_of_state) is EquationOfState.LINEAR:
        return s.tension_clean - rt * concentration
    if concentration >= s.saturation_concentration:
        return -math.inf
    return s.tension_clean + rt * s.saturation_concentration * math.log1p(
        -concentration / s.saturation_concentration)


def _concentrations(scene: Scene) -> list[tuple[str, float]]:
    film = scene.film
    found = [("film.surfactant_concentration", film.surfactant_concentration)]
    if film.surfactant_spot is not None:
        found.append(("film.surfactant_spot.concentration", film.surfactant_spot.concentration))
    return found


def _surfactant_problems(scene: Scene) -> list[str]:
    """Concentrations at or above the Langmuir saturation, whose tension is not > 0, or at
    which the surface has collapsed (``FilmParameters.minimum_tension``)."""
    s, problems = scene.surfactant, []
    rt = GAS_CONSTANT * s.temperature
    eos = EquationOfState(s.equation_of_state)
    langmuir = eos is EquationOfState.LANGMUIR
    if langmuir:  # gamma0 + R T G ln(1 - c / G) > 0
        highest = -s.saturation_concentration * math.expm1(
            -s.tension_clean / (rt * s.saturation_concentration))
    else:
        highest = s.tension_clean / rt
    collapse = (collapse_concentration(eos, s.tension_clean, s.temperature,
                                       s.saturation_concentration, s.minimum_tension)
                if s.minimum_tension < s.tension_clean else math.inf)
    for key, c in _concentrations(scene):
        if langmuir and c >= s.saturation_concentration:
            problems.append(f"{key}: {c!r} mol/m^2 is at or above the Langmuir saturation "
                            f"surfactant.saturation_concentration = "
                            f"{s.saturation_concentration!r} mol/m^2; allowed: < {highest:.4g} "
                            "mol/m^2 (a tension > 0)")
        elif c >= highest:
            problems.append(f"{key}: {c!r} mol/m^2 gives a surface tension of "
                            f"{_tension(scene, c):.4g} N/m ({s.equation_of_state} law, "
                            f"surfactant.tension_clean = {s.tension_clean!r} N/m); allowed: < "
                            f"{highest:.4g} mol/m^2 (a tension > 0)")
        elif c >= collapse:
            problems.append(f"{key}: {c!r} mol/m^2 is at or above the collapse concentration "
                            f"{collapse:.4g} mol/m^2, where the tension reaches "
                            f"surfactant.minimum_tension = {s.minimum_tension!r} N/m (a "
                            f"collapsed surface, no elasticity); allowed: < {collapse:.4g} "
                            "mol/m^2")
    return problems


def _setting_problems(scene: Scene) -> list[str]:
    """Settings that contradict each other or the geometry (each would be ignored or fail)."""
    g, problems = scene.geometry, []
    wanted = _PERTURBED.get(g.perturbation.kind)
    if wanted is not None and g.kind != wanted:
        problems.append(f"geometry.perturbation.kind: {g.perturbation.kind!r} on a {g.kind}; "
                        "allowed: 'l2_mode' on a sphere, 'square_mode' on a square, or 'none'")
    if scene.gas.enclosed and g.kind not in _HOLDS_GAS:
        problems.append(f"gas.enclosed: true on a {g.kind}, which encloses no gas; allowed: "
                        "true on a sphere, an ellipsoid or a hemisphere (a half bubble on a "
                        "wall), else false")
    if scene.air.model == "bubble" and g.kind == "square":
        problems.append("air.model: 'bubble' needs the geometry's radius, and a square has "
                        "none; allowed: 'constant' (with air.added_mass) or 'none' on a square")
    wires = scene.boundaries.wires
    for k, spec in enumerate(wires):
        key = f"boundaries.wires.{k}"
        if g.kind not in _WIRED:
            problems.append(f"{key}: a {g.kind} has no wire to move; allowed: "
                            "[[boundaries.wires]] only on a hemisphere, disk, square or catenoid")
            continue
        if spec.which != "all" and g.kind != "catenoid":
            problems.append(f"{key}.which: {spec.which!r} selects no wire particle: the "
                            f"{g.kind}'s wire lies in the plane z = 0 of its sampled frame; "
                            "allowed: 'all'")
        for j in range(k):
            if "all" in (spec.which, wires[j].which) or spec.which == wires[j].which:
                problems.append(f"{key}.which: {spec.which!r} overlaps boundaries.wires.{j} "
                                f"({wires[j].which!r}); allowed: each wire particle in at "
                                "most one wire")
                break
        motion = spec.motion
        if motion.kind == "rotation" and not any(motion.axis):
            problems.append(f"{key}.motion.axis: {list(motion.axis)!r}; allowed: a non-zero "
                            "direction")
    for k, o in enumerate(scene.boundaries.obstacles):
        key = f"boundaries.obstacles.{k}"
        if o.kind == "plane" and not any(o.normal):
            problems.append(f"{key}.normal: {list(o.normal)!r}; allowed: a non-zero vector")
        if o.kind == "box":
            axes = [axis for axis, lo, hi in zip("xyz", o.lower, o.upper, strict=True)
                    if not lo < hi]
            if axes:
                problems.append(f"{key}.upper: {list(o.upper)!r} is not above lower "
                                f"{list(o.lower)!r} in {', '.join(axes)}; allowed: upper > "
                                "lower in every component")
    resolved = RESOLVED_SPACINGS * g.spacing
    film = scene.film
    lengths = [("film.thickness_noise.correlation_length", film.thickness_noise,
                "correlation_length"),
               ("film.velocity_noise.correlation_length", film.velocity_noise,
                "correlation_length"),
               ("film.random_vortices.radius", film.random_vortices, "radius"),
               *((f"film.vortices.{k}.radius", v, "radius") for k, v in enumerate(film.vortices))]
    for key, spec, name in lengths:
        if spec is not None and getattr(spec, name) < resolved:
            problems.append(f"{key}: {getattr(spec, name)!r} m is not resolved by the "
                            f"particles; allowed: >= {RESOLVED_SPACINGS:g} x geometry.spacing "
                            f"= {resolved:.4g} m")
    if scene.events.ruptures and not scene.topology.enabled:
        problems.append(f"events.ruptures: {len(scene.events.ruptures)} given with "
                        "topology.enabled = false (a rupture is a topology change); allowed: "
                        "topology.enabled = true, or no [[events.ruptures]]")
    return problems


def _duration(scene: Scene) -> tuple[float, str]:
    """Simulated time a run takes, s (relaxation included), and how it is made up."""
    out, relax = scene.output, scene.solver.relax_time
    text = f"{out.frames} frame{'s' if out.frames != 1 else ''} x {out.frame_time!r} s"
    if relax > 0.0:
        text = f"solver.relax_time {relax!r} s + {text}"
    return relax + out.frames * out.frame_time, text


def _steps_problem(scene: Scene, steps: float, dt_text: str, exact: bool) -> list[str]:
    limit = scene.limits.steps
    if not steps > limit:
        return []
    duration, text = _duration(scene)
    many = _many(steps) if exact else f"at least {_many(steps).removeprefix('about ')}"
    return [f"output.frame_time: {text} = {duration:.4g} s need {many} time steps ({dt_text}); "
            f"allowed: at most limits.steps = {limit} (raise it with --set limits.steps=N)"]


def _step_bound_problems(scene: Scene, tension_ok: bool) -> list[str]:
    """A lower bound on the steps before sampling: dt is at most solver.max_dt, and at most
    the flexural bound courant x dx / sqrt(2 gamma / (rho h + m_air)) with the largest tension
    at t = 0, the thinnest film and dx taken as twice the spacing (the samplers' spacings are
    within that)."""
    duration, _ = _duration(scene)
    dt, dt_text = scene.solver.max_dt, f"dt <= solver.max_dt = {scene.solver.max_dt!r} s"
    if tension_ok:
        film = scene.film
        thinnest = min(film.thickness, film.upper_thickness or film.thickness)
        tension = max(_tension(scene, c) for _, c in _concentrations(scene))
        try:
            inertia = scene.fluid.density * thinnest + air_added_mass_of(scene)
            flexural = scene.solver.courant * 2.0 * scene.geometry.spacing / math.sqrt(
                2.0 * tension / inertia)
        except (ValueError, ArithmeticError):
            flexural = math.inf
        if flexural < dt:
            dt, dt_text = flexural, (
                f"dt <= {flexural:.3g} s, the flexural bound at fluid.density = "
                f"{scene.fluid.density!r} kg/m^3, a thickness of {thinnest!r} m and a tension "
                f"of {tension:.4g} N/m")
    try:
        steps = duration / dt
    except (OverflowError, ZeroDivisionError):
        steps = math.inf
    return _steps_problem(scene, steps, dt_text, exact=False)


def _table_problems(scene: Scene) -> tuple[list[str], bool]:
    """Every problem found without particles, and whether the geometry can be sampled."""
    geometry = _geometry_problems(scene)
    surfactant = _surfactant_problems(scene)
    problems = [*geometry, *surfactant, *_setting_problems(scene)]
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
    problems += _step_bound_problems(scene, tension_ok=not surfactant)
    return problems, not geometry


def _particle_problems(scene: Scene, state: FilmState) -> list[str]:
    """The checks against the particles at t = 0: the exact count against limits.particles and
    topology.max_particles, each rupture on the film."""
    problems = []
    if state.count > scene.limits.particles:
        problems.append(f"geometry.spacing: {scene.geometry.spacing!r} m gives {state.count} "
                        f"particles (about {_memory(state.count)} of memory); allowed: at most "
                        f"limits.particles = {scene.limits.particles} (a coarser spacing, or "
                        "raise it with --set limits.particles=N)")
    budget = scene.topology.max_particles
    if scene.topology.enabled and budget is not None and budget < state.count:
        problems.append(f"topology.max_particles: {budget} is below the {state.count} particles "
                        "of the film at t = 0; allowed: >= that count (or leave it out: 4 x the "
                        "initial count)")
    noise, critical = scene.film.thickness_noise, scene.topology.critical_thickness
    if noise is not None and scene.topology.enabled:
        thin = int(np.count_nonzero(state.thickness[~wire_mask(state)] < critical))
        if thin:
            problems.append(f"film.thickness_noise.amplitude: {noise.amplitude!r} makes {thin} "
                            f"particles thinner than topology.critical_thickness = {critical!r} m "
                            f"(thinnest {float(state.thickness.min()):.3g} m): they would "
                            "rupture at once; allowed: a smaller amplitude or critical thickness")
    film_positions = state.positions[~wire_mask(state)]
    for k, spec in enumerate(scene.events.ruptures):
        try:
            Rupture(spec.time, spec.center, spec.radius)
        except ValueError:  # reported by _table_problems
            continue
        offsets = film_positions - np.asarray(spec.center)
        distance = float(np.sqrt(np.min(np.einsum("ij,ij->i", offsets, offsets)))
                         ) if len(offsets) else math.inf
        if distance > spec.radius:
            problems.append(f"events.ruptures.{k}.center: {list(spec.center)!r} m is outside the "
                            f"film: the nearest free film particle is {distance:.4g} m away, "
                            f"more than the radius {spec.radius!r} m")
    return problems


def scene_problems(scene: Scene, state: FilmState | None = None) -> list[str]:
    """What makes ``scene`` unusable beyond its tables' own checks, one ``key: message`` line
    each (empty if nothing):

    - without particles: the geometry against its sampler (spacing below the size, the
      catenoid's critical separation) and the particle count estimated from its area against
      ``limits.particles``; surfactant at or above the Langmuir saturation or with a tension
      <= 0; settings that contradict each other or the geometry (a perturbation of another
      surface, gas in an open film, a bubble's air on a square, wires on a film without one or
      selecting none, a zero obstacle normal, a box with lower >= upper, ruptures with the
      topology off); the topology against the film; the ruptures' times; a lower bound of the
      steps against ``limits.steps``;
    - with the particles (``state``, the scene's film at t = 0; default: built, only if there
      are ruptures to place on the film): the exact count against ``limits.particles`` and
      ``topology.max_particles``, each rupture on the film.

    ``prepare_simulation`` runs these and the checks of the built simulation (its stable dt
    against ``limits.steps``)."""
    problems, sampleable = _table_problems(scene)
    if not sampleable or (state is None and not scene.events.ruptures):
        return problems
    if state is None:
        try:
            state = build_state(scene)
        except (ValueError, ArithmeticError):  # prepare_simulation says why
            return problems
    return problems + _particle_problems(scene, state)


def build_model(scene: Scene, state: FilmState) -> Model:
    """The ``Model`` of ``scene`` whose film at t = 0 is ``state`` (``build_state``)."""
    return Model.build(state, build_parameters(scene), _boundaries(scene, state),
                       terms=build_terms(scene), topology=build_topology(scene),
                       ruptures=build_ruptures(scene))


def _refuse(scene: Scene, lines: list[str]) -> None:
    source = scene.source
    raise SceneError("\n".join(f"{source}: {line}" if source else line for line in lines))


def _attempt(scene: Scene, what: str, build, *args, **kwargs):
    """``build(*args, **kwargs)``, its ValueError (or arithmetic error) a SceneError line: a
    check the scene layer does not mirror still ends in one line, never a traceback."""
    try:
        return build(*args, **kwargs)
    except (ValueError, ArithmeticError) as exc:
        _refuse(scene, [f"{what}: {exc}"])


def prepare_simulation(scene: Scene) -> Simulation:
    """The Simulation of ``scene`` at t = 0 before its relaxation run, after every check that
    ``lamella run`` makes before it starts (``lamella validate`` runs exactly this):
    ``scene_problems`` without particles, then with them, then the built simulation's stable dt
    against ``limits.steps``. Raises SceneError, one ``key: message`` line per problem (each
    prefixed with the scene's file when it was loaded from one)."""
    problems, _ = _table_problems(scene)
    if problems:
        _refuse(scene, problems)
    state = _attempt(scene, "geometry: the film cannot be sampled", build_state, scene)
    problems = _particle_problems(scene, state)
    if problems:
        _refuse(scene, problems)
    model = _attempt(scene, "the model cannot be built", build_model, scene, state)
    sim = _attempt(
        scene, "the film at t = 0", Simulation.from_model, model, state,
        enclosed="all" if scene.gas.enclosed else (),
        outside_pressure=scene.gas.outside_pressure, adiabatic_index=scene.gas.adiabatic_index,
        gas_reference=scene.gas.reference_point, seed=scene.geometry.seed)
    dt, bound = sim.stable_dt()
    duration, _ = _duration(scene)
    steps = duration / dt if dt > 0.0 else math.inf
    problems = _steps_problem(scene, steps, f"the stable dt of the film at t = 0 is {dt:.3g} s, "
                              f"its {bound} bound", exact=True)
    if problems:
        _refuse(scene, problems)
    return sim


def build_simulation(scene: Scene) -> Simulation:
    """The Simulation of ``scene`` at t = 0 (after the scene's relaxation run, if any).

    Raises SceneError (``key: message`` lines) for every problem ``prepare_simulation`` finds."""
    sim = prepare_simulation(scene)
    if scene.solver.relax_time > 0.0:
        sim.relax(scene.solver.relax_time, scene.solver.relax_damping_time)
        # the relaxation ends at rest: the initial motion starts from the settled film
        film, ws = sim.state, sim.workspace
        film.velocities[:] = initial_velocities(scene, film.positions, ws.normals,
                                                ~wire_mask(film), ws.areas)
    return sim
