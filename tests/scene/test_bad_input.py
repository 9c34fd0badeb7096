"""Bad scene input (issue 11, class 9): every case is refused by ``lamella validate`` and by
``lamella run`` alike with exit 2 and one line per problem (the file, the key, the value, what is
allowed), never a traceback, a hang or an allocation of the estimated size.

Each case is a scene (a TOML text or raw bytes) and ``--set`` overrides, with a fragment that the
message must hold. ``BASE`` is a 5 mm bubble of 314 particles and one frame of 0.1 ms."""

import re
from types import UnionType
from typing import Annotated, Union, get_args, get_origin

import pytest
from pydantic import BaseModel, ValidationError

from lamella.cli import main
from lamella.scene import SceneError, load_scene
from lamella.scene.builders import estimated_particles, prepare_simulation
from lamella.scene.load import parse_override
from lamella.scene.schema import scene_model

BASE = """schema_version = 1
[scene]
name = "t"
[geometry]
kind = "sphere"
radius = 0.005
spacing = 1e-3
[output]
frames = 1
frame_time = 1e-4
vtk = false
usd = false
mesh = false
"""
DISK = BASE.replace('kind = "sphere"', 'kind = "disk"')
SQUARE = BASE.replace('kind = "sphere"', 'kind = "square"').replace("radius = 0.005",
                                                                     "side = 0.01")
CATENOID = BASE.replace('kind = "sphere"', 'kind = "catenoid"').replace(
    "radius = 0.005", "ring_radius = 0.005\nseparation = 0.004")
ELLIPSOID = BASE.replace('kind = "sphere"', 'kind = "ellipsoid"').replace(
    "radius = 0.005", "semi_axes = [0.005, 0.004, 0.003]")
LANGMUIR = '[surfactant]\nequation_of_state = "langmuir"\ntension_clean = 0.072\n'
WIRE = '[[boundaries.wires]]\nwhich = "{which}"\nmotion = {{ kind = "translation", ' \
       'velocity = [0.0, 0.0, 0.01] }}\n'


def _set(text, key, value):
    """``text`` with ``key = value`` in place of the line of that key."""
    out, count = re.subn(rf"(?m)^{key} = .*$", f"{key} = {value}", text)
    assert count == 1, key
    return out


