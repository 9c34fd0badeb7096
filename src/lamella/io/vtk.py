"""VTK XML output for ParaView: one ``.vtp`` PolyData file per frame and a ``.pvd`` collection
that lists the frames with their times. Written without the ``vtk`` package.

Every array is ``format="appended"``: its raw little-endian values in one ``<AppendedData
encoding="raw">`` block at the end of the file, each array once, by default compressed with zlib
(``compressor="vtkZLibDataCompressor"``: per array a UInt64 header of the block count, the
block size, the last block's size and each block's compressed size, then the blocks), which
ParaView and ``vtkXMLPolyDataReader`` read; the values keep their dtype (float64 stays Float64,
float32 Float32). ``read_vtp`` also reads the inline ``format="binary"`` files (base64, a UInt64
byte count, uncompressed) of earlier lamella versions. Each
particle is a point and a vertex cell (``<Verts>``), which ParaView draws directly; a file may
also hold polygons (``<Polys>``, e.g. the triangles of ``lamella.mesh.film_mesh``), with or
without the vertex cells: ``write_mesh_vtp`` writes a film mesh so (triangles only).

Field data (one value or list per file, e.g. the time in s or the lamella version) go to
``<FieldData>``: a str or a list of str as a VTK ``String`` array (UTF-8, each value ending in a
NUL byte, which ``vtkXMLPolyDataReader`` reads back as a ``vtkStringArray``), an int as Int64,
a float as Float64 and a 1-D numeric array as its own type. Single values carry the extra
attribute ``LamellaKind="scalar"`` (ignored by VTK) so that ``read_vtp`` gives back a str, int
or float rather than a list or an array of one.

``read_vtp``, ``read_vtp_polys`` and ``read_pvd`` read exactly these files back (for resuming
and ``lamella info``); they are not general VTK readers.

``write_droplets_vtp`` and ``read_droplets_vtp`` write and read a run folder's droplet files
(``frames/droplets_NNNNN.vtp``): one point and vertex cell per droplet at its centre (m), with
the point data ``radius`` (m), ``velocity`` (m/s), ``volume`` (m^3) and ``surfactant_amount``
(mol), and the field ``time`` (s); a file may hold 0 droplets.
"""

from __future__ import annotations

import base64
import binascii
import math
import numbers
import os
import struct
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from lamella._validate import as_array, as_triangles, require_finite
from lamella.io.atomic import atomic_write_bytes

__all__ = ["FieldValue", "read_droplets_vtp", "read_pvd", "read_vtp", "read_vtp_polys",
           "write_droplets_vtp", "write_mesh_vtp", "write_pvd", "write_vtp"]

FieldValue = str | int | float | list[str] | np.ndarray
"""A field-data value as ``read_vtp`` returns it."""

# numpy (kind, itemsize) -> VTK XML type name
_VTK_TYPE = {
    ("f", 4): "Float32",
    ("f", 8): "Float64",
    ("i", 1): "Int8",
    ("i", 2): "Int16",
    ("i", 4): "Int32",
    ("i", 8): "Int64",
    ("u", 1): "UInt8",
    ("u", 2): "UInt16",
    ("u", 4): "UInt32",
    ("u", 8): "UInt64",
}
_NUMPY_TYPE = {name: np.dtype(f"<{kind}{size}") for (kind, size), name in _VTK_TYPE.items()}
_HEADER = {"UInt32": "<I", "UInt64": "<Q"}
_SCALAR = "scalar"
_SCALAR_ATTRIBUTES = f' NumberOfTuples="1" LamellaKind="{_SCALAR}"'


# ----------------------------------------------------------------------------------------------
# writing


def _vtk_type(name: str, array: np.ndarray) -> tuple[str, np.ndarray]:
    """The VTK type name and the little-endian array to write, else ValueError."""
    if array.dtype == np.bool_:
        array = array.astype(np.uint8)
    key = (array.dtype.kind, array.dtype.itemsize)
    if key not in _VTK_TYPE:
        raise ValueError(
            f"{name}: dtype {array.dtype} cannot be written to VTK; use a float, int, uint or "
            "bool array"
        )
    vtk_type = _VTK_TYPE[key]
    return vtk_type, np.ascontiguousarray(array, dtype=_NUMPY_TYPE[vtk_type])


