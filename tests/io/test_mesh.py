"""Film meshes (``lamella.mesh``): topology on the samplers' films, and the VTK, PLY and USD
files (``lamella.io.vtk.write_mesh_vtp``, ``lamella.io.ply``, ``lamella.io.usd.add_usd_mesh``)
read back by VTK, a small PLY parser and pxr."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lamella import sample
from lamella.io.ply import write_ply
from lamella.io.usd import add_usd_mesh
from lamella.io.vtk import read_vtp, read_vtp_polys, write_mesh_vtp
from lamella.mesh import film_mesh, mesh_boundary_edges, mesh_topology
from lamella.state import FilmState, ParticleFlag
from lamella.surface import SUPPORT_FACTOR


def _mesh(state: FilmState) -> np.ndarray:
    return film_mesh(state.positions, state.normals, SUPPORT_FACTOR * state.nominal_spacing)


def _face_normals(state: FilmState, triangles: np.ndarray) -> np.ndarray:
    p = state.positions[triangles]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def _assert_sheet(state: FilmState, triangles: np.ndarray) -> dict[str, int]:
    """Every particle used, one component, edge- and vertex-manifold, consistently oriented
    along the particle normals, no edge longer than the support radius."""
    topology = mesh_topology(triangles, state.count)
    assert topology["unused_vertices"] == 0
    assert topology["vertices"] == state.count
    assert topology["components"] == 1
    assert topology["non_manifold_edges"] == 0
    assert topology["non_manifold_vertices"] == 0
    assert topology["misoriented_edges"] == 0
    assert triangles.dtype == np.int64 and triangles.shape[1] == 3
    dots = np.einsum("tij,tj->ti", state.normals[triangles], _face_normals(state, triangles))
    assert dots.min() > 0.0
    p = state.positions[triangles]
    edges = np.linalg.norm(p - p[:, [1, 2, 0]], axis=2)
    assert edges.max() <= SUPPORT_FACTOR * state.nominal_spacing
    return topology


def _boundary_cycles(boundary: np.ndarray) -> list[list[int]]:
    """The boundary edges as head-to-tail cycles (each vertex has one outgoing edge)."""
    following = dict(boundary.tolist())
    assert len(following) == len(boundary), "a boundary vertex has two outgoing edges"
    cycles, seen = [], set()
    for start in sorted(following):
        if start in seen:
            continue
        cycle = [start]
        while following[cycle[-1]] != start:
            cycle.append(following[cycle[-1]])
            assert len(cycle) <= len(boundary)
        seen.update(cycle)
        cycles.append(cycle)
    return cycles


def test_hemisphere_is_one_open_sheet_bounded_by_the_rim() -> None:
    state = sample.hemisphere(0.01, 5e-4)
    triangles = _mesh(state)
    topology = _assert_sheet(state, triangles)
    assert topology["boundary_loops"] == 1
    assert topology["euler_characteristic"] == 1

    rim = np.flatnonzero(state.has_flag(ParticleFlag.RIM))
    boundary = mesh_boundary_edges(triangles)
    assert len(boundary) == topology["boundary_edges"] == len(rim)
    (cycle,) = _boundary_cycles(boundary)
    assert sorted(cycle) == rim.tolist()
    # the loop runs around the wire: consecutive rim particles, counter-clockwise about +z
    # seen from outside the hemisphere (the normals' side), i.e. clockwise from above
    angle = np.arctan2(state.positions[cycle, 1], state.positions[cycle, 0])
    step = np.diff(np.unwrap(np.concatenate([angle, angle[:1]])))
    assert np.allclose(step, step[0]) and abs(step.sum()) == pytest.approx(2 * math.pi)


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_sphere_is_closed(jitter: float) -> None:
    state = sample.sphere(0.01, 5e-4, jitter=jitter)
    triangles = _mesh(state)
    topology = _assert_sheet(state, triangles)
    assert topology["boundary_edges"] == 0
    assert topology["boundary_loops"] == 0
    assert topology["euler_characteristic"] == 2
    assert topology["faces"] == 2 * state.count - 4
    assert len(mesh_boundary_edges(triangles)) == 0
    # outward: the enclosed volume from the divergence theorem is positive and close to 4/3 pi R^3
    p = state.positions[triangles]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    assert volume == pytest.approx(4.0 / 3.0 * math.pi * 0.01**3, rel=2e-2)


def test_ellipsoid_is_closed() -> None:
    state = sample.ellipsoid((0.01, 0.007, 0.005), 6e-4, jitter=0.2)
    topology = _assert_sheet(state, _mesh(state))
    assert topology["boundary_edges"] == 0
    assert topology["euler_characteristic"] == 2


@pytest.mark.parametrize(
    ("state", "rims", "euler"),
    [
        (sample.disk(0.01, 5e-4), 1, 1),
        (sample.disk(0.01, 5e-4, jitter=0.3), 1, 1),
        (sample.square(0.01, 5e-4), 1, 1),  # exactly cocircular lattice quads
        (sample.catenoid(0.01, 0.01, 5e-4), 2, 0),
        (sample.catenoid(0.01, 0.012, 7e-4, jitter=0.3), 2, 0),
    ],
    ids=["disk", "disk-jitter", "square", "catenoid", "catenoid-jitter"],
)
def test_open_films(state: FilmState, rims: int, euler: int) -> None:
    triangles = _mesh(state)
    topology = _assert_sheet(state, triangles)
    assert topology["boundary_loops"] == rims
    assert topology["euler_characteristic"] == euler
    cycles = _boundary_cycles(mesh_boundary_edges(triangles))
    assert len(cycles) == rims
    rim = np.flatnonzero(state.has_flag(ParticleFlag.RIM))
    assert sorted(v for cycle in cycles for v in cycle) == rim.tolist()


def test_deterministic_and_sorted() -> None:
    state = sample.sphere(0.01, 1e-3, jitter=0.3)
    first = _mesh(state)
    np.testing.assert_array_equal(first, _mesh(state))
    assert np.all(first[:, 0] < first[:, 1]) and np.all(first[:, 0] < first[:, 2])
    order = np.lexsort((first[:, 2], first[:, 1], first[:, 0]))
    np.testing.assert_array_equal(order, np.arange(len(first)))


def test_small_inputs() -> None:
    points = np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0]])
    up = np.tile([0.0, 0.0, 2.0], (3, 1))  # normalised inside
    np.testing.assert_array_equal(film_mesh(points, up, 2e-3), [[0, 1, 2]])
    np.testing.assert_array_equal(film_mesh(points, -up, 2e-3), [[0, 2, 1]])
    assert film_mesh(points, up, 5e-4).shape == (0, 3)  # edges longer than the radius
    assert film_mesh(points[:2], up[:2], 2e-3).shape == (0, 3)
    # a small domed cap of four triangles stays open (its 4-edge rim is not a hole)
    rim = np.column_stack([np.cos(np.arange(4) * math.pi / 2), np.sin(np.arange(4) * math.pi / 2),
                           np.zeros(4)])
    cap = film_mesh(np.vstack([[0.0, 0.0, 0.1], rim]), np.tile([0.0, 0.0, 1.0], (5, 1)), 2.0)
    np.testing.assert_array_equal(cap, [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])
    topology = mesh_topology(np.zeros((0, 3), dtype=int), 4)
    assert topology["faces"] == 0 and topology["unused_vertices"] == 4
    assert topology["euler_characteristic"] == 0


def test_topology_counts_defects() -> None:
    # a fan of three triangles around vertex 0, the last one flipped: both traverse the edge
    # (0, 3) as 3 -> 0; vertex 5 is in no triangle
    triangles = np.array([[0, 1, 2], [0, 2, 3], [0, 4, 3]])
    topology = mesh_topology(triangles, 6)
    assert topology["misoriented_edges"] == 1
    assert topology["non_manifold_edges"] == 0
    assert topology["unused_vertices"] == 1
    assert topology["euler_characteristic"] == 5 - 7 + 3
    triangles = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert mesh_topology(triangles, 5)["non_manifold_edges"] == 1
    # two triangles touching at one vertex: one component, a non-manifold vertex
    triangles = np.array([[0, 1, 2], [0, 3, 4]])
    topology = mesh_topology(triangles, 5)
    assert topology["non_manifold_vertices"] == 1
    assert topology["components"] == 1 and topology["boundary_edges"] == 6
    np.testing.assert_array_equal(mesh_boundary_edges([[0, 1, 2]]), [[0, 1], [1, 2], [2, 0]])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: film_mesh(np.zeros((4, 2)), np.zeros((4, 3)), 1.0), r"positions"),
        (lambda: film_mesh(np.zeros((4, 3)), np.ones((3, 3)), 1.0), r"normals.*\(4, 3\)"),
        (lambda: film_mesh(np.zeros((4, 3)), np.zeros((4, 3)), 1.0), r"normals.*zero"),
        (lambda: film_mesh(np.zeros((4, 3)), np.ones((4, 3)), -1.0), r"support_radius"),
        (lambda: film_mesh(np.zeros((4, 3)), np.ones((4, 3)), 1.0, min_votes=4), r"min_votes"),
        (lambda: film_mesh(np.full((4, 3), np.nan), np.ones((4, 3)), 1.0), r"positions.*finite"),
        (lambda: mesh_topology([[0, 1, 5]], 3), r"triangles.*5.*3 vertices"),
        (lambda: mesh_topology([[0, 1]], 3), r"triangles.*\(T, 3\)"),
        (lambda: mesh_topology([[0, 1, 1]], 3), r"triangles.*repeats"),
        (lambda: mesh_topology([[0, 1, 2]], -1), r"n_vertices"),
    ],
)
def test_bad_arguments_are_named(call, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()


# ----------------------------------------------------------------------------------------------
# files


@pytest.fixture(scope="module")
def bubble() -> tuple[FilmState, np.ndarray, np.ndarray]:
    state = sample.sphere(0.01, 1e-3, jitter=0.2)
    thickness = 5e-7 * (1.0 + state.positions[:, 2] / 0.01)  # m
    return state, _mesh(state), thickness


def test_vtp_mesh_read_by_vtk(tmp_path: Path, bubble) -> None:
    vtk = pytest.importorskip("vtk")
    from vtk.util import numpy_support

    state, triangles, thickness = bubble
    path = tmp_path / "mesh.vtp"
    write_mesh_vtp(path, state.positions, triangles,
                   {"thickness": thickness, "normal": state.normals}, {"time": 0.5})
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0
    output = reader.GetOutput()
    assert output.GetNumberOfPoints() == state.count
    assert output.GetNumberOfCells() == output.GetNumberOfPolys() == len(triangles)
    assert output.GetNumberOfVerts() == 0
    polys = output.GetPolys()
    connectivity = numpy_support.vtk_to_numpy(polys.GetConnectivityArray())
    offsets = numpy_support.vtk_to_numpy(polys.GetOffsetsArray())
    np.testing.assert_array_equal(connectivity, triangles.ravel())
    np.testing.assert_array_equal(offsets, 3 * np.arange(len(triangles) + 1))
    values = numpy_support.vtk_to_numpy(output.GetPointData().GetArray("thickness"))
    np.testing.assert_array_equal(values, thickness)
    points = numpy_support.vtk_to_numpy(output.GetPoints().GetData())
    np.testing.assert_array_equal(points, state.positions)

    np.testing.assert_array_equal(read_vtp_polys(path), triangles)
    positions, point_data, field_data = read_vtp(path)
    np.testing.assert_array_equal(positions, state.positions)
    np.testing.assert_array_equal(point_data["thickness"], thickness)
    assert field_data == {"time": 0.5}


def test_particle_vtp_keeps_its_vertex_cells(tmp_path: Path, bubble) -> None:
    vtk = pytest.importorskip("vtk")
    state, triangles, _ = bubble
    from lamella.io.vtk import write_vtp

    path = tmp_path / "both.vtp"
    write_vtp(path, state.positions, {}, polys=triangles)
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    output = reader.GetOutput()
    assert output.GetNumberOfVerts() == state.count
    assert output.GetNumberOfPolys() == len(triangles)
    np.testing.assert_array_equal(read_vtp_polys(path), triangles)
    write_vtp(path, state.positions, {})
    assert read_vtp_polys(path).shape == (0, 3)
    with pytest.raises(ValueError, match=r"polys.*out of range"):
        write_vtp(path, state.positions[:3], {}, polys=triangles)


def _read_ply(path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """A minimal reader of the binary little-endian PLY files ``write_ply`` writes."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    assert header[:2] == ["ply", "format binary_little_endian 1.0"]
    n_vertices = n_faces = 0
    names: list[str] = []
    for line in header:
        words = line.split()
        if words[:2] == ["element", "vertex"]:
            n_vertices = int(words[2])
        elif words[:2] == ["element", "face"]:
            n_faces = int(words[2])
        elif words[:2] == ["property", "float"]:
            names.append(words[2])
        elif words[:1] == ["property"]:
            assert words == ["property", "list", "uchar", "int", "vertex_indices"]
    vertex = np.dtype([(name, "<f4") for name in names])
    vertices = np.frombuffer(data, vertex, n_vertices, end)
    face = np.dtype([("count", "u1"), ("index", "<i4", (3,))])
    faces = np.frombuffer(data, face, n_faces, end + vertex.itemsize * n_vertices)
    assert end + vertex.itemsize * n_vertices + face.itemsize * n_faces == len(data)
    assert np.all(faces["count"] == 3)
    return names, vertices, faces["index"]


