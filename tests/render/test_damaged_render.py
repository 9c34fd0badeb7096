"""`lamella render` on damaged or hostile run folders (issue 11, classes 10 and 11): a truncated
frame, a NaN camera, a damaged run.json, film.pvd entries or links that lead outside the run
folder, and a Cycles route that never runs a program found in the working or run folder."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from lamella.cli import main
from lamella.render import blender
from lamella.render.frames import RenderError, render_run
from lamella.render.viewer import screenshot_run
from lamella.runner import run
from lamella.scene import load_scene

TINY = {"geometry.spacing": 2e-3, "output.frames": 3, "output.frame_time": 2e-4}


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("render") / "run"
    run(load_scene("oscillating_bubble", TINY), folder, 2)
    return folder


@pytest.fixture
def copy(run_folder, tmp_path) -> Path:
    target = tmp_path / "run"
    shutil.copytree(run_folder, target, ignore=shutil.ignore_patterns("*.usdc", "*.usda"))
    return target


def render(*args: str) -> int:
    return main(["render", *args, "--size", "32x24"])


def one_line(capsys, *needles: str) -> None:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, (needle, err)


def test_the_copy_renders(copy):
    assert render(str(copy)) == 0


@pytest.mark.parametrize("damage", ["truncate", "empty", "binary"])
def test_a_damaged_frame_file_is_one_line(copy, capsys, damage):
    frame = copy / "frames" / "frame_00001.vtp"
    data = frame.read_bytes()
    frame.write_bytes({"truncate": data[: len(data) // 2], "empty": b"",
                       "binary": bytes(range(256)) * 8}[damage])
    assert render(str(copy)) == 2
    one_line(capsys, "frame_00001.vtp")
    assert main(["view", str(copy), "--frame", "1", "--screenshot", str(copy / "s.png")]) == 2
    one_line(capsys, "frame_00001.vtp")


@pytest.mark.parametrize("camera", ["nan,0,0", "0,inf,0", "1e400,0,0"])
def test_a_camera_that_is_not_finite_is_one_line(copy, capsys, camera):
    assert render(str(copy), "--camera", camera) == 2
    one_line(capsys, "--camera", "finite")


@pytest.mark.parametrize("position", [[float("nan"), 0.0, 0.1], [0.0, 0.1], "far", [0, 0, 0]])
def test_a_bad_scene_camera_in_run_json_is_one_line(copy, capsys, position):
    record = json.loads((copy / "run.json").read_text())
    record["scene"]["render"]["camera_position"] = position
    record["scene"]["render"]["camera_target"] = [0.0, 0.0, 0.0]
    (copy / "run.json").write_text(json.dumps(record))  # NaN is written as NaN
    assert render(str(copy)) == 2
    one_line(capsys, "run.json")
    with pytest.raises(RenderError, match=r"run\.json"):
        screenshot_run(copy, 0, copy / "shot.png", size=(32, 24))


def test_a_damaged_run_json_is_one_line_and_an_explicit_camera_still_renders(copy, capsys):
    text = (copy / "run.json").read_text()
    (copy / "run.json").write_text(text[:100])
    assert render(str(copy)) == 2
    one_line(capsys, "run.json", "--camera")
    assert render(str(copy), "--camera", "0.05,0.05,0.05") == 0


def _pvd(copy: Path, name: str) -> None:
    pvd = (copy / "film.pvd").read_text().replace("frames/frame_00001.vtp", name)
    (copy / "film.pvd").write_text(pvd)


@pytest.mark.parametrize("where", ["parent", "absolute"])
def test_film_pvd_entries_outside_the_run_folder_are_refused(copy, tmp_path, capsys, where):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    shutil.copy(copy / "frames" / "frame_00001.vtp", outside / "secret.vtp")
    _pvd(copy, "../elsewhere/secret.vtp" if where == "parent" else str(outside / "secret.vtp"))
    assert render(str(copy)) == 2
    one_line(capsys, "outside the run folder")
    assert not (copy / "render").exists()
    with pytest.raises(RenderError, match="outside the run folder"):
        screenshot_run(copy, 0, copy / "shot.png", size=(32, 24))


def test_links_out_of_the_run_folder_are_refused(copy, tmp_path, capsys):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    frame = copy / "frames" / "frame_00001.vtp"
    shutil.move(frame, outside / "frame.vtp")
    frame.symlink_to(outside / "frame.vtp")
    assert render(str(copy)) == 2
    one_line(capsys, "outside the run folder")
    (copy / "film.pvd").unlink()  # the frames/ listing is checked too
    assert render(str(copy)) == 2
    one_line(capsys, "outside the run folder")
    frame.unlink()
    shutil.move(outside / "frame.vtp", frame)
    drops = copy / "frames" / "droplets_00001.vtp"
    shutil.move(drops, outside / "drops.vtp")
    drops.symlink_to(outside / "drops.vtp")
    with pytest.raises(RenderError, match="outside the run folder"):
        render_run(copy, size=(32, 24))


def _planted_python(folder: Path) -> Path:
    """A fake ``.venv-blender/bin/python`` (and a ``blender``) that leave a mark if run."""
    marker = folder / "RAN"
    script = f"#!/bin/sh\ntouch {marker}\nexit 1\n"
    python = blender.venv_python(folder)
    python.parent.mkdir(parents=True)
    python.write_text(script)
    python.chmod(0o755)
    tool = folder / "blender"
    tool.write_text(script)
    tool.chmod(0o755)
    return marker


@pytest.mark.skipif(os.name == "nt", reason="shell scripts as the planted programs")
def test_cycles_never_runs_a_program_from_the_working_or_run_folder(copy, tmp_path,
                                                                    monkeypatch, capsys):
    package = tmp_path / "installed"  # lamella installed without a .venv-blender beside it
    (package / "src" / "lamella" / "render").mkdir(parents=True)
    monkeypatch.setattr(blender, "__file__",
                        str(package / "src" / "lamella" / "render" / "blender.py"))
    monkeypatch.delenv(blender.ENV_VAR, raising=False)
    here = tmp_path / "downloaded"
    here.mkdir()
    marks = [_planted_python(here), _planted_python(copy)]
    monkeypatch.chdir(here)
    # PATH with the current folder in three spellings and the run folder's own bin
    monkeypatch.setenv("PATH", os.pathsep.join(["", ".", str(here), str(copy), "/nonexistent"]))
    assert blender.find_blender(copy) is None
    monkeypatch.setenv("PATH", os.pathsep.join(["", ".", str(here)]))
    assert blender.find_blender() is None  # no run folder given: the working folder still not
    monkeypatch.setenv("PATH", os.pathsep.join(["", ".", str(here), str(copy)]))
    assert main(["render", str(copy), "--engine", "cycles", "--size", "32x24"]) == 2
    one_line(capsys, "no Blender found")
    assert not any(mark.exists() for mark in marks)
    # what is allowed: the .venv-blender beside the installed package, the variable, PATH
    shutil.copytree(here / ".venv-blender", package / ".venv-blender")
    assert blender.find_blender(copy) == [str(blender.venv_python(package))]
    monkeypatch.setenv(blender.ENV_VAR, str(here / "blender"))
    assert blender.find_blender(copy) == [str(here / "blender")]  # named explicitly
    monkeypatch.delenv(blender.ENV_VAR)
    shutil.rmtree(package / ".venv-blender")
    tools = tmp_path / "tools"
    tools.mkdir()
    shutil.copy(here / "blender", tools / "blender")
    monkeypatch.setenv("PATH", os.pathsep.join([".", str(tools)]))
    assert blender.find_blender(copy)[0] == str(tools / "blender")
    (copy / "bin").mkdir()
    (copy / "bin" / "blender").symlink_to(tools / "blender")
    monkeypatch.setenv("PATH", str(copy / "bin"))  # a folder inside the run folder
    assert blender.find_blender(copy) is None
