"""The scene file format: pydantic models, one per TOML table. SI units in every description,
enums as strings, unknown keys are errors.

Values are typed strictly, the same way in both kinds of tables: a number is a TOML integer or
float (an integer is accepted where a float is asked for, a string never: ``spacing = "2e-3"`` is
an error), an integer only a TOML integer (not ``3.0`` nor ``"3"``), a flag only ``true`` or
``false`` (not ``"yes"`` nor ``1``). ``--set key=value`` reads the value as a TOML value, so
overrides stay typed.

Two kinds of tables:

- the scene's own description (what to sample, where, what encloses gas, what to write):
  written here by hand;
- the model's parameters: GENERATED from the declarations of ``FilmParameters``,
  ``TopologyParameters`` and every registered force term (``lamella.parameters.parameter``:
  unit, bounds, description, scene key), so that each parameter is declared once. A field's
  scene key is its metadata's ``scene`` ('table.key'), or ``topology.<field>`` for the topology
  parameters and ``terms.<term>.<field>`` for a term's; an optional term also gets
  ``terms.<term>.enabled``. ``scene_model()`` builds the ``Scene`` model of the registered terms
  (a term registered later appears in it); ``Scene`` is the model at import time.

``lamella schema`` prints the JSON Schema; ``docs/scene-format.md`` is generated from it
(``python -m lamella.scene.docs``).
"""

from __future__ import annotations

import enum
from dataclasses import MISSING
from dataclasses import Field as DataclassField
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    StrictBool,
    create_model,
    model_validator,
)

from lamella.parameters import parameters_of
from lamella.params import FilmParameters
from lamella.terms import registry
from lamella.topology.params import TopologyParameters

__all__ = ["BYTES_PER_PARTICLE", "SCHEMA_VERSION", "Scene", "parameter_owners", "scene_key",
           "scene_model"]

SCHEMA_VERSION = 1

# strict: a float accepts an int but no string or bool; an int accepts only an int
Positive = Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Vector = tuple[Finite, Finite, Finite]
Count = Annotated[int, Field(strict=True, ge=1)]
Flag = StrictBool

BYTES_PER_PARTICLE = 2048
"""Peak memory of a step per film particle, bytes, for the estimate behind ``limits.particles``
(measured: 1.6 KiB per particle over a step of a 125k-particle bubble, rounded up)."""


class Table(BaseModel):
    """A TOML table: unknown keys are errors, values are checked, models are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class SceneInfo(Table):
    """What the scene is."""

    name: str = Field(description="Scene name (the preset's name for presets).")
    description: str = Field("", description="What the scene shows.")
    paper_figure: str = Field("", description="The figure of Wang et al. 2021 it mirrors, if any.")
    status: Literal["complete", "dynamics only"] = Field(
        "complete", description="'dynamics only': the scene needs physics that lamella does not "
        "have; it runs the film dynamics that exist (every preset is 'complete').")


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
    jitter: Annotated[float, Field(strict=True, ge=0, lt=0.5)] = Field(
        0.0, description="Random tangential displacement of each particle, in spacings.")
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(0, description="Seed of the jitter.")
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


class ThicknessNoise(Table):
    """Band-limited noise in the thickness at t = 0 (``lamella.initial``;
    docs/design/initial_conditions.md)."""

    amplitude: Annotated[float, Field(strict=True, gt=0, le=1, allow_inf_nan=False)] = Field(
        description="Relative rms of the thickness (dimensionless; log-normal, so the thickness "
        "stays positive; the film's liquid is unchanged).")
    correlation_length: Positive = Field(
        description="Correlation length l of the pattern, m (covariance exp(-r^2 / (2 l^2)); at "
        "least 2 x geometry.spacing).")
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(0, description="Seed of the pattern.")


class Vortex(Table):
    """A Lamb-Oseen vortex in the film's tangential velocity at t = 0 (divergence-free)."""

    center: Vector = Field(description="Centre, m (world frame; on or near the film).")
    radius: Positive = Field(description="Core radius r_c, m (the speed peaks at 1.12 r_c; at "
                             "least 2 x geometry.spacing).")
    circulation: Finite = Field(description="Circulation Gamma round the core, m^2/s (> 0: "
                                "anticlockwise seen from the side the film's normal points to).")