_BLOCK = 1 << 15  # bytes per compressed block (VTK's default)
_LEVEL = 1  # zlib level: most of level 6's gain on float data at a fraction of its time


class _Appended:
    """The ``<AppendedData>`` block being built: each array's bytes (with their header) and
    its offset from the block's start."""

    def __init__(self, compress: bool) -> None:
        self.compress = compress
        self.parts: list[bytes] = []
        self.size = 0

    def add(self, raw: bytes) -> int:
        """Append one array's bytes; returns its offset."""
        if self.compress:
            blocks = [zlib.compress(raw[i:i + _BLOCK], _LEVEL)
                      for i in range(0, len(raw), _BLOCK)]
            head = struct.pack(f"<{3 + len(blocks)}Q", len(blocks), _BLOCK, len(raw) % _BLOCK,
                               *(len(b) for b in blocks))
            data = head + b"".join(blocks)
        else:
            data = struct.pack("<Q", len(raw)) + raw
        offset = self.size
        self.parts.append(data)
        self.size += len(data)
        return offset


def _check_name(kind: str, name: object) -> str:
    if not isinstance(name, str) or not name or not name.isprintable():
        raise ValueError(
            f"{kind} name {name!r}: must be a non-empty string of printable characters"
        )
    return name


def _data_array(
    out: _Appended, indent: str, vtk_type: str, name: str, array: np.ndarray, extra: str = ""
) -> list[str]:
    components = f' NumberOfComponents="{array.shape[1]}"' if array.ndim == 2 else ""
    offset = out.add(array.tobytes())
    return [f'{indent}<DataArray type="{vtk_type}" Name={quoteattr(name)}{components}{extra}'
            f' format="appended" offset="{offset}"/>']


def _string_array(out: _Appended, indent: str, name: str, values: Sequence[str],
                  scalar: bool) -> list[str]:
    for value in values:
        if "\0" in value:
            raise ValueError(f"field_data[{name!r}]: strings cannot contain NUL characters")
    raw = b"".join(value.encode("utf-8") + b"\0" for value in values)
    kind = f' LamellaKind="{_SCALAR}"' if scalar else ""
    offset = out.add(raw)
    return [f'{indent}<Array type="String" Name={quoteattr(name)} NumberOfTuples="{len(values)}"'
            f'{kind} format="appended" offset="{offset}"/>']


def _field_array(out: _Appended, indent: str, name: str, value: object) -> list[str]:
    where = f"field_data[{name!r}]"
    if isinstance(value, str):
        return _string_array(out, indent, name, [value], scalar=True)
    if isinstance(value, numbers.Integral):
        array = np.array([int(value)], dtype="<i8")
        return _data_array(out, indent, "Int64", name, array, _SCALAR_ATTRIBUTES)
    if isinstance(value, numbers.Real):
        array = np.array([float(value)], dtype="<f8")
        return _data_array(out, indent, "Float64", name, array, _SCALAR_ATTRIBUTES)
    if isinstance(value, Sequence) and all(isinstance(item, str) for item in value):
        return _string_array(out, indent, name, list(value), scalar=False)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        array = np.asarray(None)
    if array.ndim != 1 or array.dtype.kind not in "biuf":
        raise ValueError(
            f"{where}: expected a str, an int, a float, a sequence of str or a 1-D numeric "
            f"array, got {type(value).__name__}"
        )
    vtk_type, array = _vtk_type(where, array)
    return _data_array(out, indent, vtk_type, name, array, f' NumberOfTuples="{len(array)}"')


def _polygons(polys: object, n: int) -> np.ndarray:
    """``polys`` as a (P, k) int64 array of vertex indices below n, k >= 3, else ValueError."""
    try:
        array = np.asarray(polys)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"polys: cannot be read as an integer array ({exc})") from None
    if array.ndim != 2 or array.shape[1] < 3:
        raise ValueError(f"polys: expected shape (P, k) with k >= 3, got {array.shape}")
    if array.dtype.kind not in "iu":
        if array.size:
            raise ValueError(f"polys: dtype {array.dtype}; allowed: integer vertex indices")
        array = array.astype(np.int64)
    array = array.astype(np.int64)
    if array.size and (array.min() < 0 or array.max() >= n):
        bad = int(array.min()) if array.min() < 0 else int(array.max())
        raise ValueError(f"polys: vertex index {bad} out of range for {n} points")
    return array


