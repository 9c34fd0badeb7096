"""The run folder's writers (``lamella.io.recorder``): a writer registered from here is opened,
called every frame and closed by a run; the mesh is computed once per frame for all the mesh
writers; the writers the ``[output]`` flags enable; resumed ``.pvd`` lists."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

import lamella.runner as runner
from lamella import sample
from lamella.io import recorder
from lamella.io.recorder import WRITERS, FrameView, Recorder, RunInfo, Writer
from lamella.io.vtk import read_pvd, read_vtp
from lamella.scene import load_scene
from lamella.scene.schema import Output

FAST = {"output.frame_time": 5e-4, "geometry.spacing": 1.25e-3}  # 800 particles


class CsvWriter(Writer):
    """A test format: ``frames/positions_NNNNN.csv``, the particle positions in m."""

    events: ClassVar[list[str]] = []

    def open(self, out_dir: Path, resume: bool, run: RunInfo) -> None:
        super().open(out_dir, resume, run)
        self.events.append(f"open resume={resume} frames={[f for f, _ in run.frames]}")

    def write_frame(self, frame: int, view: FrameView) -> None:
        # the built-in writers ran first: this frame's particle file exists already
        assert (self.out_dir / f"frames/frame_{frame:05d}.vtp").exists()
        np.savetxt(self.out_dir / f"frames/positions_{frame:05d}.csv", view.positions,
                   delimiter=",", fmt="%.17g")
        self.events.append(f"frame {frame}")

    def close(self) -> None:
        self.events.append("close")


def test_a_registered_writer_writes_every_frame_of_a_run(tmp_path):
    CsvWriter.events = []
    WRITERS["csv"] = CsvWriter  # the registration line
    try:
        out = tmp_path / "run"
        runner.run(load_scene("oscillating_bubble", FAST), out, 2)
        runner.run(load_scene("oscillating_bubble", FAST), out, 3, resume=True)
    finally:
        del WRITERS["csv"]
    assert "csv" not in WRITERS
    assert CsvWriter.events == ["open resume=False frames=[]", "frame 0", "frame 1", "frame 2",
                                "close", "open resume=True frames=[0, 1, 2]", "frame 3",
                                "close"]
    for frame in range(4):
        points, _, _ = read_vtp(out / f"frames/frame_{frame:05d}.vtp")
        csv = np.loadtxt(out / f"frames/positions_{frame:05d}.csv", delimiter=",")
        np.testing.assert_array_equal(csv, points)
    runner.run(load_scene("oscillating_bubble", FAST), tmp_path / "after", 1)
    assert not list((tmp_path / "after" / "frames").glob("positions_*"))  # unregistered


def test_the_mesh_is_computed_once_per_frame_for_all_mesh_writers(tmp_path, monkeypatch):
    calls = []
    real = recorder.run_mesh

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(recorder, "run_mesh", counted)
    runner.run(load_scene("oscillating_bubble", FAST), tmp_path / "mesh", 2)
    assert len(calls) == 3  # frames 0, 1, 2: .vtp, .ply and USD share each
    assert len(list((tmp_path / "mesh" / "frames").glob("surface_*.ply"))) == 3
    calls.clear()
    runner.run(load_scene("oscillating_bubble", {**FAST, "output.mesh": False}),
               tmp_path / "none", 1)
    assert calls == []


@pytest.mark.parametrize(("flags", "names"), [
    ({}, ["vtk", "droplets", "ply", "surface", "usd"]),
    ({"mesh": False}, ["vtk", "droplets", "usd"]),
    ({"vtk": False}, ["usd"]),
    ({"usd": False, "mesh": False}, ["vtk", "droplets"]),
])
def test_the_output_flags_choose_the_writers(flags, names):
    chosen = [type(w) for w in Recorder(Output(**flags)).writers]
    assert chosen == [WRITERS[name] for name in names]


def _view(time: float, mesh: bool = True) -> FrameView:
    state = sample.disk(0.01, 1e-3)
    attributes = {"normal": state.normals, "area": state.areas, "kind": np.zeros(state.count),
                  "thickness_nm": np.full(state.count, 500.0),
                  "surfactant_concentration": np.zeros(state.count),
                  "surface_tension": np.full(state.count, 0.03)}
    droplets = {"radius": np.zeros(0), "velocity": np.zeros((0, 3)), "volume": np.zeros(0),
                "surfactant_amount": np.zeros(0)}
    return FrameView(time, state.positions, state.normals, state.velocities, attributes,
                     np.zeros((0, 3)), droplets, 1e-3, mesh=mesh)


def test_resume_rebuilds_the_collections_and_lists_only_present_droplet_files(tmp_path):
    (tmp_path / "frames").mkdir()
    output = Output(usd=False)
    with Recorder(output).open(tmp_path, False) as rec:
        for frame in range(3):
            rec.write_frame(frame, _view(frame * 1e-3))
    (tmp_path / "frames" / "droplets_00001.vtp").unlink()  # as if an older run
    with Recorder(output).open(tmp_path, True, [(0, 0.0), (1, 1e-3)]) as rec:
        rec.write_frame(2, _view(2e-3))
    frames = ["frames/frame_00000.vtp", "frames/frame_00001.vtp", "frames/frame_00002.vtp"]
    assert read_pvd(tmp_path / "film.pvd") == [(k * 1e-3, f) for k, f in enumerate(frames)]
    assert [name for _, name in read_pvd(tmp_path / "droplets.pvd")] == [
        f.replace("frame_", "droplets_") for f in frames if "00001" not in f]
    assert len(read_pvd(tmp_path / "surface.pvd")) == 3
    assert read_vtp(tmp_path / "frames" / "surface_00002.vtp")[2]["time"] == 2e-3


def test_a_frame_view_without_mesh_has_no_triangles():
    assert _view(0.0, mesh=False).triangles is None
    view = _view(0.0)
    assert view.triangles is view.triangles and view.triangles.shape[1] == 3
