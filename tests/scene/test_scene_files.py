"""Scene files: presets load, overrides apply, and every bad input is a SceneError that names the
file, the key path, the value and what is allowed."""

import json

import pytest

from lamella.scene import SceneError, load_scene, preset_names, preset_path
from lamella.scene.load import parse_override
from lamella.scene.schema import Scene

GOOD = """
schema_version = 1
[scene]
name = "t"
[geometry]
kind = "sphere"
radius = 0.01
spacing = 1e-3
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_preset_is_valid_and_documented():
    names = preset_names()
    for needed in ("oscillating_bubble", "irregular_bubble", "marangoni",
                   "rayleigh_taylor_circular", "rayleigh_taylor_square", "catenoid",
                   "wet_film_dripping", "half_bubble", "bubble_burst"):
        assert needed in names
    for name in names:
        scene = load_scene(name)
        assert scene.scene.name == name
        header = preset_path(name).read_text().split("schema_version")[0]
        # the header says what the scene shows, its particle count and the time per frame
        assert header.startswith(f"# {name}"), name
        assert "particles" in header and "per frame" in header, name


def test_defaults_and_overrides(tmp_path):
    scene = load_scene(write(tmp_path, GOOD), {"solver.courant": 0.5, "film.thickness": 1e-6})
    assert scene.solver.courant == 0.5 and scene.film.thickness == 1e-6
    assert scene.fluid.density == 1000.0  # a default, defined once in the schema
    assert parse_override("geometry.radius=0.02") == ("geometry.radius", 0.02)
    assert parse_override('geometry.kind="disk"') == ("geometry.kind", "disk")
    assert parse_override("forces.gravity=[0, 0, -9.81]") == ("forces.gravity", [0, 0, -9.81])
    assert parse_override("scene.name=plain") == ("scene.name", "plain")
    with pytest.raises(SceneError, match=r"key\.path=value"):
        parse_override("nokey")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (GOOD.replace("radius = 0.01", "radius = 0.01 0.02"), r"not valid TOML: .*line 7"),
        (GOOD.replace("radius = 0.01", 'radius = "big"'), r"geometry\.radius: .*'big'"),
        (GOOD.replace('name = "t"\n', ""), r"scene\.name: required key is missing"),
        (GOOD.replace("schema_version = 1\n", ""), r"schema_version: required key is missing"),
        (GOOD + "[solver]\ncourrant = 0.5\n",
         r"solver\.courrant: unknown key; did you mean 'courant'\?"),
        (GOOD + "[fluid]\ndensity = -1000.0\n", r"fluid\.density: .*greater than 0.*-1000"),
        (GOOD + "[film]\nthickness = 0.0\n", r"film\.thickness: .*greater than 0"),
        (GOOD.replace("radius = 0.01\n", ""), r"geometry: a sphere needs radius"),
        (GOOD + "[output]\nframes = 0\n", r"output\.frames: .*greater than or equal to 1"),
        (GOOD.replace('kind = "sphere"', 'kind = "torus"'), r"geometry\.kind: .*'torus'"),
        (GOOD + "[gas]\nenclosed = \"maybe\"\n", r"gas\.enclosed: .*'maybe'"),
    ],
    ids=["malformed TOML", "wrong type", "missing key", "missing version", "unknown key",
         "negative density", "zero thickness", "missing size", "zero frames", "bad enum",
         "bad bool"],
)
def test_bad_scene_files(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(SceneError, match=message) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_unknown_preset_lists_the_presets():
    with pytest.raises(SceneError, match=r"'oscilating_bubble'.*did you mean "
                                         r"'oscillating_bubble'.*presets: .*catenoid"):
        load_scene("oscilating_bubble")


def test_unreadable_file(tmp_path):
    with pytest.raises(SceneError, match="cannot be read"):
        load_scene(tmp_path / "missing.toml")


def test_schema_has_units_in_descriptions():
    schema = json.dumps(Scene.model_json_schema())
    for unit in ("m/s^2", "kg/m^3", "Pa s", "mol/m^2", "N/m", " m."):
        assert unit in schema


def test_scene_format_doc_is_generated_from_the_schema():
    from lamella.scene import docs

    assert docs.main(["--check"]) == 0, "run: python -m lamella.scene.docs"