def write_vtp(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    point_data: Mapping[str, np.ndarray],
    field_data: Mapping[str, object] | None = None,
    *,
    polys: np.ndarray | None = None,
    verts: bool = True,
    compress: bool = True,
    normals: str | None = None,
) -> None:
    """Write particles as a VTK XML PolyData file (``.vtp``), atomically.

    Args:
        path: the file to write (replaced atomically if it exists).
        positions: (N, 3) particle positions in m, finite; written as Float64. N may be 0.
        point_data: per-particle arrays, each (N,) or (N, k) (e.g. thickness in m, velocity in
            m/s); float64 is written as Float64 (full precision), float32 as Float32, integers
            as Int8...Int64 / UInt8...UInt64 by dtype, bool as UInt8.
        field_data: per-file values: str, int (Int64), float (Float64), a sequence of str, or a
            1-D numeric array.
        polys: optional (P, k) polygons, k >= 3 vertex indices into ``positions`` each (e.g.
            triangles), written as ``<Polys>`` (Int32 connectivity and offsets, Int64 beyond
            2^31 indices).
        verts: write each particle as a vertex cell (``<Verts>``, the default); with False the
            file's only cells are the polygons.
        compress: zlib-compress the appended arrays (the default); False writes them raw.
        normals: the name of the point data that ParaView takes as the points' normals
            (``<PointData Normals=...>``); it must be a (N, 3) array of ``point_data``.

    Raises:
        ValueError: a shape, length, dtype or name is wrong, a position is not finite or a
            polygon's vertex index is out of range; the message names the array.
        OSError: the file cannot be written.
    """
    try:
        points = np.asarray(positions, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"positions: cannot be read as a float64 array ({exc})") from None
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"positions: expected shape (N, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(points), axis=1))[0])
        raise ValueError(f"positions: not finite (first at particle {bad}: {points[bad]})")
    n = points.shape[0]
    polygons = None if polys is None else _polygons(polys, n)
    n_polys = 0 if polygons is None else polygons.shape[0]
    n_verts = n if verts else 0

    if normals is not None and (normals not in point_data
                                or np.shape(point_data[normals])[1:] != (3,)):
        raise ValueError(f"normals: {normals!r} is not a (N, 3) array of point_data")
    out = _Appended(compress)
    compressor = ' compressor="vtkZLibDataCompressor"' if compress else ""
    lines = [
        '<?xml version="1.0"?>',
        "<!-- written by lamella -->",
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64"'
        f'{compressor}>',
        "  <PolyData>",
    ]
    if field_data:
        lines.append("    <FieldData>")
        for name, value in field_data.items():
            lines += _field_array(out, "      ", _check_name("field_data", name), value)
        lines.append("    </FieldData>")
    lines += [
        f'    <Piece NumberOfPoints="{n}" NumberOfVerts="{n_verts}" NumberOfLines="0"'
        f' NumberOfStrips="0" NumberOfPolys="{n_polys}">',
        "      <PointData>" if normals is None
        else f"      <PointData Normals={quoteattr(normals)}>",
    ]
    for name, value in point_data.items():
        _check_name("point_data", name)
        where = f"point_data[{name!r}]"
        array = np.asarray(value)
        if array.ndim not in (1, 2) or array.shape[0] != n or 0 in array.shape[1:]:
            raise ValueError(
                f"{where}: expected shape ({n},) or ({n}, k) for {n} points, got {array.shape}"
            )
        vtk_type, array = _vtk_type(where, array)
        lines += _data_array(out, "        ", vtk_type, name, array)
    lines += [
        "      </PointData>",
        "      <Points>",
        *_data_array(out, "        ", "Float64", "Points",
                     np.ascontiguousarray(points, dtype="<f8")),
        "      </Points>",
    ]
    if verts:
        lines += [
            "      <Verts>",
            *_data_array(out, "        ", "Int64", "connectivity", np.arange(n, dtype="<i8")),
            *_data_array(out, "        ", "Int64", "offsets", np.arange(1, n + 1, dtype="<i8")),
            "      </Verts>",
        ]
    if polygons is not None:
        size = polygons.shape[1]
        small = max(polygons.size, n) < 2**31  # Int32 indices then (half the bytes)
        index_type, index_dtype = ("Int32", "<i4") if small else ("Int64", "<i8")
        lines += [
            "      <Polys>",
            *_data_array(out, "        ", index_type, "connectivity",
                         np.ascontiguousarray(polygons.ravel(), dtype=index_dtype)),
            *_data_array(out, "        ", index_type, "offsets",
                         np.arange(1, n_polys + 1, dtype=index_dtype) * size),
            "      </Polys>",
        ]
    lines += [
        "    </Piece>",
        "  </PolyData>",
        '  <AppendedData encoding="raw">',
        "   _",
    ]
    tail = b"\n  </AppendedData>\n</VTKFile>\n"
    atomic_write_bytes(path, "\n".join(lines).encode("utf-8") + b"".join(out.parts) + tail)


