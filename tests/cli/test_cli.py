"""The command line: `lamella accuracy` prints the operator report; the module form works too."""

import subprocess
import sys

import pytest

from lamella.cli import main


def test_accuracy_report(capsys):
    assert main(["accuracy"]) == 0
    out = capsys.readouterr().out
    for quantity in ("mean curvature 2/R", "Laplacian of Y_2^0", "gradient of a linear field",
                     "thickness h0", "divergence of a linear field"):
        assert quantity in out
    for surface in ("sphere R/dx=20", "sphere R/dx=80", "disk (interior)", "disk (rim)"):
        assert surface in out


def test_python_dash_m_and_version():
    done = subprocess.run([sys.executable, "-m", "lamella", "--version"], capture_output=True,
                          text=True, check=True)
    assert done.stdout.startswith("lamella ")


def test_unknown_command_exits_with_usage(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fly"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_demo_rings_a_bubble(capsys, tmp_path):
    from lamella.demo import run

    assert run(tmp_path / "demo", periods=1.2, spacing=0.01 / 8) == 0
    out = capsys.readouterr().out
    assert "measured omega" in out and "theory" in out
    measured = float(out.split("measured omega ")[1].split()[0])
    theory = float(out.split("theory ")[1].split()[0])
    assert abs(measured / theory - 1) < 0.1  # a coarse, short run: the right tone
    assert (tmp_path / "demo" / "film.pvd").is_file() and "film.usdc" in out
    assert (tmp_path / "demo" / "oscillating_bubble.mp4").stat().st_size > 0


def test_view_screenshot_from_the_command_line(tmp_path, capsys):
    from PIL import Image

    from lamella.runner import run
    from lamella.scene import load_scene

    run(load_scene("oscillating_bubble", {"output.frame_time": 5e-4,
                                          "geometry.spacing": 1.25e-3}), tmp_path / "run", 1)
    shot = tmp_path / "shot.png"
    assert main(["view", str(tmp_path / "run"), "--screenshot", str(shot), "--frame", "1",
                 "--size", "320x240"]) == 0
    assert Image.open(shot).size == (320, 240)
    assert main(["view", str(tmp_path / "run"), "--screenshot", str(shot), "--frame", "7"]) == 2
    assert "frame" in capsys.readouterr().err


def test_render_with_cycles_from_the_command_line(tmp_path):
    from PIL import Image

    from lamella.render.blender import find_blender
    from lamella.runner import run
    from lamella.scene import load_scene

    if find_blender() is None:
        pytest.skip("no Blender: run make blender-env")
    run(load_scene("oscillating_bubble", {"output.frame_time": 5e-4,
                                          "geometry.spacing": 2e-3}), tmp_path / "run", 1)
    assert main(["render", str(tmp_path / "run"), "--engine", "cycles", "--frames", "1",
                 "--size", "64x48", "--samples", "4"]) == 0
    image = tmp_path / "run" / "render_cycles" / "frame_00001.png"
    assert Image.open(image).size == (64, 48)
    assert (tmp_path / "run" / "render_cycles" / "scene.blend").stat().st_size > 0


def test_scenes_as_json_and_export(tmp_path, capsys, monkeypatch):
    import json

    from lamella.scene import preset_names
    from lamella.scene.load import preset_path

    assert main(["scenes", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == preset_names()
    assert all(r["description"] and r["status"] for r in rows)
    monkeypatch.chdir(tmp_path)
    assert main(["scenes", "--export", "marangoni", "my_scene.toml"]) == 0
    assert (tmp_path / "my_scene.toml").read_text() == preset_path("marangoni").read_text()
    assert main(["validate", "my_scene.toml"]) == 0
    capsys.readouterr()
    assert main(["scenes", "--export", "marangoni", "my_scene.toml"]) == 2  # never overwrites
    assert "exists" in capsys.readouterr().err
    assert main(["scenes", "--export", "marangon", "other.toml"]) == 2
    assert "did you mean 'marangoni'" in capsys.readouterr().err
    assert not (tmp_path / "other.toml").exists()
    assert main(["scenes", "--export", "marangoni", "missing/x.toml"]) == 2


def test_quiet_prints_nothing_but_errors(capsys, tmp_path):
    assert main(["validate", "bubble_burst", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == ""
    assert main(["validate", "bubble_burst"]) == 0
    assert "valid scene" in capsys.readouterr().out
    assert main(["validate", "no_such_preset", "--quiet"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "neither a scene file nor a preset" in err
    run_dir = tmp_path / "run"
    assert main(["run", "bubble_burst", "--frames", "1", "--out", str(run_dir), "--quiet",
                 "--set", "output.usd=false"]) == 0
    assert main(["render", str(run_dir), "--size", "32x32", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "images in" in out
    assert main(["render", str(run_dir), "--size", "32x32"]) == 0
    assert "lamella render: 2/2 images" in capsys.readouterr().err


def test_the_command_lines_qualities_are_the_loaders():
    from lamella.cli import QUALITIES
    from lamella.scene.load import QUALITIES as LOADER

    assert QUALITIES == LOADER
