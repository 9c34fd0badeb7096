"""VTK XML output, checked with VTK's own reader (``vtkXMLPolyDataReader``) and with
``read_vtp`` / ``read_pvd``."""

from __future__ import annotations

import base64
import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import vtk
from vtk.util import numpy_support

from lamella.io import read_pvd, read_vtp, write_pvd, write_vtp


def _data(n: int, seed: int = 0) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    positions = rng.normal(scale=0.05, size=(n, 3))
    point_data = {
        "thickness": rng.random(n) * 1e-6,  # float64 scalars, m
        "velocity": rng.normal(size=(n, 3)),  # float64 vectors, m/s
        "flags": rng.integers(0, 8, n).astype(np.uint8),
        "id": np.arange(n, dtype=np.int64),
        "label": rng.integers(-5, 5, n).astype(np.int32),
        "stress": rng.normal(size=(n, 6)).astype(np.float32),
    }
    return positions, point_data


FIELD_DATA = {
    "time": 0.0123456789012345,
    "frame": 42,
    "lamella_version": "0.1.0.dev0",
    "units": ["m", "m/s", "kg/m³", ""],
    "gravity": np.array([0.0, 0.0, -9.81]),
}

VTK_TYPES = {
    np.dtype(np.float64): "double",
    np.dtype(np.float32): "float",
    np.dtype(np.uint8): "unsigned char",
    np.dtype(np.int32): "int",
    np.dtype(np.int64): ("long long", "long"),
}


def _vtk_read(path: Path):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0
    return reader.GetOutput()


@pytest.mark.parametrize("compress", [True, False])
@pytest.mark.parametrize("n", [0, 1, 57, 20000])
def test_vtk_reads_back_exactly(tmp_path: Path, n: int, compress: bool) -> None:
    positions, point_data = _data(n)
    path = tmp_path / "frame.vtp"
    write_vtp(path, positions, point_data, FIELD_DATA, compress=compress)
    output = _vtk_read(path)

    assert output.GetNumberOfPoints() == n
    points = numpy_support.vtk_to_numpy(output.GetPoints().GetData())
    assert points.dtype == np.float64
    np.testing.assert_array_equal(points.reshape(n, 3), positions)

    assert output.GetNumberOfVerts() == n
    verts = output.GetVerts()
    connectivity = numpy_support.vtk_to_numpy(verts.GetConnectivityArray())
    offsets = numpy_support.vtk_to_numpy(verts.GetOffsetsArray())
    np.testing.assert_array_equal(connectivity, np.arange(n))
    np.testing.assert_array_equal(offsets, np.arange(n + 1))

    vtk_point_data = output.GetPointData()
    assert vtk_point_data.GetNumberOfArrays() == len(point_data)
    for name, expected in point_data.items():
        array = vtk_point_data.GetArray(name)
        assert array is not None, name
        components = 1 if expected.ndim == 1 else expected.shape[1]
        assert array.GetNumberOfComponents() == components
        assert array.GetNumberOfTuples() == n
        assert array.GetDataTypeAsString() in np.atleast_1d(VTK_TYPES[expected.dtype])
        values = numpy_support.vtk_to_numpy(array).reshape(expected.shape)
        assert values.dtype == expected.dtype
        np.testing.assert_array_equal(values, expected)

    field = output.GetFieldData()
    assert field.GetNumberOfArrays() == len(FIELD_DATA)
    strings = field.GetAbstractArray("units")
    assert isinstance(strings, vtk.vtkStringArray)
    assert [strings.GetValue(i) for i in range(strings.GetNumberOfValues())] == FIELD_DATA["units"]
    version = field.GetAbstractArray("lamella_version")
    assert isinstance(version, vtk.vtkStringArray)
    assert version.GetNumberOfValues() == 1
    assert version.GetValue(0) == FIELD_DATA["lamella_version"]
    time = numpy_support.vtk_to_numpy(field.GetArray("time"))
    assert time.dtype == np.float64 and time.tolist() == [FIELD_DATA["time"]]
    assert numpy_support.vtk_to_numpy(field.GetArray("frame")).tolist() == [42]
    gravity = numpy_support.vtk_to_numpy(field.GetArray("gravity"))
    np.testing.assert_array_equal(gravity, FIELD_DATA["gravity"])


