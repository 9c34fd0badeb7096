"""Folders and paths (issue 11, class 11): the default run folder needs a plain scene name, and
``--overwrite`` replaces only a lamella run, deleting only the files lamella wrote."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lamella.cli import main
from lamella.io.runrecord import lamella_files

TINY = {"geometry.spacing": 2e-3, "output.frames": 3, "output.frame_time": 2e-4}
SETS = [a for key, value in TINY.items() for a in ("--set", f"{key}={value}")]


def run(*args: str) -> int:
    return main(["run", "oscillating_bubble", "--quiet", *SETS, "--frames", "1", *args])


def one_line(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


@pytest.mark.parametrize("name", ["../x", "../../escape", "ABSOLUTE", "a/b", "..", ".",
                                  ".hidden", "a\\b", "", "x" * 101, "tab\tname", "ünï"])
def test_a_scene_name_that_is_not_plain_cannot_make_the_default_folder(tmp_path, monkeypatch,
                                                                       capsys, name):
    work = tmp_path / "one" / "work"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    if name == "ABSOLUTE":  # an absolute path (inside tmp_path, should a run write there)
        name = str(tmp_path / "abs" / "path")
    assert run("--set", f"scene.name={json.dumps(name)}") == 2
    one_line(capsys, "scene.name", "--out")
    # nothing written, inside or outside runs/
    assert sorted(tmp_path.rglob("*")) == [tmp_path / "one", work]


def test_a_plain_scene_name_makes_runs_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run("--set", 'scene.name="bubble-2.v1_a"') == 0
    assert (tmp_path / "runs" / "bubble-2.v1_a" / "run.json").is_file()
    out = tmp_path / "anywhere" / "../x"  # --out is the user's own choice: not checked
    assert run("--set", 'scene.name="../x"', "--out", str(out)) == 0


def _user_files(folder: Path) -> list[Path]:
    files = [folder / "notes.txt", folder / "frames" / "mine.csv",
             folder / "checkpoints" / "keep.npz", folder / "data" / "table.csv",
             folder / "frames" / "frame_1.vtp"]  # not lamella's name pattern (5 digits)
    for path in files:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("user data")
    return files


def test_overwrite_refuses_a_folder_that_is_not_a_lamella_run(tmp_path, capsys):
    folder = tmp_path / "mine"
    files = _user_files(folder)
    (folder / "frames" / "frame_00000.vtp").write_text("someone else's")
    assert run("--out", str(folder), "--overwrite") == 2
    one_line(capsys, "not a lamella run folder", "--overwrite")
    assert all(path.read_text() == "user data" for path in files)
    assert (folder / "frames" / "frame_00000.vtp").read_text() == "someone else's"
    (folder / "run.json").write_text(json.dumps({"status": "complete"}))  # not lamella's
    assert run("--out", str(folder), "--overwrite") == 2
    one_line(capsys, "not a lamella run record")
    assert all(path.read_text() == "user data" for path in files)


def test_overwrite_deletes_only_the_files_lamella_wrote(tmp_path):
    folder = tmp_path / "run"
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--frames", "3", "--out",
                 str(folder)]) == 0
    ours, others = lamella_files(folder)
    assert others == []
    names = {p.relative_to(folder).as_posix() for p in ours}
    assert {"run.json", "film.pvd", "droplets.pvd", "surface.pvd", "film.usdc",
            "frames/frame_00003.vtp", "frames/droplets_00003.vtp", "frames/surface_00003.vtp",
            "frames/surface_00003.ply", "frames/film_00003.usdc", "frames/film_manifest.usda",
            "checkpoints/checkpoint_00003.npz"} <= names
    files = _user_files(folder)
    stale = folder / "frames" / ".frame_00009.vtp.tmp-123-abcd"
    stale.write_text("a killed run's temporary")
    assert run("--out", str(folder), "--overwrite") == 0
    assert all(path.read_text() == "user data" for path in files)
    assert not stale.exists()
    assert not (folder / "frames" / "frame_00003.vtp").exists()  # the old run's later frames
    assert not (folder / "frames" / "film_00003.usdc").exists()
    assert not (folder / "checkpoints" / "checkpoint_00003.npz").exists()
    assert json.loads((folder / "run.json").read_text())["status"] == "complete"


def test_overwrite_of_lamella_files_without_a_readable_run_json(tmp_path):
    # a run killed before its first run.json, or whose run.json was damaged: only lamella's
    # files, so --overwrite may replace them
    folder = tmp_path / "run"
    assert run("--out", str(folder)) == 0
    (folder / "run.json").write_text('{"trunc')
    assert run("--out", str(folder), "--overwrite") == 0
    (folder / "run.json").unlink()
    assert run("--out", str(folder), "--overwrite") == 0
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run("--out", str(empty), "--overwrite") == 0
    assert run("--out", str(tmp_path / "new"), "--overwrite") == 0