def test_ply_read_back(tmp_path: Path, bubble) -> None:
    state, triangles, thickness = bubble
    path = tmp_path / "mesh.ply"
    write_ply(path, state.positions, triangles, {"thickness": thickness}, normals=state.normals)
    names, vertices, faces = _read_ply(path)
    assert names == ["x", "y", "z", "nx", "ny", "nz", "thickness"]
    np.testing.assert_array_equal(faces, triangles)
    for k, name in enumerate("xyz"):
        np.testing.assert_array_equal(vertices[name], state.positions[:, k].astype(np.float32))
    np.testing.assert_array_equal(vertices["thickness"], thickness.astype(np.float32))
    np.testing.assert_allclose(vertices["nz"], state.normals[:, 2], atol=1e-7)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.ply"]

    vtk = pytest.importorskip("vtk")
    reader = vtk.vtkPLYReader()
    reader.SetFileName(str(path))
    reader.Update()
    output = reader.GetOutput()
    assert output.GetNumberOfPoints() == state.count
    assert output.GetNumberOfPolys() == len(triangles)


@pytest.mark.parametrize(
    ("scalars", "match"),
    [
        ({"x": np.zeros(3)}, r"scalars\['x'\].*reserved"),
        ({"bad name": np.zeros(3)}, r"scalars\['bad name'\].*name"),
        ({"h": np.zeros(2)}, r"scalars\['h'\].*\(3,\)"),
        ({"h": np.array([0.0, np.inf, 0.0])}, r"scalars\['h'\].*finite"),
    ],
)
def test_ply_bad_scalars(tmp_path: Path, scalars: dict, match: str) -> None:
    path = tmp_path / "bad.ply"
    with pytest.raises(ValueError, match=match):
        write_ply(path, np.eye(3), [[0, 1, 2]], scalars)
    assert list(tmp_path.iterdir()) == []