@pytest.mark.parametrize("compress", [True, False])
@pytest.mark.parametrize("n", [0, 1, 57, 20000])
def test_read_vtp_round_trip(tmp_path: Path, n: int, compress: bool) -> None:
    positions, point_data = _data(n, seed=1)
    path = tmp_path / "frame.vtp"
    write_vtp(path, positions, point_data, FIELD_DATA, compress=compress)
    read_positions, read_point_data, read_field_data = read_vtp(path)

    assert read_positions.dtype == np.float64 and read_positions.shape == (n, 3)
    np.testing.assert_array_equal(read_positions, positions)
    assert read_point_data.keys() == point_data.keys()
    for name, expected in point_data.items():
        assert read_point_data[name].dtype == expected.dtype, name
        assert read_point_data[name].shape == expected.shape, name
        np.testing.assert_array_equal(read_point_data[name], expected)

    assert read_field_data.keys() == FIELD_DATA.keys()
    assert read_field_data["time"] == FIELD_DATA["time"]
    assert isinstance(read_field_data["time"], float)
    assert read_field_data["frame"] == 42 and isinstance(read_field_data["frame"], int)
    assert read_field_data["lamella_version"] == FIELD_DATA["lamella_version"]
    assert read_field_data["units"] == FIELD_DATA["units"]
    np.testing.assert_array_equal(read_field_data["gravity"], FIELD_DATA["gravity"])


def test_normals_are_marked_and_compression_pays(tmp_path: Path) -> None:
    n = 5000
    positions, point_data = _data(n, seed=2)
    point_data["normal"] = positions / np.linalg.norm(positions, axis=1)[:, None]
    point_data["kind"] = np.zeros(n, dtype=np.int32)
    compressed, raw = tmp_path / "a.vtp", tmp_path / "b.vtp"
    write_vtp(compressed, positions, point_data, normals="normal")
    write_vtp(raw, positions, point_data, compress=False)
    normals = _vtk_read(compressed).GetPointData().GetNormals()
    assert normals is not None and normals.GetName() == "normal"
    assert _vtk_read(raw).GetPointData().GetNormals() is None
    sizes = compressed.stat().st_size, raw.stat().st_size
    print(f"\n{n} points, random data: zlib {sizes[0]} B, raw {sizes[1]} B")
    assert sizes[0] < 0.9 * sizes[1]  # the vertex cells and the int columns compress away
    with pytest.raises(ValueError, match="normals"):
        write_vtp(tmp_path / "c.vtp", positions, point_data, normals="thickness")


@pytest.mark.parametrize("compress", [True, False])
def test_data_ending_in_blank_bytes_read_back(tmp_path: Path, compress: bool) -> None:
    """The appended block's last bytes (the points', without vertex cells) may be those of a
    newline or a space; they are data, not the file's layout."""
    blank_endings = 0
    for seed in range(300):  # compressed: the zlib checksum's last byte varies with the data
        positions = np.random.default_rng(seed).random((5, 3))
        positions.view(np.uint8)[-1] = 0x0A  # raw: the last byte is a newline's
        path = tmp_path / "f.vtp"
        write_vtp(path, positions, {}, verts=False, compress=compress)
        data = path.read_bytes()
        last = data[data.rindex(b"\n  </AppendedData>") - 1]
        if last in b" \n":
            blank_endings += 1
            np.testing.assert_array_equal(read_vtp(path)[0], positions)
            assert _vtk_read(path).GetNumberOfPoints() == 5
    assert blank_endings > 0  # the case was met


def _legacy_array(vtk_type: str, name: str, array: np.ndarray, extra: str = "") -> str:
    raw = np.ascontiguousarray(array).tobytes()
    data = base64.b64encode(struct.pack("<Q", len(raw)) + raw).decode("ascii")
    return (f'<DataArray type="{vtk_type}" Name="{name}"{extra} format="binary">{data}'
            "</DataArray>")


def test_reads_the_inline_files_of_earlier_versions(tmp_path: Path) -> None:
    """Run folders written before the appended format (inline base64, uncompressed) still
    resume and render."""
    positions, point_data = _data(7, seed=4)
    thickness, velocity = point_data["thickness"], point_data["velocity"]
    text = (
        '<?xml version="1.0"?><VTKFile type="PolyData" version="1.0" '
        'byte_order="LittleEndian" header_type="UInt64"><PolyData><FieldData>'
        + _legacy_array("Float64", "time", np.array([0.25]),
                        ' NumberOfTuples="1" LamellaKind="scalar"')
        + '</FieldData><Piece NumberOfPoints="7" NumberOfVerts="0" NumberOfPolys="0">'
        "<PointData>" + _legacy_array("Float64", "thickness", thickness)
        + _legacy_array("Float64", "velocity", velocity, ' NumberOfComponents="3"')
        + "</PointData><Points>"
        + _legacy_array("Float64", "Points", positions, ' NumberOfComponents="3"')
        + "</Points></Piece></PolyData></VTKFile>")
    path = tmp_path / "old.vtp"
    path.write_text(text)
    read_positions, data, field = read_vtp(path)
    np.testing.assert_array_equal(read_positions, positions)
    np.testing.assert_array_equal(data["thickness"], thickness)
    np.testing.assert_array_equal(data["velocity"], velocity)
    assert field == {"time": 0.25}


def test_one_element_lists_and_columns_keep_their_shape(tmp_path: Path) -> None:
    path = tmp_path / "frame.vtp"
    column = np.arange(3.0).reshape(3, 1)
    write_vtp(path, np.zeros((3, 3)), {"column": column}, {"names": ["only"], "empty": []})
    _, point_data, field_data = read_vtp(path)
    assert point_data["column"].shape == (3, 1)
    assert field_data["names"] == ["only"]
    assert field_data["empty"] == []


