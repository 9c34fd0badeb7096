"""USD output, read back with pxr directly and with ``read_usd_frames``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pxr import Usd, UsdGeom

from lamella.io import PARTICLES_PATH, UsdPointsWriter, read_usd_frames

FPS = 30.0


def _frame(k: int) -> dict[str, object]:
    """Frame k with 5 + 3k particles and data that differ between frames."""
    n = 5 + 3 * k
    rng = np.random.default_rng(k)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return {
        "frame": k,
        "positions": rng.normal(scale=0.05, size=(n, 3)),
        "normals": normals,
        "velocities": rng.normal(size=(n, 3)),
        "widths": rng.random(n) * 1e-3,
        "primvars": {
            "thickness": rng.random(n) * 1e-6,
            "surface_velocity": rng.normal(size=(n, 3)),
            "flags": rng.integers(0, 8, n).astype(np.uint8),
        },
    }


def _write(path: Path, frames: range, resume: bool = False) -> None:
    writer = UsdPointsWriter(path, FPS, resume=resume)
    for k in frames:
        writer.add_frame(**_frame(k))
    writer.save()


def _assert_frame_equal(path: Path, k: int) -> None:
    """Frame k as pxr reads it equals the input to float32 precision."""
    expected = _frame(k)
    stage = Usd.Stage.Open(str(path))
    points = UsdGeom.Points(stage.GetPrimAtPath(PARTICLES_PATH))
    time = Usd.TimeCode(k)
    for name, attribute in [
        ("positions", points.GetPointsAttr()),
        ("normals", points.GetNormalsAttr()),
        ("velocities", points.GetVelocitiesAttr()),
        ("widths", points.GetWidthsAttr()),
    ]:
        value = np.array(attribute.Get(time))
        np.testing.assert_array_equal(value, np.asarray(expected[name]).astype(np.float32))
    primvars = UsdGeom.PrimvarsAPI(points)
    for name, array in expected["primvars"].items():
        primvar = primvars.GetPrimvar(name)
        assert primvar, name
        assert primvar.GetInterpolation() == UsdGeom.Tokens.vertex
        value = np.array(primvar.Get(time))
        cast = np.float32 if array.dtype.kind == "f" else np.int32
        assert value.dtype == cast, name
        np.testing.assert_array_equal(value, array.astype(cast))


def test_three_frames_read_back_with_pxr(tmp_path: Path) -> None:
    path = tmp_path / "film.usdc"
    _write(path, range(3))
    assert path.read_bytes().startswith(b"PXR-USDC")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["film.usdc"]

    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetTimeCodesPerSecond() == FPS
    assert stage.GetFramesPerSecond() == FPS
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 2.0)
    assert stage.GetDefaultPrim().GetPath() == "/film"
    points = UsdGeom.Points(stage.GetPrimAtPath(PARTICLES_PATH))
    assert points
    assert points.GetPointsAttr().GetTimeSamples() == [0.0, 1.0, 2.0]
    assert points.GetWidthsInterpolation() == UsdGeom.Tokens.vertex
    primvars = UsdGeom.PrimvarsAPI(points)
    assert primvars.GetPrimvar("thickness").GetTypeName() == "float[]"
    assert primvars.GetPrimvar("surface_velocity").GetTypeName() == "float3[]"
    assert primvars.GetPrimvar("flags").GetTypeName() == "int[]"
    for k in range(3):
        _assert_frame_equal(path, k)
        extent = np.array(points.GetExtentAttr().Get(k))
        positions = np.asarray(_frame(k)["positions"], dtype=np.float32)
        assert np.all(extent[0] <= positions.min(axis=0))
        assert np.all(extent[1] >= positions.max(axis=0))


def test_read_usd_frames(tmp_path: Path) -> None:
    path = tmp_path / "film.usdc"
    _write(path, range(3))
    frames = read_usd_frames(path)
    assert sorted(frames) == [0, 1, 2]
    for k, arrays in frames.items():
        expected = _frame(k)
        expected_arrays = {
            "points": expected["positions"],
            "normals": expected["normals"],
            "velocities": expected["velocities"],
            "widths": expected["widths"],
            **expected["primvars"],
        }
        assert arrays.keys() == expected_arrays.keys()
        for name, value in expected_arrays.items():
            cast = np.int32 if np.asarray(value).dtype.kind in "iu" else np.float32
            np.testing.assert_array_equal(arrays[name], np.asarray(value).astype(cast))


def test_resume_appends_and_keeps_earlier_frames(tmp_path: Path) -> None:
    path = tmp_path / "film.usdc"
    _write(path, range(3))
    writer = UsdPointsWriter(path, FPS, resume=True)
    assert writer.frames() == [0, 1, 2]
    writer.add_frame(**_frame(3))
    writer.save()

    stage = Usd.Stage.Open(str(path))
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0.0, 3.0)
    assert stage.GetTimeCodesPerSecond() == FPS
    for k in range(4):
        _assert_frame_equal(path, k)
    assert sorted(read_usd_frames(path)) == [0, 1, 2, 3]


def test_resume_errors_name_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.usdc"
    with pytest.raises(ValueError, match=r"missing\.usdc.*does not exist"):
        UsdPointsWriter(missing, FPS, resume=True)
    garbage = tmp_path / "garbage.usdc"
    garbage.write_bytes(b"not a crate file" * 4)
    with pytest.raises(ValueError, match=r"garbage\.usdc.*not a readable USD file"):
        UsdPointsWriter(garbage, FPS, resume=True)
    path = tmp_path / "film.usdc"
    _write(path, range(1))
    with pytest.raises(ValueError, match=r"film\.usdc.*timeCodesPerSecond = 30"):
        UsdPointsWriter(path, 24.0, resume=True)
    with pytest.raises(ValueError, match=r"missing\.usdc"):
        read_usd_frames(missing)


def test_a_primvar_missing_from_a_frame_is_blocked(tmp_path: Path) -> None:
    path = tmp_path / "film.usdc"
    writer = UsdPointsWriter(path, FPS)
    n = [4, 6, 2]
    for k in range(3):
        primvars = {"late": np.ones(n[k])} if k == 1 else {}
        zeros = np.zeros((n[k], 3))
        writer.add_frame(k, zeros, zeros, zeros, np.ones(n[k]), primvars)
    writer.save()
    stage = Usd.Stage.Open(str(path))
    primvar = UsdGeom.PrimvarsAPI(stage.GetPrimAtPath(PARTICLES_PATH)).GetPrimvar("late")
    assert primvar.Get(0) is None and primvar.Get(2) is None
    assert len(primvar.Get(1)) == 6
    frames = read_usd_frames(path)
    assert "late" not in frames[0] and "late" not in frames[2]
    assert frames[1]["late"].shape == (6,)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"positions": np.zeros((5, 2))}, r"positions.*\(N, 3\)"),
        ({"normals": np.zeros((4, 3))}, r"normals.*\(5, 3\)"),
        ({"velocities": np.full((5, 3), np.inf)}, r"velocities.*finite"),
        ({"widths": np.zeros(4)}, r"widths.*\(5,\)"),
        ({"widths": -np.ones(5)}, r"widths.*>= 0"),
        ({"primvars": {"h": np.zeros(4)}}, r"primvars\['h'\].*\(5,\)"),
        ({"primvars": {"bad name": np.zeros(5)}}, r"primvars\['bad name'\].*identifier"),
        ({"primvars": {"normals": np.zeros((5, 3))}}, r"primvars\['normals'\].*reserved"),
        ({"primvars": {"s": np.array(["a"] * 5)}}, r"primvars\['s'\].*dtype"),
        ({"primvars": {"big": np.full(5, 2**40)}}, r"primvars\['big'\].*int32"),
        ({"frame": 1.5}, r"frame.*int"),
    ],
)
def test_bad_frame_input_names_the_argument(tmp_path: Path, change: dict, match: str) -> None:
    zeros = np.zeros((5, 3))
    arguments = {
        "frame": 0,
        "positions": zeros,
        "normals": zeros,
        "velocities": zeros,
        "widths": np.ones(5),
        "primvars": {},
    }
    writer = UsdPointsWriter(tmp_path / "film.usdc", FPS)
    with pytest.raises(ValueError, match=match):
        writer.add_frame(**{**arguments, **change})
    assert writer.frames() == []


def test_a_primvar_cannot_change_type(tmp_path: Path) -> None:
    writer = UsdPointsWriter(tmp_path / "film.usdc", FPS)
    zeros = np.zeros((2, 3))
    writer.add_frame(0, zeros, zeros, zeros, np.ones(2), {"h": np.zeros(2)})
    with pytest.raises(ValueError, match=r"primvars\['h'\].*float\[\].*int\[\]"):
        writer.add_frame(1, zeros, zeros, zeros, np.ones(2), {"h": np.zeros(2, dtype=int)})


def test_bad_writer_arguments(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"film\.abc.*\.usdc"):
        UsdPointsWriter(tmp_path / "film.abc", FPS)
    with pytest.raises(ValueError, match="frames_per_second"):
        UsdPointsWriter(tmp_path / "film.usdc", 0.0)


def test_zero_particles(tmp_path: Path) -> None:
    path = tmp_path / "film.usdc"
    writer = UsdPointsWriter(path, FPS)
    empty = np.zeros((0, 3))
    writer.add_frame(0, empty, empty, empty, np.zeros(0), {"h": np.zeros(0)})
    writer.save()
    frames = read_usd_frames(path)
    assert frames[0]["points"].shape[0] == 0 and frames[0]["h"].shape == (0,)