class RandomVortices(Table):
    """Lamb-Oseen vortices at random film particles, of random sense (the paper's seeded
    vortices)."""

    count: Count = Field(description="How many.")
    radius: Positive = Field(description="Core radius of each, m (at least 2 x "
                             "geometry.spacing).")
    circulation: Positive = Field(description="Circulation of each, m^2/s (its sign is random).")
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(0, description="Seed of the centres "
                                                           "and senses.")


class VelocityNoise(Table):
    """Band-limited divergence-free tangential velocity at t = 0: n x grad psi of a noise stream
    function psi."""

    speed: Positive = Field(description="Area-weighted rms speed over the free film, m/s.")
    correlation_length: Positive = Field(
        description="Correlation length l of the stream function, m (at least 2 x "
        "geometry.spacing).")
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(0, description="Seed of the pattern.")


class Film(Table):
    """The film at t = 0: its liquid, its surfactant and its tangential motion."""

    thickness: Positive = Field(5e-7, description="Total film thickness, m.")
    upper_thickness: Positive | None = Field(
        None, description="If set, the thickness of the film above z = 0 (world frame), m: a "
        "thick film over a thin one (Rayleigh-Taylor).")
    surfactant_concentration: NonNegative = Field(
        4.1e-6, description="Surfactant per area of one interface, mol/m^2 (4.1e-6 with the "
        "default linear law: gamma = 0.03 N/m, E = 0.02 N/m).")
    surfactant_spot: SurfactantSpot | None = Field(None, description="A spot of more (or less) "
                                                   "surfactant.")
    thickness_noise: ThicknessNoise | None = Field(
        None, description="Band-limited noise in the thickness (on top of upper_thickness).")
    vortices: list[Vortex] = Field(default_factory=list, description="Vortices in the initial "
                                   "tangential velocity.")
    random_vortices: RandomVortices | None = Field(None, description="Vortices at random places.")
    velocity_noise: VelocityNoise | None = Field(None, description="Band-limited "
                                                 "divergence-free tangential velocity.")


class Gas(Table):
    """Gas enclosed by a closed film."""

    enclosed: Flag = Field(False, description="The film encloses gas (a bubble), at rest with "
                           "its Laplace pressure at t = 0.")
    outside_pressure: Positive = Field(101325.0, description="Pressure outside, Pa.")
    adiabatic_index: Annotated[float, Field(strict=True, ge=1.0, le=5.0 / 3.0)] = Field(
        1.0, description="1 isothermal, 1.4 adiabatic air.")
    reference_point: Vector | None = Field(
        None, description="Point for the gas volume by the divergence theorem, m (on the plane "
        "for a half bubble on a wall; default: the particles' centroid).")


class Air(Table):
    """The air's inertia on the film's normal motion (potential flow)."""

    model: Literal["none", "bubble", "constant"] = Field(
        "none", description="Air's added mass on normal motion: 'bubble' rho_air R "
        "(1/(l+1) + 1/l) with the geometry's radius, 'constant' the value below.")
    degree: Count = Field(2, description="Shape-mode degree l ('bubble').")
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


class Output(Table):
    """What the run folder gets."""

    frames: Count = Field(50, description="Frames to write.")
    frame_time: Positive = Field(1e-3, description="Simulated time per frame, s.")
    checkpoint_every: Count = Field(10, description="A checkpoint every "
                                                          "this many frames.")
    vtk: Flag = Field(True, description="Write frames/frame_NNNNN.vtp and film.pvd.")
    usd: Flag = Field(True, description="Write film.usdc (time-sampled points and primvars).")
    mesh: Flag = Field(True, description="Also write the film's triangle mesh (vertices at the "
                       "particles): frames/surface_NNNNN.vtp and .ply, surface.pvd, and "
                       "/film/surface in film.usdc.")