# (id, scene text or bytes, --set overrides, a fragment of the message)
CASES = [
    # files that are not UTF-8 TOML text
    ("binary file", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", [], "not a text file"),
    ("latin-1 file", BASE.replace('"t"', '"caf\xe9"').encode("latin-1"), [],
     "byte 0xe9 at offset"),
    ("utf-16 file", BASE.encode("utf-16"), [], "is not UTF-8"),
    ("NUL byte", BASE.encode() + b"\x00\n", [], "a NUL byte at offset"),
    ("2 MiB file", BASE.encode() + b"#" * (2 << 20) + b"\n", [],
     "more than 1048576 bytes, not a scene file"),
    # lax type coercion, in the hand-written tables and in the generated ones
    ("spacing string", _set(BASE, "spacing", '"2e-3"'), [],
     "geometry.spacing: '2e-3' is a string; allowed: a number"),
    ("vtk string", _set(BASE, "vtk", '"yes"'), [],
     "output.vtk: 'yes' is a string; allowed: true or false"),
    ("frames string", _set(BASE, "frames", '"3"'), [],
     "output.frames: '3' is a string; allowed: an integer"),
    ("frames float", _set(BASE, "frames", "3.0"), [], "output.frames: 3.0 is a float"),
    ("enclosed integer", BASE + "[gas]\nenclosed = 1\n", [],
     "gas.enclosed: 1 is an integer; allowed: true or false"),
    ("seed boolean", BASE.replace("spacing = 1e-3", "spacing = 1e-3\nseed = true"), [],
     "geometry.seed: True is a boolean; allowed: an integer"),
    ("density string", BASE + '[fluid]\ndensity = "1000"\n', [],
     "fluid.density: '1000' is a string"),
    ("courant boolean", BASE + "[solver]\ncourant = true\n", [],
     "solver.courant: True is a boolean"),
    ("topology flag string", BASE + '[topology]\nenabled = "false"\n', [],
     "topology.enabled: 'false' is a string"),
    ("topology count float", BASE + "[topology]\nmin_neighbors = 3.0\n", [],
     "topology.min_neighbors: 3.0 is a float"),
    ("term flag integer", BASE + "[terms.trouton_viscosity]\nenabled = 1\n", [],
     "terms.trouton_viscosity.enabled: 1 is an integer"),
    ("gravity string", BASE + '[forces]\ngravity = ["0", 0, -9.81]\n', [],
     "forces.gravity.0: '0' is a string"),
    ("--set frames float", BASE, ["output.frames=3.5"], "output.frames: 3.5 is a float"),
    ("--set vtk bare word", BASE, ["output.vtk=yes"], "output.vtk: 'yes' is a string"),
    ("--set spacing quoted", BASE, ['geometry.spacing="2e-3"'], "'2e-3' is a string"),
    # values the schema accepts but the samplers or the solver refuse
    ("spacing at the radius", _set(BASE, "spacing", "0.005"), [],
     "geometry.spacing: 0.005 m; allowed: < geometry.radius = 0.005 m"),
    ("spacing above the side", _set(SQUARE, "spacing", "0.02"), [],
     "allowed: < geometry.side = 0.01 m"),
    ("spacing above a semi-axis", _set(ELLIPSOID, "spacing", "0.004"), [],
     "allowed: < min(geometry.semi_axes) = 0.003 m"),
    ("radius 1e300", _set(BASE, "radius", "1e300"), [],
     "gives more than 1e308 particles"),
    ("l2 mode on a disk",
     DISK.replace("spacing = 1e-3", 'spacing = 1e-3\nperturbation = { kind = "l2_mode", '
                  "amplitude = 1e-4 }"), [], "geometry.perturbation.kind: 'l2_mode' on a disk"),
    ("square mode on a sphere",
     BASE.replace("spacing = 1e-3", 'spacing = 1e-3\nperturbation = { kind = "square_mode", '
                  "amplitude = 1e-4 }"), [], "'square_mode' on a sphere"),
    ("gas in a disk", DISK + "[gas]\nenclosed = true\n", [],
     "gas.enclosed: true on a disk, which encloses no gas"),
    ("gas in a square", SQUARE + "[gas]\nenclosed = true\n", [], "true on a square"),
    ("gas in a catenoid", CATENOID + "[gas]\nenclosed = true\n", [], "true on a catenoid"),
    ("bubble air on a square", SQUARE + '[air]\nmodel = "bubble"\n', [],
     "air.model: 'bubble' needs the geometry's radius, and a square has none"),
    ("catenoid beyond critical", _set(CATENOID, "separation", "0.007"), [],
     "geometry.separation: 0.007 m; allowed: <= 0.00662743 m"),
    ("langmuir saturation", BASE + LANGMUIR + "[film]\nsurfactant_concentration = 7e-6\n", [],
     "film.surfactant_concentration: 7e-06 mol/m^2 is at or above the Langmuir saturation"),
    ("langmuir tension <= 0",
     BASE + LANGMUIR.replace("0.072", "0.001") + "[film]\nsurfactant_concentration = 5e-6\n",
     [], "gives a surface tension of -0.0"),
    ("linear tension <= 0", BASE + "[film]\nsurfactant_concentration = 2e-5\n", [],
     "film.surfactant_concentration: 2e-05 mol/m^2 gives a surface tension of -0.008748 N/m"),
    ("spot tension <= 0",
     BASE + "[film.surfactant_spot]\ncenter = [0.0, 0.0, 0.005]\nradius = 0.002\n"
     "concentration = 3e-5\n", [], "film.surfactant_spot.concentration: 3e-05 mol/m^2"),
    # particle counts estimated before anything is allocated
    ("billions of particles", _set(BASE, "spacing", "1e-7"), [],
     "gives about 3.14e+10 particles (about 58.5 TiB of memory); allowed: at most "
     "limits.particles = 2000000"),
    ("particles over a lowered limit", BASE, ["limits.particles=200"],
     "about 314 particles"),
    # runs that would take an absurd number of steps (a hang before)
    ("frame time 1e30", _set(BASE, "frame_time", "1e30"), [],
     "output.frame_time: 1 frame x 1e+30 s = 1e+30 s need at least 6.85e+33 time steps"),
    ("density 1e-30", BASE + "[fluid]\ndensity = 1e-30\n", [],
     "the flexural bound at fluid.density = 1e-30"),
    ("viscosity 1e6 (the exact dt)", _set(BASE, "frame_time", "0.1")
     + "[fluid]\nviscosity = 1e6\n", [], "its viscous bound"),
    ("steps over a lowered limit", _set(BASE, "frame_time", "1e-3"), ["limits.steps=10"],
     "need about 13.6 time steps (the stable dt of the film at t = 0 is 7.35e-05 s, its "
     "flexural bound); allowed: at most limits.steps = 10"),
    # settings that contradict each other
    ("moving wires on a sphere", BASE + WIRE.format(which="all"), [],
     "boundaries.wires.0: a sphere has no wire to move"),
    ("lower wire of a disk", DISK + WIRE.format(which="lower"), [],
     "boundaries.wires.0.which: 'lower' selects no wire particle"),
    ("overlapping wires", CATENOID + WIRE.format(which="all") + WIRE.format(which="upper"), [],
     "boundaries.wires.1.which: 'upper' overlaps boundaries.wires.0 ('all')"),
    ("zero rotation axis", DISK + '[[boundaries.wires]]\nmotion = { kind = "rotation", '
     "axis = [0.0, 0.0, 0.0], angular_velocity = 1.0 }\n", [],
     "boundaries.wires.0.motion.axis: [0.0, 0.0, 0.0]; allowed: a non-zero direction"),
    ("zero plane normal", BASE + '[[boundaries.obstacles]]\nkind = "plane"\n'
     "normal = [0.0, 0.0, 0.0]\n", [],
     "boundaries.obstacles.0.normal: [0.0, 0.0, 0.0]; allowed: a non-zero vector"),
    ("box lower > upper", BASE + '[[boundaries.obstacles]]\nkind = "box"\n'
     "lower = [1.0, 0.0, 0.0]\nupper = [0.0, 1.0, 1.0]\n", [],
     "boundaries.obstacles.0.upper: [0.0, 1.0, 1.0] is not above lower [1.0, 0.0, 0.0] in x"),
    ("flat box", BASE + '[[boundaries.obstacles]]\nkind = "box"\n'
     "lower = [0.0, 0.0, 1.0]\nupper = [1.0, 1.0, 1.0]\n", [], "is not above lower"),
    ("ruptures with topology off", BASE + "[topology]\nenabled = false\n[[events.ruptures]]\n"
     "time = 0.0\ncenter = [0.0, 0.0, 0.005]\nradius = 0.002\n", [],
     "events.ruptures: 1 given with topology.enabled = false"),
    ("budget below the count", BASE + "[topology]\nmax_particles = 10\n", [],
     "topology.max_particles: 10 is below the 314 particles of the film at t = 0"),
]


def _write(tmp_path, content):
    path = tmp_path / "scene.toml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


def _cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("content", "overrides", "fragment"),
                         [case[1:] for case in CASES], ids=[case[0] for case in CASES])
