"""Droplets in a run folder: ``frames/droplets_NNNNN.vtp`` and ``droplets.pvd`` (read back with
VTK), the ``/film/droplets`` points of ``film.usdc`` (read back with pxr), the droplet
diagnostics of ``run.json``, resume with droplets, ``UsdPointsWriter.add_droplets`` and the
droplet file helpers of ``lamella.io.vtk``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd, UsdGeom
from vtk import vtkXMLPolyDataReader
from vtk.util.numpy_support import vtk_to_numpy

import lamella.runner as runner
from lamella.droplets import DropletState
from lamella.io.usd import DROPLETS_PATH, UsdPointsWriter
from lamella.io.vtk import read_droplets_vtp, read_pvd, read_vtp, write_droplets_vtp, write_vtp
from lamella.scene import load_scene
from lamella.solver import Simulation

FAST = {"output.frame_time": 5e-4, "geometry.spacing": 1.25e-3}  # 800 particles


@pytest.fixture
def dripping(monkeypatch):
    """Every ``advance`` adds one droplet, 5 cm beside the bubble (far from the film): frame k
    has k droplets, the j-th of volume (j + 1) 1e-12 m^3 (radius 62-99 um)."""
    real = Simulation.advance

    def advance(self, duration, between_steps=None):
        taken = real(self, duration, between_steps)
        j = self.droplets.count
        state = self.snapshot()  # through the public state: droplets are read-only
        state.droplets = state.droplets.append([0.05 + 0.003 * j, 0.0, 0.0],
                                               [0.0, 0.0, -0.01 * j], (j + 1) * 1e-12,
                                               (j + 1) * 1e-15)
        self.restore(state, self.workspace)
        return taken

    monkeypatch.setattr(Simulation, "advance", advance)


def read_vtk(path: Path):
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0
    data = reader.GetOutput()
    points = (np.zeros((0, 3)) if data.GetPoints() is None
              else vtk_to_numpy(data.GetPoints().GetData()))
    arrays = {data.GetPointData().GetArrayName(k): vtk_to_numpy(data.GetPointData().GetArray(k))
              for k in range(data.GetPointData().GetNumberOfArrays())}
    return points, arrays, data.GetNumberOfVerts()


def test_run_folder_writes_the_droplets_of_every_frame(tmp_path, dripping):
    seen = {}
    out = tmp_path / "run"
    runner.run(load_scene("oscillating_bubble", FAST), out, 3,
               on_frame=lambda frame, sim: seen.setdefault(frame, sim.droplets.copy()))
    for frame in range(4):
        points, arrays, verts = read_vtk(out / "frames" / f"droplets_{frame:05d}.vtp")
        assert verts == len(points) == frame  # frame 0: an empty file, the series is regular
        assert set(arrays) >= {"radius", "velocity", "volume", "surfactant_amount"}
        if frame == 0:
            continue
        drops = seen[frame]
        assert np.array_equal(points, drops.positions)
        assert np.array_equal(arrays["radius"], drops.radii)
        assert np.array_equal(arrays["volume"], np.arange(1, frame + 1) * 1e-12)
        assert np.array_equal(arrays["velocity"].reshape(-1, 3), drops.velocities)
        assert np.array_equal(arrays["surfactant_amount"], drops.surfactant_amount)
        assert np.allclose(arrays["radius"], np.cbrt(3 * arrays["volume"] / (4 * np.pi)))

    film = read_pvd(out / "film.pvd")
    drops_pvd = read_pvd(out / "droplets.pvd")
    assert [f for _, f in drops_pvd] == [f"frames/droplets_{k:05d}.vtp" for k in range(4)]
    assert [t for t, _ in drops_pvd] == [t for t, _ in film]

    stage = Usd.Stage.Open(str(out / "film.usdc"))
    prim = stage.GetPrimAtPath(DROPLETS_PATH)
    assert prim and prim.IsA(UsdGeom.Points)
    points_prim = UsdGeom.Points(prim)
    assert len(points_prim.GetPointsAttr().Get(0)) == 0
    for frame in (1, 3):
        widths = np.array(points_prim.GetWidthsAttr().Get(frame))
        assert np.array_equal(widths, (2.0 * seen[frame].radii).astype(np.float32))
        assert np.allclose(np.array(points_prim.GetPointsAttr().Get(frame)),
                           seen[frame].positions, rtol=1e-6)
        volume = UsdGeom.PrimvarsAPI(points_prim).GetPrimvar("volume").Get(frame)
        assert np.allclose(np.array(volume), seen[frame].volumes, rtol=1e-6)
    film_points = UsdGeom.Points(stage.GetPrimAtPath("/film/particles"))
    assert len(film_points.GetPointsAttr().Get(3)) > 100  # the film's prim is untouched

    frames = json.loads((out / "run.json").read_text())["frames"]
    assert [f["droplet_count"] for f in frames] == [0, 1, 2, 3]
    assert frames[3]["droplet_volume"] == pytest.approx(6e-12, rel=1e-12)


def test_resume_with_droplets_equals_an_uninterrupted_run(tmp_path, dripping):
    every_two = {**FAST, "output.checkpoint_every": 2}
    runner.run(load_scene("oscillating_bubble", every_two), tmp_path / "full", 3)
    runner.run(load_scene("oscillating_bubble", every_two), tmp_path / "part", 2)
    runner.run(load_scene("oscillating_bubble", every_two), tmp_path / "part", 3, resume=True)
    for name in ("frames/frame_00003.vtp", "frames/droplets_00002.vtp",
                 "frames/droplets_00003.vtp", "droplets.pvd"):
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "part" / name).read_bytes()


def test_usd_droplets_widths_blocks_and_resume(tmp_path):
    path = tmp_path / "film.usdc"
    writer = UsdPointsWriter(path, 30.0)
    film = np.zeros((4, 3))
    for frame in range(3):
        writer.add_frame(frame, film, np.tile([0.0, 0.0, 1.0], (4, 1)), film, np.full(4, 1e-3))
    radii = np.array([2e-5, 3e-5])
    writer.add_droplets(2, [[0.0, 0.0, 0.1], [0.0, 0.1, 0.0]], np.zeros((2, 3)), radii,
                        {"volume": 4 / 3 * np.pi * radii**3})
    writer.save()
    writer = UsdPointsWriter(path, 30.0, resume=True)  # keeps the droplets prim
    assert writer.droplets is not None
    writer.add_frame(3, film, np.tile([0.0, 0.0, 1.0], (4, 1)), film, np.full(4, 1e-3))
    writer.add_droplets(3, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0),
                        {"volume": np.zeros(0)})
    writer.save()
    stage = Usd.Stage.Open(str(path))
    drops = UsdGeom.Points(stage.GetPrimAtPath(DROPLETS_PATH))
    assert drops.GetPointsAttr().Get(0) is None  # created at frame 2: blocked before
    assert drops.GetWidthsAttr().Get(1) is None
    assert np.array_equal(np.array(drops.GetWidthsAttr().Get(2)),
                          (2 * radii).astype(np.float32))
    assert len(drops.GetPointsAttr().Get(3)) == 0 and len(drops.GetWidthsAttr().Get(3)) == 0


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"radii": [-1e-5]}, r"radii: expected \(1,\) finite values >= 0 m"),
        ({"radii": [1e-5, 1e-5]}, r"radii: .*got shape \(2,\)"),
        ({"velocities": np.zeros((2, 3))}, r"velocities: expected shape \(1, 3\)"),
        ({"primvars": {"widths": [1.0]}}, "reserved for the Points attribute widths"),
    ],
)
def test_bad_droplets_name_the_argument(tmp_path, change, match):
    writer = UsdPointsWriter(tmp_path / "film.usdc", 30.0)
    given = {"frame": 0, "positions": np.zeros((1, 3)), "velocities": np.zeros((1, 3)),
             "radii": [1e-5], **change}
    with pytest.raises(ValueError, match=match):
        writer.add_droplets(**given)


def test_droplet_files_round_trip(tmp_path):
    for m in (0, 3):
        drops = DropletState(np.arange(3 * m).reshape(m, 3) * 1e-3, np.ones((m, 3)),
                             np.full(m, 2e-12), np.zeros(m))
        path = tmp_path / f"droplets_{m}.vtp"
        write_droplets_vtp(path, drops.positions, drops.radii, drops.velocities, drops.volumes,
                           drops.surfactant_amount, 0.25)
        centres, radii = read_droplets_vtp(path)
        assert np.array_equal(centres, drops.positions) and np.array_equal(radii, drops.radii)
        assert read_vtp(path)[2]["time"] == 0.25
    write_vtp(tmp_path / "frame.vtp", np.zeros((2, 3)), {"area": np.ones(2)})
    with pytest.raises(ValueError, match=r"frame\.vtp: no 'radius' point data"):
        read_droplets_vtp(tmp_path / "frame.vtp")