class Limits(Table):
    """Guards against runs that would exhaust the machine or never finish; not in run.json.

    Checked before anything is allocated or run, by ``lamella validate`` and ``lamella run``
    alike. Not part of the scene's identity: they are left out of its dump, its hash and
    run.json, so raising one with ``--set`` does not stop a resume."""

    particles: Count = Field(2_000_000, description="The most film particles at t = 0: the "
                             "count is estimated from the geometry's area / spacing^2 before "
                             "sampling (each needs about 2 KiB while stepping, so the default "
                             "is about 4 GiB), and checked exactly once sampled.")
    steps: Count = Field(100_000_000, description="The most time steps a run may need: "
                         "(solver.relax_time + output.frames x output.frame_time) / dt, with dt "
                         "bounded by solver.max_dt and the flexural bound before sampling, and "
                         "the stable dt of the film at t = 0 once sampled.")


class Render(Table):
    """Camera for renders (used by the rendering issue)."""

    camera_position: Vector | None = Field(None, description="Camera position, m.")
    camera_target: Vector | None = Field(None, description="Point the camera looks at, m.")
    camera_motion: Literal["fixed", "orbit"] = Field(
        "fixed", description="'orbit' turns the camera once around the vertical axis through "
        "its target over the rendered frames (a turntable).")




# --- the generated tables ------------------------------------------------------------------


def parameter_owners() -> list[tuple[type, str]]:
    """(parameter dataclass, its default table) of every parameter a scene file sets: the
    film parameters (each field names its key), the topology parameters, the registered
    terms, in this order."""
    return [(FilmParameters, ""), (TopologyParameters, "topology"),
            *((term, f"terms.{term.name}") for term in registry.TERMS)]


def scene_key(field: DataclassField, table: str) -> str | None:
    """The 'table.key' of a parameter field in scene files (None: not in scene files)."""
    key = field.metadata["scene"]
    if key == "-":
        return None
    return key or f"{table}.{field.name}"


# keys of the generated tables that describe the scene rather than the model
_SCENE_KEYS: dict[str, dict[str, tuple[Any, Any]]] = {
    "forces": {"pokes": (list[Poke], Field(default_factory=list, description="Gaussian pushes "
                                           "in time and space."))},
    "solver": {
        "relax_time": (NonNegative, Field(0.0, description="Damped settling run before t = 0, "
                                          "s.")),
        "relax_damping_time": (Positive, Field(2e-3, description="Its velocity decay time, "
                                               "s.")),
    },
}
_TABLE_DOCS = {
    "fluid": "The liquid.",
    "surfactant": "The surfactant's equation of state and transport.",
    "forces": "Gravity and scene forces.",
    "solver": "Numerical parameters (each named, each documented in docs/design/dynamics.md).",
    "topology": "Topology changes: rupture, film <-> droplet transitions and resampling.",
    "terms": "The force terms' own parameters, one table per term (lamella.terms).",
}


def _description(field: DataclassField) -> str:
    unit = field.metadata["unit"]
    text = field.metadata["description"].rstrip(".")
    return text + {"": ".", "-": " (dimensionless)."}.get(unit, f", {unit}.")


def _pydantic_field(field: DataclassField) -> tuple[Any, Any]:
    """(annotation, pydantic Field) of a parameter: bounds, default, description."""
    meta, bounds = field.metadata, field.metadata["bounds"]
    default = field.default if field.default is not MISSING else field.default_factory()
    limits = {k: v for k, v in (("gt", bounds.gt), ("ge", bounds.ge), ("lt", bounds.lt),
                                ("le", bounds.le)) if v is not None}
    if isinstance(default, bool):
        annotation: Any = Flag
    elif isinstance(default, enum.Enum):
        annotation = Literal[tuple(member.value for member in type(default))]
        default = default.value
    elif isinstance(default, tuple):
        annotation = Vector
    elif bounds.integer:
        annotation = Annotated[int, Field(strict=True, **limits)]
    else:
        annotation = Annotated[float, Field(strict=True, allow_inf_nan=False, **limits)]
    if meta["optional"]:
        annotation = annotation | None
    return annotation, Field(default, description=_description(field))


