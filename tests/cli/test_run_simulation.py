"""``lamella.run`` with a Simulation built in Python: the same files as a scene run, on_frame
called after each written frame, resume from its checkpoints, and clear errors."""

import json

import numpy as np
import pytest

import lamella
from lamella.io.checkpoint import CheckpointError
from lamella.io.runrecord import read_run_record
from lamella.render.frames import render_run
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation

SCENE = {"geometry.spacing": 1.25e-3}  # a 1 cm bubble, a few hundred particles


def _sim():
    return build_simulation(load_scene("oscillating_bubble", SCENE))


def test_a_simulation_runs_into_a_folder_like_a_scene(tmp_path):
    seen = []
    output = lamella.Output(frames=3, frame_time=2e-4, checkpoint_every=2, usd=False)
    record = lamella.run(_sim(), tmp_path / "sim", output=output, name="my_bubble",
                         on_frame=lambda frame, sim: seen.append((frame, sim.time)))
    by_scene = lamella.run(load_scene("oscillating_bubble", {
        **SCENE, "output.frames": 3, "output.frame_time": 2e-4, "output.checkpoint_every": 2,
        "output.usd": False}), tmp_path / "scene")
    assert [f for f, _ in seen] == [1, 2, 3]
    np.testing.assert_allclose([t for _, t in seen], [2e-4, 4e-4, 6e-4], rtol=1e-12)
    assert record["status"] == "complete" and record["checkpoints"] == [0, 2, 3]
    on_disk = read_run_record(tmp_path / "sim" / "run.json")
    assert on_disk["scene"] == {"scene": {"name": "my_bubble"},
                                "output": output.model_dump(mode="json")}
    # the same physics as the scene run: identical frames
    for k in range(4):
        a = (tmp_path / "sim" / "frames" / f"frame_{k:05d}.vtp").read_bytes()
        b = (tmp_path / "scene" / "frames" / f"frame_{k:05d}.vtp").read_bytes()
        assert a == b, k
    assert by_scene["frames"][-1]["time"] == record["frames"][-1]["time"]
    assert len(render_run(tmp_path / "sim", "3", size=(64, 36))) == 1  # its folder renders
    assert json.loads((tmp_path / "sim" / "run.json").read_text())["status"] == "complete"


def test_a_simulation_run_resumes_from_its_checkpoint(tmp_path):
    output = lamella.Output(frames=4, frame_time=2e-4, checkpoint_every=2, usd=False, mesh=False)
    whole = tmp_path / "whole"
    lamella.run(_sim(), whole, output=output)
    part = tmp_path / "part"
    lamella.run(_sim(), part, frames=2, output=output)
    lamella.run(_sim(), part, output=output, resume=True)
    for k in range(5):
        name = f"frames/frame_{k:05d}.vtp"
        assert (whole / name).read_bytes() == (part / name).read_bytes(), k
    other = lamella.Output(frames=4, frame_time=1e-4, checkpoint_every=2, usd=False, mesh=False)
    with pytest.raises(CheckpointError):
        lamella.run(_sim(), part, output=other, resume=True)


def test_bad_arguments_are_refused(tmp_path):
    with pytest.raises(ValueError, match="output, name: given with a Scene"):
        lamella.run(load_scene("oscillating_bubble", SCENE), tmp_path / "a",
                    output=lamella.Output(frames=1))
    with pytest.raises(ValueError, match="output: dict"):
        lamella.run(_sim(), tmp_path / "b", output={"frames": 1})
    with pytest.raises(ValueError, match="scene: str; allowed"):
        lamella.run("oscillating_bubble", tmp_path / "c")
    assert not (tmp_path / "a").exists() and not (tmp_path / "c").exists()


def test_previews_of_a_simulation_and_a_run_folder_for_jupyter(tmp_path):
    sim = _sim()
    png = sim._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    image = lamella.preview(sim, size=(96, 54))
    assert image.size == (96, 54)
    pixels = np.asarray(image, dtype=float)
    assert pixels.std() > 1.0  # a film on the studio, not a blank image
    lamella.run(sim, tmp_path / "run", output=lamella.Output(frames=1, frame_time=1e-4,
                                                               usd=False, mesh=False))
    last = np.asarray(lamella.preview(tmp_path / "run", size=(96, 54)), dtype=float)
    first = np.asarray(lamella.preview(tmp_path / "run", frame=0, size=(96, 54)), dtype=float)
    assert last.shape == first.shape == (54, 96, 3)
    # the run's last frame is the simulation's state now
    np.testing.assert_allclose(last, np.asarray(lamella.preview(sim, size=(96, 54)), float),
                               atol=2.0)
