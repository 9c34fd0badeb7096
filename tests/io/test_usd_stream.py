"""A run folder's USD (issue 11, classes 5 and 8): one layer per frame behind a small
``film.usdc`` of value clips, so that memory stays flat over a run; a resume continues the file
or rebuilds it from the frame files when it is missing or damaged; a full disk is one line.

The USD files are read back with pxr's own ``Usd.Stage.Open`` (value clips resolved by USD)."""

from __future__ import annotations

import dataclasses
import errno
import json
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pxr import Sdf, Tf, Usd, UsdGeom

import lamella.runner as runner
from lamella.cli import main
from lamella.io import usd
from lamella.io.recorder import RunInfo, UsdWriter
from lamella.io.usd import UsdPointsWriter, read_usd_frames
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation

TINY = {"geometry.spacing": 2e-3, "output.frames": 3, "output.frame_time": 2e-4}  # 314 particles
EVERY_TWO = {**TINY, "output.checkpoint_every": 2}
PRIMS = ("/film/particles", "/film/surface", "/film/droplets")


def tiny(**extra):
    return load_scene("oscillating_bubble", {**EVERY_TWO, **extra})


def stage_values(path: Path) -> dict[tuple[int, str], object]:
    """(frame, prim.attribute) -> the value pxr's composed stage gives at that frame, for every
    attribute of the three prims (None where blocked)."""
    stage = Usd.Stage.Open(str(path))
    frames = range(int(stage.GetStartTimeCode()), int(stage.GetEndTimeCode()) + 1)
    values: dict[tuple[int, str], object] = {}
    for prim_path in PRIMS:
        prim = stage.GetPrimAtPath(prim_path)
        assert prim, prim_path
        for attribute in prim.GetAttributes():
            for frame in frames:
                value = attribute.Get(frame)
                key = (frame, f"{prim_path}.{attribute.GetName()}")
                values[key] = None if value is None else np.array(value)
    return values


def assert_same_usd(got: Path, expected: Path) -> None:
    a, b = stage_values(got), stage_values(expected)
    assert sorted(a) == sorted(b)
    for key in a:
        if a[key] is None or b[key] is None:
            assert a[key] is None and b[key] is None, key
        else:
            assert np.array_equal(a[key], b[key]), key


@pytest.fixture(scope="module")
def full(tmp_path_factory) -> Path:
    """An uninterrupted run of 5 frames."""
    out = tmp_path_factory.mktemp("full") / "run"
    runner.run(tiny(), out, 5)
    return out


def test_a_run_writes_one_layer_per_frame_and_a_small_top_level_file(full):
    layers = sorted(p.name for p in (full / "frames").glob("film_*"))
    assert layers == [f"film_{k:05d}.usdc" for k in range(6)] + ["film_manifest.usda"]
    top = Sdf.Layer.OpenAsAnonymous(str(full / "film.usdc"))
    samples = []
    top.Traverse(Sdf.Path.absoluteRootPath,
                 lambda p: samples.append(p) if top.GetNumTimeSamplesForPath(p) else None)
    assert samples == []  # the top-level file holds no frame data, only the clips
    assert (full / "film.usdc").stat().st_size < 4000
    stage = Usd.Stage.Open(str(full / "film.usdc"))
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 5.0)
    clips = Usd.ClipsAPI(stage.GetPrimAtPath("/film"))
    assert [a.path for a in clips.GetClipAssetPaths()] == [
        f"frames/film_{k:05d}.usdc" for k in range(6)]
    points = UsdGeom.Points(stage.GetPrimAtPath("/film/particles"))
    assert points.GetPointsAttr().GetTimeSamples() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    for frame in range(6):  # each layer is a complete USD file of its frame alone
        alone = Usd.Stage.Open(str(full / "frames" / f"film_{frame:05d}.usdc"))
        particles = UsdGeom.Points(alone.GetPrimAtPath("/film/particles"))
        assert np.array_equal(np.array(particles.GetPointsAttr().Get(frame)),
                              np.array(points.GetPointsAttr().Get(frame)))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/film/surface"))
    assert len(mesh.GetFaceVertexCountsAttr().Get(4)) == 2 * 314 - 4
    assert sorted(read_usd_frames(full / "film.usdc")) == list(range(6))