def _table_model(path: str, keys: dict[str, tuple[Any, Any]]) -> type[Table]:
    name = "".join(part.title().replace("_", "") for part in path.split("."))
    return create_model(name, __base__=Table, __doc__=_TABLE_DOCS.get(path, ""), **keys)


def _parameter_tables() -> dict[str, type[Table]]:
    """The generated tables by top-level name (fluid, surfactant, forces, solver, topology,
    terms)."""
    keys: dict[str, dict[str, tuple[Any, Any]]] = {
        table: {} for table in ("fluid", "surfactant", "forces", "solver", "topology")}
    term_tables: dict[str, dict[str, tuple[Any, Any]]] = {}
    term_docs: dict[str, str] = {}
    for owner, table in parameter_owners():
        if table.startswith("terms."):
            term = table.split(".", 1)[1]
            term_tables.setdefault(term, {})
            term_docs[term] = " ".join((owner.__doc__ or "").strip().split("\n\n")[0].split())
            if owner.optional:
                term_tables[term]["enabled"] = (Flag, Field(False, description=(
                    f"Include the {term} term (off by default).")))
        for field in parameters_of(owner):
            key = scene_key(field, table)
            if key is None:
                continue
            path, _, leaf = key.rpartition(".")
            target = term_tables[path.split(".", 1)[1]] if path.startswith("terms.") else \
                keys.setdefault(path, {})
            target[leaf] = _pydantic_field(field)
    for table, extra in _SCENE_KEYS.items():
        keys[table].update(extra)
    tables = {table: _table_model(table, fields) for table, fields in keys.items()}
    term_models = {}
    for term, fields in term_tables.items():
        if not fields:  # a term without parameters of its own in scene files
            continue
        model = _table_model(f"terms.{term}", fields)
        model.__doc__ = term_docs[term]
        term_models[term] = (model, Field(default_factory=model))
    tables["terms"] = _table_model("terms", term_models)
    return tables


class _SceneBase(Table):
    """The base of ``Scene``: the file it was loaded from, for messages (not a field: it is in
    no dump, hash or schema)."""

    _source: str = PrivateAttr("")

    @property
    def source(self) -> str:
        """The file the scene was loaded from ('' if it was not loaded from one)."""
        return self._source

    def loaded_from(self, source: str) -> _SceneBase:
        """Record the file the scene was loaded from (for messages); returns the scene."""
        self._source = source
        return self


_MODELS: dict[tuple, type[Table]] = {}


def scene_model() -> type[Table]:
    """The ``Scene`` model of the currently registered terms (built once per registry)."""
    signature = tuple(registry.TERMS)
    if signature not in _MODELS:
        t = _parameter_tables()
        scene = create_model(
            "Scene", __base__=_SceneBase, __doc__="A lamella scene: one TOML file.",
            schema_version=(Literal[1], Field(description="Scene format version: 1.")),
            scene=(SceneInfo, ...),
            geometry=(Geometry, ...),
            film=(Film, Field(default_factory=Film)),
            fluid=(t["fluid"], Field(default_factory=t["fluid"])),
            surfactant=(t["surfactant"], Field(default_factory=t["surfactant"])),
            gas=(Gas, Field(default_factory=Gas)),
            air=(Air, Field(default_factory=Air)),
            boundaries=(Boundaries, Field(default_factory=Boundaries)),
            forces=(t["forces"], Field(default_factory=t["forces"])),
            events=(Events, Field(default_factory=Events)),
            solver=(t["solver"], Field(default_factory=t["solver"])),
            topology=(t["topology"], Field(default_factory=t["topology"])),
            terms=(t["terms"], Field(default_factory=t["terms"])),
            output=(Output, Field(default_factory=Output)),
            render=(Render, Field(default_factory=Render)),
            limits=(Limits, Field(default_factory=Limits, exclude=True)),
        )
        _MODELS[signature] = scene
    return _MODELS[signature]


Scene = scene_model()
_tables = Scene.model_fields
Fluid, Surfactant, Forces = (_tables[k].annotation for k in ("fluid", "surfactant", "forces"))
Solver, Topology, Terms = (_tables[k].annotation for k in ("solver", "topology", "terms"))
