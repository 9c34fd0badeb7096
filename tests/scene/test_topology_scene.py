"""The [topology] table and [[events.ruptures]]: they mirror TopologyParameters and Rupture, reach
the Simulation, and every bad value is a SceneError that names the file and the key (also from
``lamella validate`` and ``lamella run``, without a traceback)."""

from dataclasses import fields

import pytest

from lamella.cli import main
from lamella.scene import SceneError, load_scene
from lamella.scene.builders import build_simulation
from lamella.scene.schema import Scene, Topology
from lamella.topology.params import Rupture, TopologyParameters

# a 1 cm disk at z = 0 (1 mm spacing), 10 frames of 1 ms: the scene ends at 0.01 s
BASE = """
schema_version = 1
[scene]
name = "t"
[geometry]
kind = "disk"
radius = 0.01
spacing = 1e-3
[output]
frames = 10
frame_time = 1e-3
"""

TOPOLOGY = """
[topology]
critical_thickness = 2e-8
air_density = 1.1
shock_viscosity = 0.5
min_neighbors = 4
merge_factor = 0.3
resample_every = 2
max_particles = 5000
"""

RUPTURES = """
[[events.ruptures]]
time = 2e-3
center = [0.0, 0.0, 0.0]
radius = 2e-3

[[events.ruptures]]
time = 5e-3
center = [0.005, 0.0, 0.0]
radius = 1.5e-3
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_topology_table_mirrors_the_dataclass():
    names = [f.name for f in fields(TopologyParameters)]
    assert list(Topology.model_fields) == names
    defaults = TopologyParameters()
    for name in names:
        assert Topology.model_fields[name].default == getattr(defaults, name), name
    assert not Topology.model_fields["max_particles"].is_required()


def test_topology_and_ruptures_reach_the_simulation(tmp_path):
    scene = load_scene(write(tmp_path, BASE + TOPOLOGY + RUPTURES))
    sim = build_simulation(scene)
    assert sim.topology == TopologyParameters(
        critical_thickness=2e-8, air_density=1.1, shock_viscosity=0.5, min_neighbors=4,
        merge_factor=0.3, resample_every=2, max_particles=5000)
    assert sim.ruptures == (Rupture(2e-3, (0.0, 0.0, 0.0), 2e-3),
                            Rupture(5e-3, (0.005, 0.0, 0.0), 1.5e-3))


def test_defaults_without_the_tables(tmp_path):
    sim = build_simulation(load_scene(write(tmp_path, BASE)))
    assert sim.topology == TopologyParameters() and sim.ruptures == ()


def test_topology_can_be_set_from_the_command_line(tmp_path):
    scene = load_scene(write(tmp_path, BASE), {"topology.enabled": False,
                                               "topology.critical_thickness": 3e-8})
    assert scene.topology.enabled is False and scene.topology.critical_thickness == 3e-8


def rupture(time="1e-3", center="[0.0, 0.0, 0.0]", radius="2e-3"):
    return f"\n[[events.ruptures]]\ntime = {time}\ncenter = {center}\nradius = {radius}\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (BASE + "[topology]\ncritical_thickness = 0.0\n",
         r"topology\.critical_thickness: .*greater than 0"),
        (BASE + "[topology]\ncritical_thickness = -1e-8\n",
         r"topology\.critical_thickness: .*greater than 0"),
        (BASE + "[film]\nthickness = 5e-7\n[topology]\ncritical_thickness = 5e-7\n",
         r"topology\.critical_thickness: 5e-07 m is not below the film's thickness 5e-07 m "
         r"\(film\.thickness\)"),
        (BASE + "[film]\nthickness = 5e-7\n[topology]\ncritical_thickness = 1e-6\n",
         r"topology\.critical_thickness: 1e-06 m is not below the film's thickness 5e-07 m"),
        (BASE + "[film]\nthickness = 5e-7\nupper_thickness = 2e-8\n"
                "[topology]\ncritical_thickness = 3e-8\n",
         r"topology\.critical_thickness: 3e-08 m .*thickness 2e-08 m \(film\.upper_thickness\)"),
        (BASE + "[topology]\nmerge_factor = 1.0\n", r"topology\.merge_factor: .*less than 1"),
        (BASE + "[topology]\nsplit_factor = 1.0\n", r"topology\.split_factor: .*greater than 1"),
        (BASE + "[topology]\nmin_neighbors = 0\n",
         r"topology\.min_neighbors: .*greater than or equal to 1"),
        (BASE + "[topology]\nmax_particles = 0\n",
         r"topology\.max_particles: .*greater than or equal to 1"),
        (BASE + "[topology]\ncritical_thicknes = 1e-8\n",
         r"topology\.critical_thicknes: unknown key; did you mean 'critical_thickness'\?"),
        (BASE + rupture(time="-1e-3"),
         r"events\.ruptures\.0\.time: .*greater than or equal to 0"),
        (BASE + rupture(radius="0.0"), r"events\.ruptures\.0\.radius: .*greater than 0"),
        (BASE + rupture() + rupture(center="[0.0, 0.0, 0.05]"),
         r"events\.ruptures\.1\.center: \[0\.0, 0\.0, 0\.05\] m is outside the film: the "
         r"nearest free film particle is 0\.05 m away, more than the radius 0\.002 m"),
        (BASE + rupture(center="[0.03, 0.0, 0.0]"),
         r"events\.ruptures\.0\.center: .*outside the film: .* 0\.02\d* m away"),
        (BASE + rupture(time="0.02"),
         r"events\.ruptures\.0\.time: 0\.02 s never happens: the scene ends at 0\.01 s"),
        (BASE + rupture().replace("radius", "raduis"),
         r"events\.ruptures\.0\.raduis: unknown key; did you mean 'radius'\?"),
        (BASE + "[events]\nrupture = []\n",
         r"events\.rupture: unknown key; did you mean 'ruptures'\?"),
    ],
    ids=["zero critical thickness", "negative critical thickness",
         "critical = film thickness", "critical > film thickness", "critical > upper thickness",
         "merge factor 1", "split factor 1", "zero neighbours", "zero budget",
         "unknown topology key", "negative rupture time", "zero rupture radius",
         "rupture above the film", "rupture beside the film", "rupture after the end",
         "unknown rupture key", "unknown events key"],
)
def test_bad_topology_and_ruptures(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(SceneError, match=message) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_rupture_at_the_end_and_inside_its_radius_is_fine(tmp_path):
    # at the scene's last instant, 1.9 mm beyond the outermost free particle (r = 9 mm; the
    # wire is at 10 mm): within its 2 mm radius; 2.1 mm beyond is outside it
    scene = load_scene(write(tmp_path, BASE + rupture(time="0.01", center="[0.0109, 0, 0]")))
    assert build_simulation(scene).ruptures[0].time == 0.01
    with pytest.raises(SceneError, match=r"outside the film: .* 0\.002\d* m away, more than "
                                         r"the radius 0\.002 m"):
        load_scene(write(tmp_path, BASE + rupture(center="[0.0111, 0, 0]")))


def test_every_problem_is_listed(tmp_path):
    text = (BASE + "[film]\nthickness = 5e-7\n[topology]\ncritical_thickness = 1e-6\n"
            + rupture(time="0.5", center="[1.0, 0.0, 0.0]"))
    with pytest.raises(SceneError) as info:
        load_scene(write(tmp_path, text))
    lines = str(info.value).splitlines()
    assert len(lines) == 3
    assert [line.split(": ")[1] for line in lines] == [
        "topology.critical_thickness", "events.ruptures.0.time", "events.ruptures.0.center"]


def test_build_simulation_checks_an_unloaded_scene(tmp_path):
    raw = {"schema_version": 1, "scene": {"name": "t"},
           "geometry": {"kind": "disk", "radius": 0.01, "spacing": 1e-3},
           "events": {"ruptures": [{"time": 0.0, "center": [0.0, 0.0, 1.0], "radius": 1e-3}]}}
    with pytest.raises(SceneError, match=r"events\.ruptures\.0\.center: .*outside the film"):
        build_simulation(Scene.model_validate(raw))


def test_cli_reports_without_a_traceback(tmp_path, capsys):
    good = write(tmp_path, BASE + TOPOLOGY + RUPTURES, "good.toml")
    assert main(["validate", str(good)]) == 0
    assert "valid scene" in capsys.readouterr().out
    far = write(tmp_path, BASE + rupture(center="[0.0, 0.0, 0.05]"), "far.toml")
    assert main(["validate", str(far)]) == 2
    err = capsys.readouterr().err
    assert f"{far}: events.ruptures.0.center:" in err and "outside the film" in err
    assert "Traceback" not in err
    assert main(["validate", str(good), "--set", "topology.critical_thickness=0"]) == 2
    err = capsys.readouterr().err
    assert f"{good}: topology.critical_thickness:" in err and "Traceback" not in err
    assert main(["run", str(good), "--set", "topology.critical_thickness=1e-3", "--frames", "1",
                 "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "topology.critical_thickness: 0.001 m is not below" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()  # refused before the run folder is made