def write_mesh_vtp(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    triangles: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
    field_data: Mapping[str, object] | None = None,
    normals: str | None = None,
) -> None:
    """Write a triangle mesh as a VTK XML PolyData file (``.vtp``) for ParaView, atomically:
    the triangles as ``<Polys>`` (no vertex cells) and per-vertex ``point_data``; ``normals``
    names the point data ParaView shades with (as ``write_vtp``).

    Args:
        path: the file (replaced atomically if it exists).
        positions: (N, 3) vertex positions, m (Float64).
        triangles: (T, 3) vertex indices (``lamella.mesh.film_mesh``).
        point_data: per-vertex arrays, (N,) or (N, k), e.g. thickness in m (as ``write_vtp``).
        field_data: per-file values (as ``write_vtp``).

    Raises:
        ValueError: a shape, dtype, index or name is wrong (the message names the argument).
        OSError: the file cannot be written.
    """
    points = as_array("positions", positions, ndim=2, width=3)
    require_finite("positions", points)
    tris = as_triangles("triangles", triangles, points.shape[0])
    write_vtp(path, points, point_data or {}, field_data, polys=tris, verts=False,
              normals=normals)


def write_droplets_vtp(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    radii: np.ndarray,
    velocities: np.ndarray,
    volumes: np.ndarray,
    surfactant_amount: np.ndarray,
    time: float,
) -> None:
    """Write one frame's droplets as a ``.vtp`` file, atomically (see the module docstring).

    Args:
        path: the file (replaced atomically if it exists).
        positions: (M, 3) droplet centres, m; M may be 0.
        radii: (M,) sphere radii, m; velocities: (M, 3), m/s; volumes: (M,), m^3;
            surfactant_amount: (M,), mol.
        time: the frame's time, s.

    Raises:
        ValueError: a shape or value is wrong (the message names the array).
        OSError: the file cannot be written.
    """
    write_vtp(path, positions, {"radius": radii, "velocity": velocities, "volume": volumes,
                                "surfactant_amount": surfactant_amount}, {"time": float(time)})


