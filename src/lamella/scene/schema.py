"""The scene file format: pydantic models, one per TOML table. SI units in every description,
enums as strings, defaults defined here once, unknown keys are errors.

``lamella schema`` prints the JSON Schema generated from these models; ``docs/scene-format.md``
is generated from it (``python -m lamella.scene.docs``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from lamella.topology.params import TopologyParameters

__all__ = ["SCHEMA_VERSION", "Scene"]

SCHEMA_VERSION = 1

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Vector = tuple[Finite, Finite, Finite]
AboveOne = Annotated[float, Field(gt=1, allow_inf_nan=False)]
Count = Annotated[int, Field(ge=1)]

_TOPOLOGY = TopologyParameters()  # the defaults of [topology], defined once in the dataclass


class Table(BaseModel):
    """A TOML table: unknown keys are errors, values are checked, models are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class SceneInfo(Table):
    """What the scene is."""

    name: str = Field(description="Scene name (the preset's name for presets).")
    description: str = Field("", description="What the scene shows.")
    paper_figure: str = Field("", description="The figure of Wang et al. 2021 it mirrors, if any.")
    status: Literal["complete", "dynamics only"] = Field(
        "complete", description="'dynamics only': the scene needs topology changes (rupture, "
        "droplets) that lamella does not have yet; it runs the film dynamics that exist.")


class Perturbation(Table):
    """An initial shape perturbation."""

    kind: Literal["none", "l2_mode", "square_mode"] = Field(
        "none", description="Initial shape perturbation: 'l2_mode' (the lowest coupled l = 2 "
        "shape mode of a sphere), 'square_mode' (the fundamental membrane mode of a square).")
    amplitude: NonNegative = Field(0.0, description="Its amplitude, m.")


class Geometry(Table):
    """The sampled surface, its resolution and its placement."""

    kind: Literal["sphere", "hemisphere", "disk", "square", "catenoid", "ellipsoid"] = Field(
        description="The sampled surface.")
    spacing: Positive = Field(description="Particle spacing (sqrt of the area per particle), m.")
    radius: Positive | None = Field(None, description="Sphere, hemisphere or disk radius, m.")
    side: Positive | None = Field(None, description="Square side, m.")
    ring_radius: Positive | None = Field(None, description="Catenoid ring radius, m.")
    separation: Positive | None = Field(None, description="Catenoid ring separation, m.")
    semi_axes: tuple[Positive, Positive, Positive] | None = Field(
        None, description="Ellipsoid semi-axes (a, b, c), m.")
    jitter: Annotated[float, Field(ge=0, lt=0.5)] = Field(
        0.0, description="Random tangential displacement of each particle, in spacings.")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="Seed of the jitter.")
    rotation: Vector = Field(
        (0.0, 0.0, 0.0), description="Rotation of the sampled surface about x, then y, then z "
        "(degrees), e.g. (90, 0, 0) stands a disk in the plane normal to y.")
    center: Vector = Field((0.0, 0.0, 0.0), description="Translation after the rotation, m.")
    perturbation: Perturbation = Field(default_factory=Perturbation)

    @model_validator(mode="after")
    def _sizes(self) -> Geometry:
        needed = {"sphere": ("radius",), "hemisphere": ("radius",), "disk": ("radius",),
                  "square": ("side",), "catenoid": ("ring_radius", "separation"),
                  "ellipsoid": ("semi_axes",)}[self.kind]
        missing = [name for name in needed if getattr(self, name) is None]
        if missing:
            raise ValueError(f"a {self.kind} needs {', '.join(missing)}")
        return self


class SurfactantSpot(Table):
    """A spot of more (or less) surfactant with a smooth edge."""

    center: Vector = Field(description="Centre of the spot, m (before nothing: world frame).")
    radius: Positive = Field(description="Radius of the spot, m (a smooth cosine edge).")
    concentration: NonNegative = Field(description="Concentration at its centre, mol/m^2.")


