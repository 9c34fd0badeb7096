"""`lamella run` and `lamella.run`: the run folder, read back with independent readers; resume;
Ctrl-C; bad folders and checkpoints; a full disk."""

import errno
import json

import numpy as np
import pytest
from pxr import Usd, UsdGeom
from vtk import vtkXMLPolyDataReader
from vtk.util.numpy_support import vtk_to_numpy

import lamella.runner as runner
from lamella.cli import main
from lamella.io import recorder
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation
from lamella.solver import Simulation

FAST = {"output.frame_time": 5e-4, "geometry.spacing": 1.25e-3}  # 800 particles


def scene():
    return load_scene("oscillating_bubble", FAST)


def cli(*args):
    sets = [a for key, value in FAST.items() for a in ("--set", f"{key}={value}")]
    return main(["run", "oscillating_bubble", "--quiet", *sets, *args])


def read_vtp(path):
    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    data = reader.GetOutput()
    points = vtk_to_numpy(data.GetPoints().GetData())
    arrays = {data.GetPointData().GetArrayName(k): vtk_to_numpy(data.GetPointData().GetArray(k))
              for k in range(data.GetPointData().GetNumberOfArrays())}
    return points, arrays, data.GetNumberOfVerts()


def test_run_folder_matches_the_simulation(tmp_path):
    seen = {}

    def grab(frame, sim):
        seen[frame] = (sim.state.copy(), runner.frame_attributes(sim))

    record = runner.run(scene(), tmp_path / "py", 3, on_frame=grab)
    out = tmp_path / "py"
    assert record["status"] == "complete" and len(record["frames"]) == 4
    state, attributes = seen[3]
    points, arrays, verts = read_vtp(out / "frames" / "frame_00003.vtp")
    assert verts == state.count
    assert np.array_equal(points, state.positions)
    for name in ("velocity", "normal", "thickness", "thickness_nm", "area", "volume",
                 "surfactant_concentration", "surface_tension", "kind"):
        expected = attributes[name]
        if expected.dtype == np.float64:  # point data in float32 (positions stay float64)
            expected = expected.astype(np.float32)
        assert arrays[name].dtype == expected.dtype, name
        assert np.array_equal(arrays[name].reshape(expected.shape), expected), name
    assert np.allclose(arrays["thickness_nm"], arrays["thickness"] * 1e9, rtol=1e-6)
    pvd = (out / "film.pvd").read_text()
    assert pvd.count("<DataSet") == 4 and "frames/frame_00003.vtp" in pvd
    stage = Usd.Stage.Open(str(out / "film.usdc"))
    points_prim = UsdGeom.Points(stage.GetPrimAtPath("/film/particles"))
    usd_points = np.array(points_prim.GetPointsAttr().Get(3))
    assert np.allclose(usd_points, state.positions, rtol=1e-6, atol=1e-9)
    primvar = UsdGeom.PrimvarsAPI(points_prim).GetPrimvar("thickness_nm")
    assert np.allclose(np.array(primvar.Get(3)), attributes["thickness_nm"], rtol=1e-6)
    mesh = vtkXMLPolyDataReader()
    mesh.SetFileName(str(out / "frames" / "surface_00003.vtp"))
    mesh.Update()
    assert mesh.GetOutput().GetNumberOfPolys() == 2 * state.count - 4  # a closed sphere
    assert (out / "frames" / "surface_00003.ply").stat().st_size > 0
    assert "frames/surface_00003.vtp" in (out / "surface.pvd").read_text()
    surface = UsdGeom.Mesh(stage.GetPrimAtPath("/film/surface"))
    assert len(surface.GetFaceVertexCountsAttr().Get(3)) == 2 * state.count - 4
    run_json = json.loads((out / "run.json").read_text())
    assert run_json["scene"]["scene"]["name"] == "oscillating_bubble"
    assert run_json["parameters"]["density"] == 1000.0 and run_json["lamella_version"]
    assert [f["frame"] for f in run_json["frames"]] == [0, 1, 2, 3]
    assert run_json["checkpoints"] == [0, 3]
    assert not list(out.rglob(".*tmp*"))  # no temporary left behind


def test_cli_and_python_write_the_same_files(tmp_path):
    runner.run(scene(), tmp_path / "py", 2)
    assert cli("--frames", "2", "--out", str(tmp_path / "cli")) == 0
    for name in ("frames/frame_00000.vtp", "frames/frame_00002.vtp", "film.pvd"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    py = json.loads((tmp_path / "py" / "run.json").read_text())["frames"]
    cl = json.loads((tmp_path / "cli" / "run.json").read_text())["frames"]
    assert py == cl


def test_resume_equals_an_uninterrupted_run(tmp_path):
    runner.run(scene(), tmp_path / "full", 5)
    runner.run(load_scene("oscillating_bubble", {**FAST, "output.checkpoint_every": 2}),
               tmp_path / "part", 3)
    with pytest.raises(runner.CheckpointError, match="another scene"):
        runner.run(scene(), tmp_path / "part", 5, resume=True)  # checkpoint_every changed
    runner.run(load_scene("oscillating_bubble", {**FAST, "output.checkpoint_every": 2}),
               tmp_path / "part", 5, resume=True)
    for frame in (3, 4, 5):
        name = f"frames/frame_{frame:05d}.vtp"
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "part" / name).read_bytes()