def test_refused_with_one_line_by_validate_and_run(tmp_path, capsys, content, overrides,
                                                   fragment):
    path = _write(tmp_path, content)
    sets = [arg for pair in overrides for arg in ("--set", pair)]
    code, out, err = _cli(["validate", str(path), *sets], capsys)
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err  # one problem each: one line
    assert lines[0].startswith(f"lamella: error: {path}: "), err
    assert fragment in lines[0], err
    assert "Traceback" not in err and "valid scene" not in out
    # 'lamella run' says exactly the same, before it writes any frame
    out_dir = tmp_path / "run"
    code, _, run_err = _cli(["run", str(path), "--out", str(out_dir), "--quiet", *sets], capsys)
    assert (code, run_err) == (2, err)
    assert not (out_dir / "frames").exists() or not any((out_dir / "frames").iterdir())


def test_every_problem_of_a_scene_is_one_line(tmp_path, capsys):
    text = (DISK + "[gas]\nenclosed = true\n" + WIRE.format(which="lower")
            + "[film]\nsurfactant_concentration = 2e-5\n")
    code, _, err = _cli(["validate", str(_write(tmp_path, text))], capsys)
    assert code == 2
    lines = err.removeprefix("lamella: error: ").splitlines()
    assert all(line.startswith(f"{tmp_path / 'scene.toml'}: ") for line in lines)
    keys = [line.split(": ")[1] for line in lines]
    assert keys == ["film.surfactant_concentration", "gas.enclosed",
                    "boundaries.wires.0.which"]