class Film(Table):
    """The liquid and the surfactant on the film at t = 0."""

    thickness: Positive = Field(5e-7, description="Total film thickness, m.")
    upper_thickness: Positive | None = Field(
        None, description="If set, the thickness of the film above z = 0 (world frame), m: a "
        "thick film over a thin one (Rayleigh-Taylor).")
    surfactant_concentration: NonNegative = Field(
        4.1e-6, description="Surfactant per area of one interface, mol/m^2 (4.1e-6 with the "
        "default linear law: gamma = 0.03 N/m, E = 0.02 N/m).")
    surfactant_spot: SurfactantSpot | None = Field(None, description="A spot of more (or less) "
                                                   "surfactant.")


class Fluid(Table):
    """The liquid."""

    density: Positive = Field(1000.0, description="Liquid density, kg/m^3.")
    viscosity: NonNegative = Field(1e-3, description="Dynamic viscosity, Pa s.")


class Surfactant(Table):
    """The surfactant's equation of state and transport."""

    equation_of_state: Literal["linear", "langmuir"] = Field(
        "linear", description="gamma(Gamma): 'linear' gamma0 - R T Gamma or 'langmuir' "
        "gamma0 + R T Gamma_inf ln(1 - Gamma/Gamma_inf).")
    tension_clean: Positive = Field(0.04, description="gamma0 of the law, N/m.")
    temperature: Positive = Field(293.15, description="Temperature, K.")
    saturation_concentration: Positive = Field(6e-6, description="Gamma_inf (Langmuir), "
                                               "mol/m^2.")
    diffusivity: NonNegative = Field(1e-9, description="Surface diffusivity, m^2/s.")


class Gas(Table):
    """Gas enclosed by a closed film."""

    enclosed: bool = Field(False, description="The film encloses gas (a bubble), at rest with "
                           "its Laplace pressure at t = 0.")
    outside_pressure: Positive = Field(101325.0, description="Pressure outside, Pa.")
    adiabatic_index: Annotated[float, Field(ge=1.0, le=5.0 / 3.0)] = Field(
        1.0, description="1 isothermal, 1.4 adiabatic air.")
    reference_point: Vector | None = Field(
        None, description="Point for the gas volume by the divergence theorem, m (on the plane "
        "for a half bubble on a wall; default: the particles' centroid).")


class Air(Table):
    """The air's inertia on the film's normal motion (potential flow)."""

    model: Literal["none", "bubble", "constant"] = Field(
        "none", description="Air's added mass on normal motion: 'bubble' rho_air R "
        "(1/(l+1) + 1/l) with the geometry's radius, 'constant' the value below.")
    degree: Annotated[int, Field(ge=1)] = Field(2, description="Shape-mode degree l ('bubble').")
    added_mass: NonNegative = Field(0.0, description="Added mass per area, kg/m^2 ('constant').")


class Motion(Table):
    """A kinematic motion."""

    kind: Literal["fixed", "translation", "rotation"] = Field("fixed", description="How it moves.")
    velocity: Vector = Field((0.0, 0.0, 0.0), description="Translation velocity, m/s.")
    center: Vector = Field((0.0, 0.0, 0.0), description="Rotation centre, m.")
    axis: Vector = Field((0.0, 0.0, 1.0), description="Rotation axis.")
    angular_velocity: Finite = Field(0.0, description="Rotation rate, rad/s.")


class WireSpec(Table):
    """A wire and how it moves."""

    which: Literal["all", "lower", "upper"] = Field(
        "all", description="The wire particles it moves: all, or those below / above z = 0 "
        "in the sampled frame (the catenoid's two rings).")
    motion: Motion = Field(default_factory=Motion)


class ObstacleSpec(Table):
    """An analytic solid; only the keys of its kind are used."""

    kind: Literal["plane", "sphere", "box"] = Field(description="Analytic solid (free slip).")
    point: Vector = Field((0.0, 0.0, 0.0), description="Plane: a point on it, m.")
    normal: Vector = Field((0.0, 0.0, 1.0), description="Plane: outward normal.")
    center: Vector = Field((0.0, 0.0, 0.0), description="Sphere: centre, m.")
    radius: Positive = Field(1.0, description="Sphere: radius, m.")
    lower: Vector = Field((0.0, 0.0, 0.0), description="Box: lower corner, m.")
    upper: Vector = Field((1.0, 1.0, 1.0), description="Box: upper corner, m.")


