"""PLY output: a film's triangle mesh (``lamella.mesh.film_mesh``) as one binary little-endian
``.ply`` file (Blender, MeshLab), written atomically; positions in m."""

from __future__ import annotations

import os
import re
from collections.abc import Mapping

import numpy as np

from lamella._validate import as_array, as_triangles, require_finite, unit_normals
from lamella.io.atomic import atomic_write_bytes

__all__ = ["write_ply"]

_PLY_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-.]*")
_PLY_RESERVED = ("x", "y", "z", "nx", "ny", "nz")


def write_ply(
    path: str | os.PathLike[str],
    positions: np.ndarray,
    triangles: np.ndarray,
    scalars: Mapping[str, np.ndarray] | None = None,
    *,
    normals: np.ndarray | None = None,
) -> None:
    """Write a triangle mesh as a binary little-endian PLY file (Blender, MeshLab), atomically.

    Each vertex has the float (float32) properties x, y, z (m), then nx, ny, nz when
    ``normals`` are given, then one float property per scalar, in the order given; each face
    is a ``list uchar int vertex_indices`` of 3 indices.

    Args:
        path: the file (replaced atomically if it exists).
        positions: (N, 3) vertex positions, m.
        triangles: (T, 3) vertex indices, counter-clockwise seen from the front.
        scalars: per-vertex (N,) values by property name (letters, digits, _, -, .; not
            starting with a digit; not x, y, z, nx, ny, nz), e.g. ``{"thickness": h}`` in m.
        normals: optional (N, 3) vertex normals (normalised here).

    Raises:
        ValueError: a shape, value, index or name is wrong (the message names the argument).
        OSError: the file cannot be written.
    """
    points = as_array("positions", positions, ndim=2, width=3)
    require_finite("positions", points)
    n = points.shape[0]
    tris = as_triangles("triangles", triangles, n)
    columns: list[tuple[str, np.ndarray]] = [(name, points[:, k]) for k, name in
                                             enumerate("xyz")]
    if normals is not None:
        normal = as_array("normals", normals, ndim=2, width=3, count=n)
        require_finite("normals", normal)
        normal = unit_normals("normals", normal)
        columns += [(name, normal[:, k]) for k, name in enumerate(("nx", "ny", "nz"))]
    for name, values in (scalars or {}).items():
        where = f"scalars[{name!r}]"
        if not isinstance(name, str) or not _PLY_NAME.fullmatch(name):
            raise ValueError(
                f"{where}: the name must be letters, digits, _, - or . (not starting with a "
                "digit)"
            )
        if name in _PLY_RESERVED:
            raise ValueError(f"{where}: the name is reserved for the vertex position or normal")
        array = as_array(where, values, ndim=1, count=n)
        require_finite(where, array)
        columns.append((name, array))
    single = np.empty(n, dtype=[(name, "<f4") for name, _ in columns])
    with np.errstate(over="ignore"):
        for k, (name, values) in enumerate(columns):
            single[name] = values
            if not np.all(np.isfinite(single[name])):
                where = "positions" if k < 3 else (
                    "normals" if name in _PLY_RESERVED else f"scalars[{name!r}]")
                raise ValueError(f"{where}: values that are not finite in float32")
    if n > np.iinfo(np.int32).max:
        raise ValueError(f"positions: {n} vertices; a PLY int index holds at most 2^31 - 1")
    faces = np.empty(tris.shape[0], dtype=[("count", "u1"), ("index", "<i4", (3,))])
    faces["count"] = 3
    faces["index"] = tris
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment written by lamella (positions in m)",
        f"element vertex {n}",
        *[f"property float {name}" for name, _ in columns],
        f"element face {tris.shape[0]}",
        "property list uchar int vertex_indices",
        "end_header",
        "",
    ]
    data = "\n".join(header).encode("ascii") + single.tobytes() + faces.tobytes()
    atomic_write_bytes(path, data)