def _synthetic_view(view, k):
    jitter = np.random.default_rng(k).normal(scale=1e-6, size=view.positions.shape)
    moved = dataclasses.replace(view, positions=view.positions + jitter,
                                velocities=view.velocities + jitter)
    moved.__dict__["triangles"] = view.triangles  # the mesh of frame 0 (cached_property)
    return moved


def _rss_mib() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc (Linux)")
def test_memory_stays_flat_over_a_long_run(tmp_path):
    # ~3,000 particles with the runner's attributes, the mesh and the droplets, as a run's
    # UsdWriter gets them; one file held the whole stage in memory: ~150 bytes per
    # particle-frame, 43 MiB over these 100 frames
    scene = load_scene("oscillating_bubble", {"geometry.spacing": 6.5e-4})
    view = runner.frame_view(build_simulation(scene), True)
    assert 2900 < len(view.positions) < 3100
    (tmp_path / "frames").mkdir()
    writer = UsdWriter()
    writer.open(tmp_path, False, RunInfo(scene.output))
    for k in range(20):
        writer.write_frame(k, _synthetic_view(view, k))
    before = _rss_mib()
    for k in range(20, 120):
        writer.write_frame(k, _synthetic_view(view, k))
    growth = _rss_mib() - before
    writer.close()
    assert growth < 8.0, f"RSS grew {growth:.1f} MiB over 100 frames"
    assert (tmp_path / "film.usdc").stat().st_size < 20_000  # the clip list only


def _damage(out: Path, how: str) -> None:
    top = out / "film.usdc"
    if how == "missing":
        top.unlink()
    elif how == "truncated":
        data = top.read_bytes()
        top.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        top.write_bytes(b"")
    elif how == "garbage":
        top.write_bytes(b"\x00\xff" * 500)
    elif how == "layer missing":
        (out / "frames" / "film_00001.usdc").unlink()
    elif how == "layer truncated":
        layer = out / "frames" / "film_00002.usdc"
        layer.write_bytes(layer.read_bytes()[:100])
    elif how == "all usd gone":
        top.unlink()
        for path in (out / "frames").glob("film_*"):
            path.unlink()
    elif how == "one-file layout":  # what an older lamella wrote: convert it
        frames = read_usd_frames(top)
        for path in (out / "frames").glob("film_*"):
            path.unlink()
        writer = UsdPointsWriter(top, 1.0 / TINY["output.frame_time"])
        for frame, arrays in sorted(frames.items()):
            primvars = {k: v for k, v in arrays.items()
                        if k not in ("points", "normals", "velocities", "widths")}
            writer.add_frame(frame, arrays["points"], arrays["normals"], arrays["velocities"],
                             arrays["widths"], primvars)
        writer.save()


@pytest.mark.parametrize("how", ["missing", "truncated", "empty", "garbage", "layer missing",
                                 "layer truncated", "all usd gone"])
def test_resume_rebuilds_a_missing_or_damaged_usd_from_the_frames(tmp_path, full, how):
    out = tmp_path / "run"
    runner.run(tiny(), out, 3)
    _damage(out, how)
    runner.run(tiny(), out, 5, resume=True)
    assert_same_usd(out / "film.usdc", full / "film.usdc")
    assert sorted(read_usd_frames(out / "film.usdc")) == list(range(6))


def test_resume_converts_a_one_file_usd(tmp_path):
    out = tmp_path / "run"
    runner.run(tiny(**{"output.mesh": False}), out, 3)
    expected = read_usd_frames(out / "film.usdc")
    _damage(out, "one-file layout")
    assert not list((out / "frames").glob("film_*"))
    runner.run(tiny(**{"output.mesh": False}), out, 4, resume=True)
    assert (out / "frames" / "film_00004.usdc").is_file()
    got = read_usd_frames(out / "film.usdc")
    assert sorted(got) == [0, 1, 2, 3, 4]
    for frame in range(4):
        assert got[frame].keys() == expected[frame].keys()
        for name, value in expected[frame].items():
            assert np.array_equal(got[frame][name], value), (frame, name)