class Boundaries(Table):
    """Wires and obstacles."""

    wires: list[WireSpec] = Field(default_factory=list, description="Wire motions (default: "
                                  "all wires fixed).")
    obstacles: list[ObstacleSpec] = Field(default_factory=list)


class Poke(Table):
    """A Gaussian push in time and space."""

    time: NonNegative = Field(description="Start, s.")
    duration: Positive = Field(description="Length, s.")
    center: Vector = Field(description="Where, m (world frame).")
    radius: Positive = Field(description="Gaussian radius, m.")
    acceleration: Vector = Field(description="Peak acceleration, m/s^2.")


class Forces(Table):
    """Gravity and scene forces."""

    gravity: Vector = Field((0.0, 0.0, 0.0), description="Gravity, m/s^2 (e.g. (0, 0, -9.81)).")
    pokes: list[Poke] = Field(default_factory=list, description="Gaussian pushes in time and "
                              "space.")


class RuptureSpec(Table):
    """A hole opened at a given time."""

    time: NonNegative = Field(description="When, s (before the scene's end, output.frames x "
                              "output.frame_time).")
    center: Vector = Field(description="Where, m (world frame): every free film particle "
                           "within radius of it ruptures (its liquid becomes a droplet).")
    radius: Positive = Field(description="Radius of the hole, m (at least one free film "
                             "particle must lie within it).")


class Events(Table):
    """Scene events."""

    ruptures: list[RuptureSpec] = Field(default_factory=list, description="Holes opened at "
                                        "given times.")


class Solver(Table):
    """Numerical parameters (each named, each documented in docs/design/dynamics.md)."""

    courant: Annotated[float, Field(gt=0, le=1)] = Field(0.8, description="dt = courant x the "
                                                         "smallest stability bound.")
    max_dt: Positive = Field(1e-3, description="Largest time step, s.")
    kernel: Literal["wendland_c2", "cubic_spline"] = Field("wendland_c2")
    support_factor: Annotated[float, Field(gt=1)] = Field(3.0, description="Kernel support, in "
                                                          "spacings.")
    marangoni_form: Literal["symmetric", "corrected"] = Field("symmetric")
    background_pressure: NonNegative = Field(0.01, description="Regularising 2-D pressure, N/m.")
    hyperviscosity: NonNegative = Field(0.3, description="Tangential regulariser per step.")
    xsph: Annotated[float, Field(ge=0, lt=1)] = Field(0.0, description="XSPH factor.")
    artificial_viscosity: NonNegative = Field(0.0, description="Extra kinematic viscosity, "
                                              "m^2/s.")
    thickness_blend_rate: NonNegative = Field(10.0, description="Advected thickness relaxation "
                                              "towards the SPH thickness, 1/s.")
    max_speed: Positive = Field(100.0, description="Faster is a failure, m/s.")
    relax_time: NonNegative = Field(0.0, description="Damped settling run before t = 0, s.")
    relax_damping_time: Positive = Field(2e-3, description="Its velocity decay time, s.")


