"""Every preset runs headless for a few frames and writes its run folder."""

import json

import numpy as np
import pytest

from lamella.io.vtk import read_vtp
from lamella.runner import run
from lamella.scene import load_scene, preset_names


@pytest.mark.parametrize("name", preset_names())
def test_preset_runs_a_few_frames(tmp_path, name):
    scene = load_scene(name, {"output.frame_time": 2e-4, "solver.relax_time": 0.0})
    record = run(scene, tmp_path / name, 2)
    assert record["status"] == "complete"
    frames = json.loads((tmp_path / name / "run.json").read_text())["frames"]
    assert [f["frame"] for f in frames] == [0, 1, 2]
    assert frames[-1]["time"] == pytest.approx(4e-4)
    positions, point_data, _ = read_vtp(tmp_path / name / "frames" / "frame_00002.vtp")
    assert np.all(np.isfinite(positions)) and positions.shape[0] == frames[-1]["particle_count"]
    assert np.all(point_data["thickness"] > 0)
    assert (tmp_path / name / "film.usdc").stat().st_size > 0