def read_droplets_vtp(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """The droplet centres (M, 3) and radii (M,), m, of a file written by
    ``write_droplets_vtp``.

    Raises:
        ValueError: the file is not such a file, is damaged or has no ``radius`` point data.
        OSError: the file cannot be opened.
    """
    centres, point_data, _ = read_vtp(path)
    if "radius" not in point_data:
        raise ValueError(f"{path}: no 'radius' point data (not a droplets file)")
    return centres, np.asarray(point_data["radius"], dtype=np.float64).reshape(-1)


def write_pvd(
    path: str | os.PathLike[str], entries: Sequence[tuple[float, str | os.PathLike[str]]]
) -> None:
    """Write a ParaView collection (``.pvd``) listing frames with their times, atomically.

    Args:
        path: the ``.pvd`` file.
        entries: (time in s, file) pairs; each file is written as given (with ``/``
            separators), and ParaView resolves a relative one against the ``.pvd``'s directory.

    Raises:
        ValueError: a time is not a finite number or a file name is empty.
        OSError: the file cannot be written.
    """
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="1.0" byte_order="LittleEndian"'
        ' header_type="UInt64">',
        "  <Collection>",
    ]
    for index, entry in enumerate(entries):
        try:
            time, file = entry
            time = float(time)
        except (TypeError, ValueError):
            raise ValueError(
                f"{path}: entries[{index}] = {entry!r} is not a (time in s, file) pair"
            ) from None
        if not math.isfinite(time):
            raise ValueError(f"{path}: entries[{index}]: time {time} s is not finite")
        name = Path(file).as_posix() if str(file) else ""
        if not name or name == ".":
            raise ValueError(f"{path}: entries[{index}]: the file name is empty")
        lines.append(
            f'    <DataSet timestep="{time!r}" group="" part="0" file={quoteattr(name)}/>'
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    atomic_write_bytes(path, "\n".join(lines).encode("utf-8"))


# ----------------------------------------------------------------------------------------------
# reading


@dataclass(frozen=True)
class _Data:
    """Where a file's binary arrays are: the header struct of its ``header_type``, its
    ``<AppendedData>`` bytes (after the ``_``; empty without one) and whether they are
    zlib-compressed."""

    header: str
    appended: bytes = b""
    compressed: bool = False


def _parse(path: Path, file_type: str) -> ET.Element:
    return _parse_with_data(path, file_type)[0]


def _parse_with_data(path: Path, file_type: str) -> tuple[ET.Element, _Data]:
    """The root element (of the given ``type``) and the file's binary data, else ValueError."""
    text = path.read_bytes()
    start = text.find(b"<AppendedData")
    appended = b""
    if start >= 0:
        mark = text.find(b"_", text.find(b">", start))
        end = text.rfind(b"</AppendedData>")
        if mark < 0 or end < mark:
            raise ValueError(f"{path}: <AppendedData> is damaged (no '_' or no end tag)")
        appended = text[mark + 1:end]  # (with the writer's trailing newline: each read is
        # sized by its header, and stripping could cut data that ends in a blank's byte)
        text = text[:start] + b"</VTKFile>"
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not a readable VTK XML file ({exc})") from None
    if root.tag != "VTKFile" or root.get("type") != file_type:
        raise ValueError(
            f"{path}: not a VTK XML {file_type} file (root <{root.tag}> of type "
            f"{root.get('type')!r})"
        )
    header_type = root.get("header_type", "UInt32")
    if header_type not in _HEADER:
        raise ValueError(f"{path}: header_type {header_type!r} is not supported")
    compressor = root.get("compressor")
    if compressor not in (None, "vtkZLibDataCompressor"):
        raise ValueError(f"{path}: compressor {compressor!r} is not supported (only zlib)")
    return root, _Data(_HEADER[header_type], appended, compressor is not None)


def _int_attribute(path: Path, element: ET.Element, name: str, default: int | None = None) -> int:
    text = element.get(name)
    if text is None:
        if default is None:
            raise ValueError(f"{path}: <{element.tag}> has no {name} attribute")
        return default
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise ValueError(f"{path}: <{element.tag}> has {name}={text!r}, not a count")
    return value


def _raw_bytes(path: Path, element: ET.Element, where: str, data: _Data) -> bytes:
    """The data bytes of one array (ascii, inline binary or appended), else ValueError."""
    text = element.text or ""
    data_format = element.get("format", "ascii")
    if data_format == "ascii":
        try:
            values = [int(token) for token in text.split()]
            return bytes(values)
        except ValueError:
            raise ValueError(f"{path}: {where}: bad ascii string data") from None
    size = struct.calcsize(data.header)
    if data_format == "appended":
        offset = _int_attribute(path, element, "offset")
        raw = data.appended[offset:]
        if data.compressed:
            return _decompress(path, where, raw, data.header)
        if len(raw) < size:
            raise ValueError(f"{path}: {where}: the data are shorter than their header")
        (count,) = struct.unpack(data.header, raw[:size])
        if count > len(raw) - size:
            raise ValueError(f"{path}: {where}: the header announces {count} bytes but "
                             f"{len(raw) - size} follow")
        return raw[size:size + count]
    if data_format != "binary":
        raise ValueError(f"{path}: {where}: format {data_format!r} is not supported")
    if data.compressed:
        raise ValueError(f"{path}: {where}: compressed inline data are not supported")
    try:
        raw = base64.b64decode("".join(text.split()), validate=True)
    except (binascii.Error, ValueError) as exc:
        raise ValueError(f"{path}: {where}: bad base64 data ({exc})") from None
    if len(raw) < size:
        raise ValueError(f"{path}: {where}: the data are shorter than their header")
    (count,) = struct.unpack(data.header, raw[:size])
    if count != len(raw) - size:
        raise ValueError(
            f"{path}: {where}: the header announces {count} bytes but {len(raw) - size} follow"
        )
    return raw[size:]


def _decompress(path: Path, where: str, raw: bytes, header: str) -> bytes:
    """One zlib-compressed array (its block header, then the blocks), else ValueError."""
    size = struct.calcsize(header)
    if len(raw) < 3 * size:
        raise ValueError(f"{path}: {where}: the data are shorter than their header")
    kind = header[1]
    blocks, block, last = struct.unpack(f"<3{kind}", raw[:3 * size])
    start = (3 + blocks) * size
    if len(raw) < start:
        raise ValueError(f"{path}: {where}: the data are shorter than their header")
    sizes = struct.unpack(f"<{blocks}{kind}", raw[3 * size:start])
    if start + sum(sizes) > len(raw):
        raise ValueError(f"{path}: {where}: the header announces {sum(sizes)} compressed bytes "
                         f"but {len(raw) - start} follow")
    parts, position = [], start
    for index, length in enumerate(sizes):
        try:
            part = zlib.decompress(raw[position:position + length])
        except zlib.error as exc:
            raise ValueError(f"{path}: {where}: bad compressed data ({exc})") from None
        expected = last if (index == blocks - 1 and last) else block
        if len(part) != expected:
            raise ValueError(f"{path}: {where}: block {index} holds {len(part)} bytes, "
                             f"expected {expected}")
        parts.append(part)
        position += length
    return b"".join(parts)


def _read_array(
    path: Path, element: ET.Element, where: str, header: _Data, tuples: int | None
) -> np.ndarray:
    """A numeric <DataArray> as a native-endian array, (n,) or (n, k) if it has components."""
    vtk_type = element.get("type")
    if vtk_type not in _NUMPY_TYPE:
        raise ValueError(f"{path}: {where}: type {vtk_type!r} is not supported")
    dtype = _NUMPY_TYPE[vtk_type]
    components = _int_attribute(path, element, "NumberOfComponents", 1)
    if components == 0:
        raise ValueError(f"{path}: {where}: NumberOfComponents is 0")
    if element.get("format", "ascii") == "ascii":
        try:
            array = np.array((element.text or "").split(), dtype=dtype)
        except ValueError:
            raise ValueError(f"{path}: {where}: bad ascii data") from None
    else:
        raw = _raw_bytes(path, element, where, header)
        if len(raw) % dtype.itemsize:
            raise ValueError(f"{path}: {where}: {len(raw)} bytes is not a whole number of values")
        array = np.frombuffer(raw, dtype=dtype)
    if tuples is None:
        tuples = _int_attribute(path, element, "NumberOfTuples", array.size // components)
    if array.size != tuples * components:
        raise ValueError(
            f"{path}: {where}: {array.size} values, expected {tuples} x {components}"
        )
    array = array.astype(dtype.newbyteorder("="))
    if "NumberOfComponents" in element.attrib:
        return array.reshape(tuples, components)
    return array


def _read_strings(path: Path, element: ET.Element, where: str, header: _Data) -> list[str]:
    raw = _raw_bytes(path, element, where, header)
    if raw and not raw.endswith(b"\0"):
        raise ValueError(f"{path}: {where}: the last string is not NUL-terminated")
    try:
        values = [part.decode("utf-8") for part in raw.split(b"\0")[:-1]]
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: {where}: not UTF-8 ({exc})") from None
    tuples = _int_attribute(path, element, "NumberOfTuples", len(values))
    if len(values) != tuples:
        raise ValueError(f"{path}: {where}: {len(values)} strings, expected {tuples}")
    return values


def read_vtp(
    path: str | os.PathLike[str],
) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, FieldValue]]:
    """Read a ``.vtp`` file written by ``write_vtp``.

    Returns:
        positions (N, 3) float64 in m, the point data by name ((N,) or (N, k), in the dtype
        written), and the field data by name (str, int or float for single values, list[str]
        or a 1-D array otherwise).

    Raises:
        ValueError: the file is not such a file or is damaged (truncated, bad base64, wrong
            sizes); the message names the file.
        OSError: the file cannot be opened.
    """
    file = Path(path)
    root, header = _parse_with_data(file, "PolyData")
    if root.get("byte_order", "LittleEndian") != "LittleEndian":
        raise ValueError(f"{file}: byte_order {root.get('byte_order')!r} is not supported")
    polydata = root.find("PolyData")
    if polydata is None:
        raise ValueError(f"{file}: no <PolyData> element")
    pieces = polydata.findall("Piece")
    if len(pieces) != 1:
        raise ValueError(f"{file}: {len(pieces)} <Piece> elements, expected exactly 1")
    piece = pieces[0]
    n = _int_attribute(file, piece, "NumberOfPoints")

    points_element = piece.find("Points/DataArray")
    if points_element is None:
        raise ValueError(f"{file}: no <Points> array")
    positions = _read_array(file, points_element, "Points", header, n)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"{file}: Points: expected 3 components, got shape {positions.shape}")
    positions = positions.astype(np.float64)

    point_data: dict[str, np.ndarray] = {}
    for element in piece.findall("PointData/DataArray"):
        name = element.get("Name", "")
        point_data[name] = _read_array(file, element, f"point data {name!r}", header, n)

    field_data: dict[str, FieldValue] = {}
    field_element = polydata.find("FieldData")
    for element in field_element if field_element is not None else []:
        name = element.get("Name", "")
        where = f"field data {name!r}"
        scalar = element.get("LamellaKind") == _SCALAR
        value: FieldValue
        if element.get("type") == "String":
            strings = _read_strings(file, element, where, header)
            value = strings[0] if scalar and len(strings) == 1 else strings
        else:
            array = _read_array(file, element, where, header, None)
            if scalar and array.shape == (1,):
                value = array[0].item()
            else:
                value = array
        field_data[name] = value
    return positions, point_data, field_data