class Topology(Table):
    """Topology changes: rupture, film <-> droplet transitions and resampling.

    The keys and defaults of ``lamella.topology.params.TopologyParameters``, one to one."""

    enabled: bool = Field(_TOPOLOGY.enabled, description="Change topology at all (false: the "
                          "film keeps its particles; free edges still feel their tension).")
    critical_thickness: Positive = Field(
        _TOPOLOGY.critical_thickness, description="A free film particle thinner than this "
        "ruptures (its liquid becomes a droplet and a hole opens), m (black films are 5-30 nm "
        "thick; below film.thickness).")
    air_density: NonNegative = Field(_TOPOLOGY.air_density, description="Air around the "
                                     "droplets, for their drag, kg/m^3.")
    air_viscosity: NonNegative = Field(_TOPOLOGY.air_viscosity, description="Air's dynamic "
                                       "viscosity, for the droplets' drag, Pa s.")
    shock_viscosity: NonNegative = Field(
        _TOPOLOGY.shock_viscosity, description="Alpha of the Monaghan artificial viscosity on "
        "approaching pairs in the free-edge band (the retracting rim is a shock), "
        "dimensionless.")
    rim_thickness_ratio: AboveOne = Field(
        _TOPOLOGY.rim_thickness_ratio, description="An edge particle thicker than this x the "
        "film's median thickness sheds its liquid as a droplet; an interior particle thicker than "
        "that keeps it and drips the rest, dimensionless.")
    min_neighbors: Count = Field(
        _TOPOLOGY.min_neighbors, description="A free particle with fewer film neighbours has "
        "left the film and becomes a droplet, particles.")
    split_factor: AboveOne = Field(
        _TOPOLOGY.split_factor, description="A free particle whose spacing sqrt(A) exceeds "
        "this x the target spacing is split in two, dimensionless.")
    merge_factor: Annotated[float, Field(gt=0, lt=1)] = Field(
        _TOPOLOGY.merge_factor, description="Free particles closer than this x the target "
        "spacing merge, dimensionless.")
    resample_every: Count = Field(_TOPOLOGY.resample_every, description="Resample every this "
                                  "many steps.")
    max_particles: Count | None = Field(
        _TOPOLOGY.max_particles, description="The particle budget, particles: resampling "
        "beyond it stops the run with a message (default: 4 x the initial count).")
    droplet_capture: NonNegative = Field(
        _TOPOLOGY.droplet_capture, description="A droplet merges back into the film when its "
        "centre is closer to a film particle (with a full neighbourhood) than its radius plus "
        "this x the spacing, dimensionless.")


class Output(Table):
    """What the run folder gets."""

    frames: Annotated[int, Field(ge=1)] = Field(50, description="Frames to write.")
    frame_time: Positive = Field(1e-3, description="Simulated time per frame, s.")
    checkpoint_every: Annotated[int, Field(ge=1)] = Field(10, description="A checkpoint every "
                                                          "this many frames.")
    vtk: bool = Field(True, description="Write frames/frame_NNNNN.vtp and film.pvd.")
    usd: bool = Field(True, description="Write film.usdc (time-sampled points and primvars).")
    mesh: bool = Field(True, description="Also write the film's triangle mesh (vertices at the "
                       "particles): frames/surface_NNNNN.vtp and .ply, surface.pvd, and "
                       "/film/surface in film.usdc.")


class Render(Table):
    """Camera for renders (used by the rendering issue)."""

    camera_position: Vector | None = Field(None, description="Camera position, m.")
    camera_target: Vector | None = Field(None, description="Point the camera looks at, m.")
    camera_motion: Literal["fixed", "orbit"] = Field(
        "fixed", description="'orbit' turns the camera once around the vertical axis through "
        "its target over the rendered frames (a turntable).")


class Scene(Table):
    """A lamella scene: one TOML file."""

    schema_version: Literal[1] = Field(description="Scene format version: 1.")
    scene: SceneInfo
    geometry: Geometry
    film: Film = Field(default_factory=Film)
    fluid: Fluid = Field(default_factory=Fluid)
    surfactant: Surfactant = Field(default_factory=Surfactant)
    gas: Gas = Field(default_factory=Gas)
    air: Air = Field(default_factory=Air)
    boundaries: Boundaries = Field(default_factory=Boundaries)
    forces: Forces = Field(default_factory=Forces)
    events: Events = Field(default_factory=Events)
    solver: Solver = Field(default_factory=Solver)
    topology: Topology = Field(default_factory=Topology)
    output: Output = Field(default_factory=Output)
    render: Render = Field(default_factory=Render)