def test_the_limits_can_be_raised_and_are_not_part_of_the_scene(tmp_path, capsys):
    path = _write(tmp_path, _set(BASE, "frame_time", "1e-3"))
    code, out, _ = _cli(["validate", str(path), "--set", "limits.steps=20", "--set",
                         "limits.particles=400"], capsys)
    assert code == 0 and "valid scene 't' (sphere, 314 particles" in out
    assert "stable dt at t = 0 7.35e-05 s, the flexural bound" in out
    # the limits stay out of the scene's dump (its hash, run.json): a resume may raise them
    low = load_scene(path, {"limits.steps": 20})
    assert "limits" not in low.model_dump()
    assert low.model_dump_json() == load_scene(path).model_dump_json()


def test_overrides_keep_their_types(tmp_path):
    assert parse_override("output.frames=3") == ("output.frames", 3)
    assert parse_override("solver.courant=.5") == ("solver.courant", 0.5)  # not TOML, a number
    assert parse_override("output.vtk=false") == ("output.vtk", False)
    scene = load_scene(_write(tmp_path, BASE), dict(parse_override(p) for p in (
        "output.frames=3", "solver.courant=.5", "fluid.density=998", "output.vtk=true")))
    assert scene.output.frames == 3 and scene.solver.courant == 0.5
    assert scene.fluid.density == 998.0 and isinstance(scene.fluid.density, float)
    assert scene.output.vtk is True


def test_the_estimate_is_close_to_the_count_and_checked_before_sampling(tmp_path):
    for text in (BASE, DISK, SQUARE, CATENOID, ELLIPSOID):
        scene = load_scene(_write(tmp_path, _set(text, "spacing", "5e-4")))
        count = prepare_simulation(scene).state.count
        assert estimated_particles(scene) == pytest.approx(count, rel=0.1)
    # 3e10 particles: refused on loading, before anything is sampled
    with pytest.raises(SceneError, match=r"58\.5 TiB"):
        load_scene(_write(tmp_path, _set(BASE, "spacing", "1e-7")))


def _scalar(annotation):
    """(float, int or bool, whether it is a 3-vector of them) of a field's annotation, or
    None for tables, strings, choices and lists."""
    origin, args = get_origin(annotation), get_args(annotation)
    if annotation in (float, int, bool):
        return annotation, False
    if origin is Annotated:
        return _scalar(args[0])
    if origin in (Union, UnionType):
        return _scalar(next(a for a in args if a is not type(None)))
    if origin is tuple:
        found = _scalar(args[0])
        return (found[0], True) if found else None
    return None


def _tables(model, path=""):
    """Every table model reachable from ``model``, with its key path."""
    yield path, model
    for name, field in model.model_fields.items():
        annotation = field.annotation
        for candidate in (annotation, *get_args(annotation)):
            candidates = [candidate, *get_args(candidate)]
            sub = next((c for c in candidates
                        if isinstance(c, type) and issubclass(c, BaseModel)), None)
            if sub is not None:
                yield from _tables(sub, f"{path}{name}.")
                break


WRONG = {float: ["1", True], int: ["1", 1.0, True], bool: ["true", 1]}


def test_every_number_and_flag_of_every_table_is_strict():
    # the hand-written tables and the generated ones alike: no string, bool or float coerced
    tried = 0
    kinds = set()
    for path, table in _tables(scene_model()):
        for name, field in table.model_fields.items():
            found = _scalar(field.annotation)
            if found is None:
                continue
            kind, vector = found
            kinds.add((kind, vector))
            for bad in WRONG[kind]:
                value = [bad, 0, 0] if vector else bad
                with pytest.raises(ValidationError) as info:
                    table.model_validate({name: value})
                locs = {e["loc"][:2 if vector else 1]: e["type"] for e in info.value.errors()}
                where = (name, 0) if vector else (name,)
                assert locs.get(where) in {"float_type", "int_type", "bool_type"}, \
                    f"{path}{name} = {value!r}: {info.value}"
                tried += 1
    assert kinds == {(float, False), (int, False), (bool, False), (float, True)}
    assert tried > 150