def read_vtp_polys(path: str | os.PathLike[str]) -> np.ndarray:
    """The polygons (``<Polys>``) of a ``.vtp`` file written by ``write_vtp``.

    Returns:
        (P, k) int64 vertex indices; shape (0, 3) when the file has no polygons.

    Raises:
        ValueError: the file is not such a file or is damaged, its polygons do not all have
            the same number of vertices, or an index is out of range; the message names the
            file.
        OSError: the file cannot be opened.
    """
    file = Path(path)
    root, header = _parse_with_data(file, "PolyData")
    pieces = root.findall("PolyData/Piece")
    if len(pieces) != 1:
        raise ValueError(f"{file}: {len(pieces)} <Piece> elements, expected exactly 1")
    piece = pieces[0]
    n = _int_attribute(file, piece, "NumberOfPoints")
    count = _int_attribute(file, piece, "NumberOfPolys", 0)
    element = piece.find("Polys")
    if element is None or count == 0:
        return np.zeros((0, 3), dtype=np.int64)
    arrays = {array.get("Name"): array for array in element.findall("DataArray")}
    if "connectivity" not in arrays or "offsets" not in arrays:
        raise ValueError(f"{file}: <Polys> lacks its connectivity or offsets array")
    connectivity = _read_array(file, arrays["connectivity"], "Polys connectivity", header,
                               None).astype(np.int64)
    offsets = _read_array(file, arrays["offsets"], "Polys offsets", header,
                          count).astype(np.int64)
    sizes = np.diff(np.concatenate([[0], offsets]))
    if offsets[-1] != connectivity.size or sizes.min() < 3 or np.any(sizes != sizes[0]):
        raise ValueError(
            f"{file}: Polys: the offsets do not split the {connectivity.size} indices into "
            "polygons of one size >= 3"
        )
    if connectivity.min() < 0 or connectivity.max() >= n:
        raise ValueError(f"{file}: Polys: a vertex index is out of range for {n} points")
    return connectivity.reshape(count, int(sizes[0]))


def read_pvd(path: str | os.PathLike[str]) -> list[tuple[float, str]]:
    """Read a ``.pvd`` collection: the (time in s, file as written) pairs, in file order.

    Raises:
        ValueError: the file is not a VTK collection or a data set lacks its time or file.
        OSError: the file cannot be opened.
    """
    file = Path(path)
    root = _parse(file, "Collection")
    collection = root.find("Collection")
    if collection is None:
        raise ValueError(f"{file}: no <Collection> element")
    entries: list[tuple[float, str]] = []
    for index, element in enumerate(collection.findall("DataSet")):
        name = element.get("file")
        timestep = element.get("timestep")
        if not name or timestep is None:
            raise ValueError(f"{file}: <DataSet> {index} lacks its file or timestep attribute")
        try:
            time = float(timestep)
        except ValueError:
            raise ValueError(
                f"{file}: <DataSet> {index}: timestep {timestep!r} is not a number"
            ) from None
        entries.append((time, name))
    return entries