def test_ctrl_c_writes_a_checkpoint_and_resume_continues(tmp_path, monkeypatch, capsys):
    real = Simulation.advance
    calls = {"n": 0}

    def interrupt(self, duration, between_steps=None):
        calls["n"] += 1
        if calls["n"] == 3:
            real(self, 0.5 * duration)  # in the middle of frame 3
            raise KeyboardInterrupt
        return real(self, duration, between_steps)

    monkeypatch.setattr(Simulation, "advance", interrupt)
    assert cli("--frames", "4", "--out", str(tmp_path / "run")) == 130
    err = capsys.readouterr().err
    assert "frames 0-2 are complete" in err and "holds frame 2" in err and "--resume" in err
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["status"] == "interrupted" and record["checkpoints"][-1] == 2
    monkeypatch.setattr(Simulation, "advance", real)
    assert cli("--frames", "4", "--out", str(tmp_path / "run"), "--resume") == 0
    runner.run(scene(), tmp_path / "full", 4)
    name = "frames/frame_00004.vtp"
    assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "run" / name).read_bytes()


def test_folder_rules(tmp_path, capsys):
    assert cli("--frames", "1", "--out", str(tmp_path / "run")) == 0
    assert cli("--frames", "1", "--out", str(tmp_path / "run")) == 2
    assert "holds another run" in capsys.readouterr().err
    assert cli("--frames", "1", "--out", str(tmp_path / "run"), "--overwrite") == 0
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert cli("--frames", "1", "--out", str(blocker / "sub")) == 2
    assert "not a writable folder" in capsys.readouterr().err
    assert cli("--frames", "1", "--out", str(tmp_path / "none"), "--resume") == 2
    assert "no run to resume" in capsys.readouterr().err


@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_corrupted_checkpoint_is_refused(tmp_path, capsys, damage):
    assert cli("--frames", "2", "--out", str(tmp_path / "run")) == 0
    path = tmp_path / "run" / "checkpoints" / "checkpoint_00002.npz"
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    else:
        data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    assert cli("--frames", "3", "--out", str(tmp_path / "run"), "--resume") == 2
    err = capsys.readouterr().err
    assert "checkpoint_00002.npz" in err and "Traceback" not in err
    assert "not a readable checkpoint" in err or "checksum mismatch" in err


def test_full_disk_keeps_the_last_complete_frame(tmp_path, monkeypatch, capsys):
    real = recorder.write_vtp  # the particle frames' writer (VtkFrameWriter)
    calls = {"n": 0}

    def full(path, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(recorder, "write_vtp", full)
    assert cli("--frames", "4", "--out", str(tmp_path / "run")) == 1
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    out = tmp_path / "run"
    assert not (out / "frames" / "frame_00002.vtp").exists()
    points, _, _ = read_vtp(out / "frames" / "frame_00001.vtp")
    assert points.shape[1] == 3
    sim = build_simulation(scene())
    assert runner.load_checkpoint(out / "checkpoints" / "checkpoint_00000.npz", sim.model,
                                  runner.scene_hash(scene()))[1] == 0
    assert not list(out.rglob(".*tmp*"))


def test_bad_input_exit_codes_without_traceback(tmp_path, capsys):
    assert main(["run", "no_such_scene"]) == 2
    err = capsys.readouterr().err
    assert "presets:" in err and "oscillating_bubble" in err and "Traceback" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text("schema_version = 1\n[scene\nname = 'x'\n")
    assert main(["validate", str(bad)]) == 2
    assert "line 2" in capsys.readouterr().err
    assert main(["run", "oscillating_bubble", "--set", "fluid.density=-1", "--frames", "1",
                 "--out", str(tmp_path / "x")]) == 2
    assert "fluid.density" in capsys.readouterr().err
    assert main(["run", "oscillating_bubble", "--frames", "0", "--out", str(tmp_path / "y")]) == 2
    with pytest.raises(Exception, match=r"fluid\.density"):
        main(["--debug", "validate", "oscillating_bubble", "--set", "fluid.density=0"])


def test_scenes_schema_validate_info(tmp_path, capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert "catenoid" in out and "[dynamics only]" not in out  # every preset is complete
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "Scene"
    assert main(["validate", "oscillating_bubble"]) == 0
    assert "valid scene" in capsys.readouterr().out
    assert cli("--frames", "1", "--out", str(tmp_path / "run")) == 0
    assert main(["info", str(tmp_path / "run")]) == 0
    assert "frames" in capsys.readouterr().out
    assert main(["info", str(tmp_path / "run"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert summary["scene"] == "oscillating_bubble" and summary["status"] == "complete"
    assert summary["frames"] == 2 and summary["last_frame"] == 1
    assert summary["particles"] == record["frames"][-1]["particle_count"]
    assert summary["time_s"] == record["frames"][-1]["time"]
    assert summary["checkpoints"] == record["checkpoints"]
    assert main(["info", str(tmp_path)]) == 2