def test_resume_continues_an_intact_usd_without_rewriting_its_layers(tmp_path, full):
    out = tmp_path / "run"
    runner.run(tiny(), out, 3)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "frames").glob("film_0000[0-3]*")}
    runner.run(tiny(), out, 5, resume=True)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "frames").glob("film_0000[0-3]*")}
    assert before == after
    assert_same_usd(out / "film.usdc", full / "film.usdc")


def test_resume_without_usd_or_frame_files_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    sets = [a for key, value in {**EVERY_TWO, "output.vtk": "false"}.items()
            for a in ("--set", f"{key}={value}")]
    assert main(["run", "oscillating_bubble", "--quiet", *sets, "--out", str(out)]) == 0
    layers = sorted((out / "frames").glob("film_*"))
    saved = {p: p.read_bytes() for p in layers}
    (out / "film.usdc").unlink()  # the layers alone: the top-level file is rebuilt from them
    assert main(["run", "oscillating_bubble", "--quiet", *sets, "--out", str(out),
                 "--frames", "4", "--resume"]) == 0
    assert sorted(read_usd_frames(out / "film.usdc")) == [0, 1, 2, 3, 4]
    assert all(p.read_bytes() == data for p, data in saved.items())
    (out / "film.usdc").unlink()
    (out / "frames" / "film_00001.usdc").unlink()  # and no frame file to rebuild it from
    capsys.readouterr()
    assert main(["run", "oscillating_bubble", "--quiet", *sets, "--out", str(out),
                 "--frames", "5", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "frame 1" in err and "cannot be rebuilt" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


ENOSPC_MESSAGE = (
    "\n\tError in 'pxrInternal_v0_26_11__pxrReserved__::ArFilesystemWritableAsset::Write' at "
    "line 78 in file /opt/USD/pxr/usd/ar/filesystemWritableAsset.cpp : 'Error occurred writing "
    "file: No space left on device'\n\tError in 'pxrInternal_v0_26_11__pxrReserved__::"
    "WriteToAsset' at line 242 in file /opt/USD/pxr/usd/sdf/crateFile.cpp : 'Failed writing "
    "usdc data: Error occurred writing file: No space left on device'")
"""What pxr 26.11 raises when a .usdc export meets a full disk (seen on a full tmpfs)."""


def test_a_full_disk_while_usd_is_exported_is_one_line(tmp_path, monkeypatch, capsys):
    real = Sdf.Layer.Export
    calls = {"n": 0}

    def full(self, path, *args, **kwargs):
        if "film_00002" in str(path):  # frame 2's layer (or, before, the whole file)
            calls["n"] += 1
            Path(path).write_bytes(b"PXR-USDC half")  # what a full disk leaves
            raise Tf.ErrorException(ENOSPC_MESSAGE)
        return real(self, path, *args, **kwargs)

    def full_file(self, path, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] >= 3:
            Path(path).write_bytes(b"PXR-USDC half")
            raise Tf.ErrorException(ENOSPC_MESSAGE)
        return real(self, path, *args, **kwargs)

    monkeypatch.setattr(Sdf.Layer, "Export", full)
    out = tmp_path / "run"
    sets = [a for key, value in EVERY_TWO.items() for a in ("--set", f"{key}={value}")]
    code = main(["run", "oscillating_bubble", "--quiet", *sets, "--out", str(out)])
    if calls["n"] == 0:  # no per-frame layers: the whole file fails at its third save
        monkeypatch.setattr(Sdf.Layer, "Export", full_file)
        shutil.rmtree(out)
        code = main(["run", "oscillating_bubble", "--quiet", *sets, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert "No space left on device" in err and "film" in err
    assert "Traceback" not in err and "pxrInternal" not in err and "ErrorException" not in err
    assert len(err.strip().splitlines()) == 1
    monkeypatch.setattr(Sdf.Layer, "Export", real)
    assert sorted(read_usd_frames(out / "film.usdc")) == [0, 1]  # the frames before are kept
    assert not list(out.rglob(".*tmp*"))
    assert json.loads((out / "run.json").read_text())["status"] == "failed"


def test_usd_write_errors_are_oserrors(tmp_path, monkeypatch):
    writer = UsdPointsWriter(tmp_path / "film.usdc", 30.0, clip_dir=tmp_path / "frames")
    zeros = np.zeros((2, 3))
    writer.add_frame(0, zeros, zeros, zeros, np.ones(2))

    def fail(message):
        def export(self, path, *args, **kwargs):
            raise Tf.ErrorException(message)
        return export

    monkeypatch.setattr(Sdf.Layer, "Export", fail(ENOSPC_MESSAGE))
    with pytest.raises(OSError) as error:
        writer.save()
    assert error.value.errno == errno.ENOSPC and "film_00000.usdc" in str(error.value)
    monkeypatch.setattr(Sdf.Layer, "Export", fail("\n\tError in 'x' at line 1 in file y : "
                                                 "'Permission denied'"))
    monkeypatch.setattr(usd.shutil, "disk_usage", lambda path: SimpleNamespace(free=10**9))
    with pytest.raises(OSError, match="Permission denied") as error:
        writer.save()
    assert error.value.errno == errno.EIO
    monkeypatch.setattr(Sdf.Layer, "Export", lambda self, path, *a, **k: False)
    with pytest.raises(OSError, match="USD"):
        writer.save()
    assert not list(tmp_path.rglob(".*tmp*"))


def test_per_frame_layers_as_a_python_api(tmp_path):
    """The standalone writer in the per-frame layout: a mesh added to a saved frame keeps its
    particles, a primvar missing from a frame is blocked there, resume and add_usd_mesh
    continue the layout, and a frame rewritten replaces its layer."""
    path = tmp_path / "film.usdc"
    writer = UsdPointsWriter(path, 30.0, clip_dir=tmp_path / "layers")
    n = [4, 6, 2]
    for k in range(3):
        zeros = np.full((n[k], 3), float(k))
        writer.add_frame(k, zeros, zeros, zeros, np.ones(n[k]),
                         {"late": np.ones(n[k])} if k == 1 else {})
        writer.save()
    triangles = np.array([[0, 1, 2]])
    writer.add_mesh(1, np.eye(3), triangles, {"h": np.zeros(3)})
    writer.save()
    assert writer.frames() == [0, 1, 2] and writer.mesh_frames() == [1]
    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath("/film/particles"))
    assert len(points.GetPointsAttr().Get(1)) == 6  # kept when the mesh was added
    late = UsdGeom.PrimvarsAPI(points).GetPrimvar("late")
    assert late.Get(0) is None and late.Get(2) is None and len(late.Get(1)) == 6
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/film/surface"))
    assert mesh.GetPointsAttr().Get(0) is None and mesh.GetPointsAttr().Get(2) is None
    assert np.array_equal(np.array(mesh.GetFaceVertexIndicesAttr().Get(1)), [0, 1, 2])
    del stage, points, late, mesh
    usd.add_usd_mesh(path, 2, np.eye(3), triangles)  # finds the layers from the file
    resumed = UsdPointsWriter(path, 30.0, resume=True)
    assert resumed.clip_dir == tmp_path / "layers"
    assert resumed.frames() == [0, 1, 2] and resumed.mesh_frames() == [1, 2]
    frames = read_usd_frames(path)
    assert [len(frames[k]["points"]) for k in range(3)] == n
    resumed.add_frame(1, np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)), np.ones(3))
    resumed.save()  # the particles of frame 1 replaced, its mesh kept
    frames = read_usd_frames(path)
    assert len(frames[1]["points"]) == 3 and "late" not in frames[1]
    assert UsdPointsWriter(path, 30.0, resume=True).mesh_frames() == [1, 2]
    with pytest.raises(ValueError, match="timeCodesPerSecond = 30"):
        UsdPointsWriter(path, 24.0, resume=True)