def test_non_native_and_bool_inputs(tmp_path: Path) -> None:
    path = tmp_path / "frame.vtp"
    big_endian = np.arange(4, dtype=">f8") * 0.1
    mask = np.array([True, False, True, True])
    write_vtp(path, np.ones((4, 3), dtype=">f8"), {"be": big_endian, "mask": mask})
    output = _vtk_read(path)
    values = numpy_support.vtk_to_numpy(output.GetPointData().GetArray("be"))
    np.testing.assert_array_equal(values, big_endian)
    _, point_data, _ = read_vtp(path)
    np.testing.assert_array_equal(point_data["be"], big_endian)
    np.testing.assert_array_equal(point_data["mask"], mask.astype(np.uint8))


def test_without_field_data(tmp_path: Path) -> None:
    path = tmp_path / "plain.vtp"
    write_vtp(path, np.zeros((2, 3)), {})
    assert _vtk_read(path).GetNumberOfPoints() == 2
    positions, point_data, field_data = read_vtp(path)
    assert positions.shape == (2, 3) and point_data == {} and field_data == {}


@pytest.mark.parametrize(
    ("positions", "point_data", "field_data", "match"),
    [
        (np.zeros((4, 2)), {}, {}, r"positions.*\(N, 3\)"),
        (np.zeros(12), {}, {}, r"positions.*\(N, 3\)"),
        (np.array([[0.0, np.nan, 0.0]]), {}, {}, r"positions.*not finite"),
        (np.zeros((4, 3)), {"thickness": np.zeros(3)}, {}, r"point_data\['thickness'\].*\(4,\)"),
        (np.zeros((4, 3)), {"velocity": np.zeros((4, 3, 1))}, {}, r"point_data\['velocity'\]"),
        (np.zeros((4, 3)), {"z": np.zeros(4, dtype=complex)}, {}, r"point_data\['z'\].*dtype"),
        (np.zeros((4, 3)), {"": np.zeros(4)}, {}, r"point_data name"),
        (np.zeros((4, 3)), {}, {"bad": {"a": 1}}, r"field_data\['bad'\]"),
        (np.zeros((4, 3)), {}, {"nul": "a\0b"}, r"field_data\['nul'\].*NUL"),
    ],
)
def test_bad_input_names_the_array(
    tmp_path: Path, positions, point_data, field_data, match: str
) -> None:
    path = tmp_path / "bad.vtp"
    with pytest.raises(ValueError, match=match):
        write_vtp(path, positions, point_data, field_data)
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


def test_pvd_collection(tmp_path: Path) -> None:
    entries = []
    (tmp_path / "frames").mkdir()
    for k, time in enumerate([0.0, 1e-5, 2.5e-3]):
        file = f"frames/frame_{k:06d}.vtp"
        write_vtp(tmp_path / file, np.full((k + 1, 3), float(k)), {})
        entries.append((time, file))
    pvd = tmp_path / "film.pvd"
    write_pvd(pvd, entries)

    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    datasets = root.findall("Collection/DataSet")
    assert [(float(d.get("timestep")), d.get("file")) for d in datasets] == entries
    for dataset in datasets:  # the paths resolve against the .pvd's directory
        assert _vtk_read(tmp_path / dataset.get("file")).GetNumberOfPoints() >= 1

    assert read_pvd(pvd) == entries
    write_pvd(pvd, [])
    assert read_pvd(pvd) == []


def test_pvd_bad_entries(tmp_path: Path) -> None:
    pvd = tmp_path / "film.pvd"
    with pytest.raises(ValueError, match=r"film\.pvd.*entries\[1\].*not finite"):
        write_pvd(pvd, [(0.0, "a.vtp"), (float("nan"), "b.vtp")])
    with pytest.raises(ValueError, match=r"entries\[0\].*empty"):
        write_pvd(pvd, [(0.0, "")])
    with pytest.raises(ValueError, match=r"entries\[0\].*pair"):
        write_pvd(pvd, [(0.0,)])
    assert not pvd.exists()


def test_read_rejects_other_files(tmp_path: Path) -> None:
    pvd = tmp_path / "film.pvd"
    write_pvd(pvd, [(0.0, "a.vtp")])
    with pytest.raises(ValueError, match=r"film\.pvd.*PolyData"):
        read_vtp(pvd)
    vtp = tmp_path / "a.vtp"
    write_vtp(vtp, np.zeros((1, 3)), {})
    with pytest.raises(ValueError, match=r"a\.vtp.*Collection"):
        read_pvd(vtp)
    garbage = tmp_path / "garbage.vtp"
    garbage.write_bytes(b"\x00\x01 not xml")
    with pytest.raises(ValueError, match=r"garbage\.vtp"):
        read_vtp(garbage)