def test_usd_mesh_read_back_with_pxr(tmp_path: Path, bubble) -> None:
    from pxr import Usd, UsdGeom

    from lamella.io.usd import SURFACE_PATH, UsdPointsWriter, read_usd_frames

    state, triangles, thickness = bubble
    path = tmp_path / "film.usdc"
    writer = UsdPointsWriter(path, 24.0)
    widths = np.full(state.count, 1e-4)
    for frame in range(3):
        writer.add_frame(frame, state.positions, state.normals, state.velocities, widths)
    for frame in (1, 2):
        writer.add_mesh(frame, state.positions * (1 + 0.1 * frame), triangles,
                        {"thickness": thickness * frame}, normals=state.normals)
    assert writer.mesh_frames() == [1, 2]
    writer.save()

    stage = Usd.Stage.Open(str(path))
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(SURFACE_PATH))
    assert mesh
    assert mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none
    assert mesh.GetPointsAttr().Get(0) is None  # blocked before the first mesh frame
    for frame in (1, 2):
        np.testing.assert_array_equal(np.array(mesh.GetFaceVertexCountsAttr().Get(frame)),
                                      np.full(len(triangles), 3))
        np.testing.assert_array_equal(np.array(mesh.GetFaceVertexIndicesAttr().Get(frame)),
                                      triangles.ravel())
        np.testing.assert_array_equal(
            np.array(mesh.GetPointsAttr().Get(frame)),
            (state.positions * (1 + 0.1 * frame)).astype(np.float32))
        primvar = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("thickness")
        assert primvar.GetInterpolation() == UsdGeom.Tokens.vertex
        np.testing.assert_array_equal(np.array(primvar.Get(frame)),
                                      (thickness * frame).astype(np.float32))
        extent = np.array(mesh.GetExtentAttr().Get(frame))
        assert np.all(extent[0] <= mesh.GetPointsAttr().Get(frame))
    assert sorted(read_usd_frames(path)) == [0, 1, 2]  # the particles are untouched

    # a path: the file is resumed, the mesh kept and a frame added
    add_usd_mesh(path, 3, state.positions, triangles, {"thickness": thickness})
    resumed = UsdPointsWriter(path, 24.0, resume=True)
    assert resumed.mesh_frames() == [1, 2, 3]
    new = tmp_path / "new.usda"
    with pytest.raises(ValueError, match="frames_per_second"):
        add_usd_mesh(new, 0, state.positions, triangles)
    add_usd_mesh(new, 0, state.positions, triangles, frames_per_second=30.0)
    assert UsdPointsWriter(new, 30.0, resume=True).mesh_frames() == [0]


def test_usd_mesh_bad_input(tmp_path: Path) -> None:
    from lamella.io.usd import UsdPointsWriter

    writer = UsdPointsWriter(tmp_path / "film.usdc", 24.0)
    points = np.eye(3)
    with pytest.raises(ValueError, match=r"triangles.*out of range"):
        writer.add_mesh(0, points, [[0, 1, 3]])
    with pytest.raises(ValueError, match=r"triangles.*\(T, 3\)"):
        writer.add_mesh(0, points, [[0, 1]])
    with pytest.raises(ValueError, match=r"primvars\['points'\].*reserved.*Mesh"):
        writer.add_mesh(0, points, [[0, 1, 2]], {"points": np.zeros(3)})
    with pytest.raises(ValueError, match=r"frame"):
        writer.add_mesh(0.5, points, [[0, 1, 2]])
    assert writer.mesh is None
    writer.add_mesh(0, points, [[0, 1, 2]], {"h": np.zeros(3)})
    with pytest.raises(ValueError, match=r"primvars\['h'\].*float\[\].*int\[\]"):
        writer.add_mesh(1, points, [[0, 1, 2]], {"h": np.zeros(3, dtype=int)})
