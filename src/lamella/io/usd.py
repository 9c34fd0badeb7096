"""USD output: one time-sampled ``.usdc`` file holding a particle film as ``UsdGeom.Points``.

The stage has up axis Z and metersPerUnit 1 (positions in m), one ``Points`` prim at
``/film/particles`` (``/film`` is the default prim), and time code = frame number, with
``timeCodesPerSecond`` = ``framesPerSecond`` = the output frame rate. Every frame authors time
samples of ``points``, ``normals``, ``velocities`` (m/s), ``widths`` (diameters, m), ``extent``
and one vertex-interpolated primvar per extra array; the particle count may change from frame
to frame. A primvar missing from a frame is blocked at that time, so that no stale array of
the wrong length is held over. USD stores 32-bit floats, so values round to float32.

Optionally (``add_mesh``) the stage also holds a triangle mesh of the film, a ``UsdGeom.Mesh``
at ``/film/surface`` with time samples of ``points``, ``faceVertexCounts``,
``faceVertexIndices``, ``extent``, optional vertex ``normals`` and vertex primvars; its vertices
need not be the particles of the same frame (usually they are). It is double-sided, right-handed
(counter-clockwise triangles face their normal) and not subdivided. A mesh created after
particle frames were written is blocked at those earlier frames; a frame without a mesh shows
the mesh of the nearest earlier frame that has one (USD holds samples).

Optionally (``add_droplets``) the stage also holds the droplets (liquid that left the film), a
second ``UsdGeom.Points`` at ``/film/droplets`` with time samples of ``points``, ``velocities``
(m/s), ``widths`` (diameters 2 r, m), ``extent`` and vertex primvars (e.g. ``volume`` in m^3);
its point count differs from the particles' and may be 0. A droplets prim created after
particle frames were written is blocked at those earlier frames.

Two layouts:

- one file (the default): the stage lives in memory and ``save`` rewrites the whole file
  atomically (a reader never sees a half-written file, and a crash leaves the last saved
  version). Memory and the cost of a save grow with every frame: for small files.
- per-frame layers (``clip_dir``, what a run folder uses): each ``save`` writes the frames
  authored since the last one to their own layers ``{clip_dir}/{stem}_NNNNN.usdc`` (each a
  complete USD file of that frame alone), then the small top-level file at ``path``, which
  holds the prims, the attribute declarations and USD value clips (``clips`` on ``/film``,
  one clip per frame, active from its frame on) that reference those layers, and the clip
  manifest ``{clip_dir}/{stem}_manifest.usda`` (the animated attributes, so that a reader need
  not open every layer to find them). Memory stays flat over a run and a save costs one frame.
  Readers (usdview, Houdini, Blender, ``Usd.Stage.Open``) see the same prims, attributes and
  time samples as in one file; the differences: a value is held, not interpolated, between
  frames, and a prim or primvar not authored at a frame is blocked at that frame (also the
  mesh). Every file is written atomically, each layer before the top-level file that refers to
  it, so a reader or a crash sees only complete frames. On resume the writer keeps the frames
  whose layers are intact (``frames``; the caller rebuilds the others), also from a top-level
  file that is missing or damaged, and converts a one-file ``path`` to layers.

A write that fails (a full disk) raises ``OSError`` (``errno.ENOSPC`` for a full disk) naming
the file, never pxr's ``Tf.ErrorException``.
"""

from __future__ import annotations

import errno
import math
import numbers
import os
import re
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom, Vt

from lamella.io.atomic import atomic_path

__all__ = ["DROPLETS_PATH", "PARTICLES_PATH", "SURFACE_PATH", "UsdPointsWriter",
           "add_usd_mesh", "clip_layer_name", "read_usd_frames"]

PARTICLES_PATH = "/film/particles"
"""The prim path of the particles in every file lamella writes."""

SURFACE_PATH = "/film/surface"
"""The prim path of the film's triangle mesh (``UsdPointsWriter.add_mesh``)."""

DROPLETS_PATH = "/film/droplets"
MATERIAL_PATH = "/film/soap_film"
"""A ``UsdPreviewSurface`` bound to the particles and the mesh: their ``displayColor`` (the
film's interference colour face on) as diffuse colour, mostly transparent (opacity 0.2),
smooth, IOR 1.33. UsdPreviewSurface has no thin-film interference: a viewport shows the colour
the film has face on; ``lamella render --engine cycles`` renders the thin film itself."""
SOAP_FILM_OPACITY = 0.2
"""The prim path of the droplets (``UsdPointsWriter.add_droplets``)."""

_SUFFIXES = (".usdc", ".usd", ".usda")
_RESERVED = ("points", "normals", "velocities", "widths")
_MESH_RESERVED = ("points", "normals", "faceVertexCounts", "faceVertexIndices")
_DROPLET_RESERVED = ("points", "velocities", "widths")

# (numpy kind, components) -> (USD value type, Vt array class)
_FLOAT_TYPES = {
    1: (Sdf.ValueTypeNames.FloatArray, Vt.FloatArray),
    2: (Sdf.ValueTypeNames.Float2Array, Vt.Vec2fArray),
    3: (Sdf.ValueTypeNames.Float3Array, Vt.Vec3fArray),
    4: (Sdf.ValueTypeNames.Float4Array, Vt.Vec4fArray),
}
_INT_TYPES = {
    1: (Sdf.ValueTypeNames.IntArray, Vt.IntArray),
    2: (Sdf.ValueTypeNames.Int2Array, Vt.Vec2iArray),
    3: (Sdf.ValueTypeNames.Int3Array, Vt.Vec3iArray),
    4: (Sdf.ValueTypeNames.Int4Array, Vt.Vec4iArray),
}
_INT32 = np.iinfo(np.int32)


def _check_suffix(path: Path) -> None:
    if path.suffix.lower() not in _SUFFIXES:
        raise ValueError(
            f"{path}: a USD file must end in {', '.join(_SUFFIXES)} (USD picks the format "
            "from the extension)"
        )


def _open_layer(path: Path) -> Sdf.Layer:
    """The file as an anonymous layer (not cached by path, so a rewritten file is re-read)."""
    if not path.is_file():
        raise ValueError(f"{path}: cannot read, the file does not exist")
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(path))
    except Tf.ErrorException as exc:
        message = " ".join(str(exc).split())
        raise ValueError(f"{path}: not a readable USD file ({message})") from None
    if layer is None:
        raise ValueError(f"{path}: not a readable USD file")
    return layer


def _particles(path: Path, stage: Usd.Stage) -> UsdGeom.Points:
    prim = stage.GetPrimAtPath(PARTICLES_PATH)
    if not prim or not prim.IsA(UsdGeom.Points):
        raise ValueError(f"{path}: no UsdGeom.Points prim at {PARTICLES_PATH}")
    return UsdGeom.Points(prim)


def _vectors(name: str, value: object, count: int | None) -> np.ndarray:
    """(N, 3) finite float32, else ValueError naming the argument."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as a float array ({exc})") from None
    expected = f"({'N' if count is None else count}, 3)"
    if array.ndim != 2 or array.shape[1] != 3 or (count is not None and len(array) != count):
        raise ValueError(f"{name}: expected shape {expected}, got {array.shape}")
    single = array.astype(np.float32)
    if not np.all(np.isfinite(single)):
        raise ValueError(f"{name}: contains values that are not finite in float32")
    return np.ascontiguousarray(single)


def _widths(value: object, count: int) -> np.ndarray:
    """(count,) finite float32 diameters >= 0, else ValueError naming ``widths``."""
    try:
        width = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"widths: cannot be read as a float array ({exc})") from None
    if width.shape != (count,):
        raise ValueError(f"widths: expected shape ({count},), got {width.shape}")
    width = width.astype(np.float32)
    if not np.all(np.isfinite(width)) or np.any(width < 0.0):
        raise ValueError("widths: must be finite and >= 0 (diameters in m)")
    return width


def _time_code(frame: object) -> Usd.TimeCode:
    """The time code of frame number ``frame`` (an int), else ValueError naming ``frame``."""
    if not isinstance(frame, numbers.Integral) or isinstance(frame, bool):
        raise ValueError(f"frame: must be an int, got {frame!r}")
    return Usd.TimeCode(float(frame))


def _check_types(api: UsdGeom.PrimvarsAPI, values: list) -> None:
    """ValueError if a primvar the file holds already has another type than this frame's."""
    for name, type_name, _ in values:
        primvar = api.GetPrimvar(name)
        if primvar and primvar.GetTypeName() != type_name:
            raise ValueError(
                f"primvars[{name!r}]: the file holds it as {primvar.GetTypeName()}, "
                f"this frame gives {type_name}"
            )


def _set_primvars(api: UsdGeom.PrimvarsAPI, values: list, time: Usd.TimeCode,
                  earlier: list[float]) -> None:
    """Author the primvars at ``time``; a new one is blocked at the ``earlier`` time codes (USD
    would hold its first sample back to them), one not given is blocked at ``time``."""
    given = set()
    for name, type_name, value in values:
        primvar = api.GetPrimvar(name)
        if not primvar:
            primvar = api.CreatePrimvar(name, type_name, UsdGeom.Tokens.vertex)
            for t in earlier:
                primvar.GetAttr().Set(Sdf.ValueBlock(), t)
        primvar.Set(value, time)
        given.add(name)
    for primvar in api.GetPrimvars():
        if primvar.GetPrimvarName() not in given and primvar.GetAttr().GetNumTimeSamples():
            primvar.GetAttr().Set(Sdf.ValueBlock(), time)


def _triangles(value: object, count: int) -> np.ndarray:
    """(T, 3) int32 vertex indices below ``count``, else ValueError naming ``triangles``."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"triangles: cannot be read as an integer array ({exc})") from None
    if array.size == 0:
        array = np.zeros((0, 3), dtype=np.int64) if array.ndim != 2 else array
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"triangles: expected shape (T, 3), got {array.shape}")
    if array.size and array.dtype.kind not in "iu":
        raise ValueError(f"triangles: dtype {array.dtype}; allowed: integer vertex indices")
    array = array.astype(np.int64)
    if array.size and (array.min() < 0 or array.max() >= count):
        bad = int(array.min()) if array.min() < 0 else int(array.max())
        raise ValueError(f"triangles: vertex index {bad} out of range for {count} positions")
    return np.ascontiguousarray(array, dtype=np.int32)


_MANIFEST_SUFFIX = "_manifest.usda"
_CLIP_FRAME = re.compile(r"_(\d{5,})\.usdc$")
_FULL_DISK = 64 * 1024  # bytes free below which a failed write counts as a full disk


def clip_layer_name(stem: str, frame: int) -> str:
    """The file name of frame ``frame``'s layer of the top-level file ``{stem}.usdc``:
    ``{stem}_NNNNN.usdc``."""
    return f"{stem}_{frame:05d}.usdc"


def _write_error(path: Path, detail: str) -> OSError:
    """The OSError of a USD write to ``path`` that failed with pxr's ``detail``: ENOSPC when
    the disk is full, else EIO; one line."""
    lines = [part.strip() for part in detail.replace("\t", "\n").split("\n") if part.strip()]
    reasons = [line.rsplit(" : ", 1)[-1].strip("'") for line in lines]
    full = any("No space left" in r or "ENOSPC" in r for r in reasons)
    if not full:
        try:
            full = shutil.disk_usage(path.parent).free < _FULL_DISK
        except OSError:
            pass
    if full:
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    reason = reasons[0] if reasons else "USD reported no reason"
    return OSError(errno.EIO, f"USD could not write the file ({reason})", str(path))


def _export(layer: Sdf.Layer, path: Path) -> None:
    """Write ``layer`` to ``path`` atomically; OSError (never Tf.ErrorException) on failure."""
    with atomic_path(path, suffix=path.suffix) as temporary:
        try:
            written = layer.Export(str(temporary))
        except Tf.ErrorException as exc:
            raise _write_error(path, str(exc)) from None
        if not written:
            raise _write_error(path, "")


def _sampled_properties(layer: Sdf.Layer) -> list[Sdf.Path]:
    """The property paths of ``layer`` that hold time samples."""
    found: list[Sdf.Path] = []

    def visit(path: Sdf.Path) -> None:
        if path.IsPropertyPath() and layer.GetNumTimeSamplesForPath(path):
            found.append(path)

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return found


def _clear_samples(layer: Sdf.Layer, paths: Iterable[Sdf.Path]) -> None:
    for path in paths:
        spec = layer.GetAttributeAtPath(path)
        if spec:
            spec.ClearInfo("timeSamples")


def _copy_missing(target: Sdf.Layer, source: Sdf.Layer, under: Sdf.Path | None = None) -> None:
    """Copy the prims and attributes of ``source`` (under the prim ``under``, or all) that
    ``target`` lacks into ``target``, with their time samples."""
    paths: list[Sdf.Path] = []
    source.Traverse(under or Sdf.Path.absoluteRootPath,
                    lambda path: paths.append(path) if path.IsPrimPath()
                    or path.IsPropertyPath() else None)
    for path in sorted(paths, key=lambda p: p.pathElementCount):
        if target.GetObjectAtPath(path) or not target.GetObjectAtPath(path.GetParentPath()):
            continue
        Sdf.CopySpec(source, path, target, path)


def _merge_declarations(target: Sdf.Layer, source: Sdf.Layer) -> None:
    """Copy the prims and attributes of ``source`` that ``target`` lacks (without their time
    samples) into ``target``, which holds no time samples."""
    _copy_missing(target, source)
    _clear_samples(target, _sampled_properties(target))


def _keep_other_prims(clip: Sdf.Layer, saved: Sdf.Layer, time: float) -> None:
    """Add to frame layer ``clip`` the prims of the frame's ``saved`` layer that ``clip`` does
    not author at ``time`` (a mesh added to a frame keeps the frame's particles)."""
    for prim in (PARTICLES_PATH, SURFACE_PATH, DROPLETS_PATH):
        prim_path = Sdf.Path(prim)
        points = prim_path.AppendProperty("points")
        if (time in clip.ListTimeSamplesForPath(points)
                or time not in saved.ListTimeSamplesForPath(points)):
            continue
        _copy_missing(clip, saved, prim_path)
        for path in _sampled_properties(saved):
            if (path.GetPrimPath() == prim_path and time in saved.ListTimeSamplesForPath(path)
                    and time not in clip.ListTimeSamplesForPath(path)):
                clip.SetTimeSample(path, time, saved.QueryTimeSample(path, time))


def _clip_frames(path: Path, layer: Sdf.Layer) -> dict[int, str] | None:
    """frame -> asset path of the per-frame layers the top-level ``layer`` refers to (its
    ``clips`` on ``/film``), or None when it has none (a one-file layout)."""
    prim = layer.GetPrimAtPath("/film")
    clips = prim.GetInfo("clips") if prim else None
    clip = clips.get("default") if isinstance(clips, dict) else None
    if not clip or "assetPaths" not in clip:
        return None
    assets = [a.path for a in clip["assetPaths"]]
    frames: dict[int, str] = {}
    for time, index in clip.get("active", []):
        if not (float(time).is_integer() and float(index).is_integer()
                and 0 <= int(index) < len(assets)):
            raise ValueError(f"{path}: clip entry ({time}, {index}) is not a frame of its "
                             f"{len(assets)} layers")
        frames[int(time)] = assets[int(index)]
    return frames


def _read_clip(path: Path, frame: int) -> tuple[Sdf.Layer, bool] | None:
    """The per-frame layer at ``path`` and whether it holds a mesh, or None when it is missing,
    unreadable or does not hold frame ``frame``'s particles."""
    if not path.is_file():
        return None
    try:
        layer = _open_layer(path)
    except ValueError:
        return None
    if float(frame) not in layer.ListTimeSamplesForPath(Sdf.Path(PARTICLES_PATH + ".points")):
        return None
    mesh_path = Sdf.Path(SURFACE_PATH + ".points")
    mesh = (float(frame) in layer.ListTimeSamplesForPath(mesh_path)
            and not isinstance(layer.QueryTimeSample(mesh_path, float(frame)), Sdf.ValueBlock))
    return layer, mesh


class UsdPointsWriter:
    """Collects particle frames in a USD stage and saves them to one ``.usdc`` file, or with
    ``clip_dir`` to one layer per frame and a small top-level file (the module docstring).

    Args:
        path: the file (``.usdc``; ``.usd`` and ``.usda`` work too).
        frames_per_second: output frames per second (1/s), stored as the stage's
            ``timeCodesPerSecond`` and ``framesPerSecond``; frame k plays at k / fps s.
        resume: open the existing file at ``path`` and keep its time samples (for a resumed
            run); its frame rate must equal ``frames_per_second``. A top-level file with
            per-frame layers is continued in that layout (``clip_dir`` read from it if not
            given).
        clip_dir: the folder of the per-frame layers (None: one file). With ``resume`` the
            writer keeps the frames whose layers are intact, also when ``path`` is missing or
            damaged (then ``frames`` may be fewer than were written, or none), and converts a
            one-file ``path`` to per-frame layers.

    Raises:
        ValueError: bad frame rate or extension; with ``resume``, the file is missing (one
            file only), unreadable (one file only), has no particles prim or another frame
            rate.

    Attributes:
        mesh: the ``UsdGeom.Mesh`` at ``SURFACE_PATH`` once ``add_mesh`` made it (or the file
            resumed had one), else None.
        droplets: the ``UsdGeom.Points`` at ``DROPLETS_PATH`` once ``add_droplets`` made it (or
            the file resumed had one), else None.
        clip_dir: the per-frame layers' folder, or None for one file.
    """

    def __init__(
        self, path: str | os.PathLike[str], frames_per_second: float, resume: bool = False,
        *, clip_dir: str | os.PathLike[str] | None = None,
    ) -> None:
        self.path = Path(path)
        _check_suffix(self.path)
        fps = float(frames_per_second)
        if not math.isfinite(fps) or fps <= 0.0:
            raise ValueError(f"frames_per_second: must be finite and > 0, got {frames_per_second}")
        self.frames_per_second = fps
        self.clip_dir = None if clip_dir is None else Path(clip_dir)
        self._clips: dict[int, str] = {}  # frame -> asset path of its layer (saved frames)
        self._mesh_saved: set[int] = set()
        self._animated: dict[str, str] = {}  # property path -> type name (the manifest)
        self._manifest_written: dict[str, str] | None = None
        source = None
        if resume:
            source = self._resume_source()
        if source is None:
            self.stage = Usd.Stage.CreateInMemory()
            UsdGeom.SetStageUpAxis(self.stage, UsdGeom.Tokens.z)
            UsdGeom.SetStageMetersPerUnit(self.stage, 1.0)
            self.stage.SetTimeCodesPerSecond(fps)
            self.stage.SetFramesPerSecond(fps)
            root = UsdGeom.Xform.Define(self.stage, "/film")
            self.stage.SetDefaultPrim(root.GetPrim())
            self.points = UsdGeom.Points.Define(self.stage, PARTICLES_PATH)
            self.points.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
            self.points.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
            _bind_soap_film(self.stage, self.points.GetPrim())
        else:
            self.stage = Usd.Stage.Open(source)
            self.points = _particles(self.path, self.stage)
            stored = self.stage.GetTimeCodesPerSecond()
            if not math.isclose(stored, fps, rel_tol=1e-12):
                raise ValueError(
                    f"{self.path}: cannot resume at {fps} frames/s, the file has "
                    f"timeCodesPerSecond = {stored}"
                )
        self._primvars = UsdGeom.PrimvarsAPI(self.points)
        surface = self.stage.GetPrimAtPath(SURFACE_PATH)
        self.mesh: UsdGeom.Mesh | None = (
            UsdGeom.Mesh(surface) if surface and surface.IsA(UsdGeom.Mesh) else None
        )
        drops = self.stage.GetPrimAtPath(DROPLETS_PATH)
        self.droplets: UsdGeom.Points | None = (
            UsdGeom.Points(drops) if drops and drops.IsA(UsdGeom.Points) else None
        )

    # -- resume -----------------------------------------------------------------------------

    def _resume_source(self) -> Sdf.Layer | None:
        """The in-memory layer to continue from (the declarations and, for one file, the time
        samples), or None to start empty (per-frame layers, nothing intact)."""
        if self.clip_dir is None:
            source = _open_layer(self.path)  # ValueError: missing or unreadable
            clips = _clip_frames(self.path, source)
            if clips is None:
                layer = Sdf.Layer.CreateAnonymous(".usda")
                layer.TransferContent(source)  # detach from the file, which save() replaces
                return layer
            first = next(iter(clips.values()), f"frames/{clip_layer_name(self.path.stem, 0)}")
            self.clip_dir = (self.path.parent / first).parent
        try:
            top = _open_layer(self.path) if self.path.is_file() else None
        except ValueError:
            top = None  # damaged: rebuilt from the per-frame layers
        if top is not None and not top.GetPrimAtPath(PARTICLES_PATH):
            top = None
        try:
            clips = _clip_frames(self.path, top) if top is not None else None
        except ValueError:
            top = clips = None  # a clip list that is not lamella's: rebuilt as if missing
        if top is not None and clips is None:
            return self._convert(top)
        layer = Sdf.Layer.CreateAnonymous(".usda")
        if top is not None:
            layer.TransferContent(top)
            layer.GetPrimAtPath("/film").ClearInfo("clips")
            _clear_samples(layer, _sampled_properties(layer))
        else:
            clips = {}
            for file in sorted(self.clip_dir.glob(f"{self.path.stem}_*.usdc")):
                match = _CLIP_FRAME.search(file.name)
                if match and file.name == clip_layer_name(self.path.stem, int(match[1])):
                    clips[int(match[1])] = os.path.relpath(file, self.path.parent)
        for frame, asset in sorted(clips.items()):
            found = _read_clip(self.path.parent / asset, frame)
            if found is None:
                continue  # missing or damaged: the caller rebuilds it
            clip, mesh = found
            if top is None:
                if layer.GetPrimAtPath(PARTICLES_PATH) is None:
                    layer.TransferContent(clip)
                    _clear_samples(layer, _sampled_properties(layer))
                else:
                    _merge_declarations(layer, clip)
            self._note_clip(frame, Path(asset).as_posix(), clip, mesh)
        if layer.GetPrimAtPath(PARTICLES_PATH) is None:
            return None
        return layer

    def _note_clip(self, frame: int, asset: str, clip: Sdf.Layer, mesh: bool) -> None:
        """Register frame ``frame``'s layer ``clip`` (at ``asset``) as saved."""
        self._clips[frame] = asset
        if mesh:
            self._mesh_saved.add(frame)
        else:
            self._mesh_saved.discard(frame)
        for path in _sampled_properties(clip):
            self._animated[str(path)] = str(clip.GetAttributeAtPath(path).typeName)

    def _convert(self, old: Sdf.Layer) -> Sdf.Layer:
        """A one-file ``old`` (the layout before per-frame layers) written out as per-frame
        layers; returns the declarations."""
        layer = Sdf.Layer.CreateAnonymous(".usda")
        layer.TransferContent(old)
        sampled = _sampled_properties(layer)
        _clear_samples(layer, sampled)
        times = {path: set(old.ListTimeSamplesForPath(path)) for path in sampled}
        self.clip_dir.mkdir(parents=True, exist_ok=True)
        for time in old.ListTimeSamplesForPath(Sdf.Path(PARTICLES_PATH + ".points")):
            clip = Sdf.Layer.CreateAnonymous(".usdc")
            clip.TransferContent(layer)
            for path in sampled:
                if time in times[path]:
                    clip.SetTimeSample(path, time, old.QueryTimeSample(path, time))
            self._write_clip(int(time), clip)
        return layer

    def keep_frames(self, frames: Iterable[int]) -> None:
        """Forget the saved frames not in ``frames`` (per-frame layers: the next ``save``
        rewrites the top-level file without them; their layers stay until overwritten)."""
        keep = set(frames)
        self._clips = {f: a for f, a in self._clips.items() if f in keep}
        self._mesh_saved &= keep

    def add_frame(
        self,
        frame: int,
        positions: np.ndarray,
        normals: np.ndarray,
        velocities: np.ndarray,
        widths: np.ndarray,
        primvars: dict[str, np.ndarray] | None = None,
        ids: np.ndarray | None = None,
    ) -> None:
        """Author the time samples of one frame at time code ``frame``.

        Args:
            frame: the frame number (an int); an existing frame is overwritten.
            positions: (N, 3) positions in m.
            normals: (N, 3) unit normals.
            velocities: (N, 3) velocities in m/s.
            widths: (N,) point diameters in m, >= 0.
            primvars: extra per-particle arrays by name, each (N,) or (N, k) with k <= 4:
                float -> float[] / float{k}[], int, uint or bool -> int[] / int{k}[] (values
                must fit in int32). Names must be USD identifiers and not one of points,
                normals, velocities, widths.
            ids: (N,) integer identities of the particles (``UsdGeomPoints.ids``, int64: what
                Houdini and Blender match points across frames by), or None.

        Raises:
            ValueError: a shape, value, type or name is wrong (the message names it).
        """
        time = _time_code(frame)
        points = _vectors("positions", positions, None)
        n = len(points)
        normal = _vectors("normals", normals, n)
        velocity = _vectors("velocities", velocities, n)
        width = _widths(widths, n)
        values = [self._primvar_value(name, array, n) for name, array in (primvars or {}).items()]
        _check_types(self._primvars, values)
        earlier = [t for t in self.points.GetPointsAttr().GetTimeSamples() if t != time.GetValue()]

        point_array = Vt.Vec3fArray.FromNumpy(points)
        width_array = Vt.FloatArray.FromNumpy(width)
        self.points.CreatePointsAttr().Set(point_array, time)
        self.points.CreateNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(normal), time)
        self.points.CreateVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(velocity), time)
        self.points.CreateWidthsAttr().Set(width_array, time)
        if ids is not None:
            identity = np.ascontiguousarray(ids, dtype=np.int64).reshape(-1)
            if identity.shape != (n,):
                raise ValueError(f"ids: shape {np.shape(ids)}; allowed: ({n},)")
            self.points.CreateIdsAttr().Set(Vt.Int64Array.FromNumpy(identity), time)
        elif self.points.GetIdsAttr().GetNumTimeSamples():
            self.points.GetIdsAttr().Set(Sdf.ValueBlock(), time)
        extent = UsdGeom.Points.ComputeExtent(point_array, width_array)
        self.points.CreateExtentAttr().Set(extent, time)
        _set_primvars(self._primvars, values, time, earlier)
        self._extend_range(frame)

    def _extend_range(self, frame: int) -> None:
        start, end = float(frame), float(frame)
        if self.stage.HasAuthoredTimeCodeRange():
            start = min(start, self.stage.GetStartTimeCode())
            end = max(end, self.stage.GetEndTimeCode())
        self.stage.SetStartTimeCode(start)
        self.stage.SetEndTimeCode(end)

    def add_mesh(
        self,
        frame: int,
        positions: np.ndarray,
        triangles: np.ndarray,
        primvars: dict[str, np.ndarray] | None = None,
        normals: np.ndarray | None = None,
    ) -> None:
        """Author the film's triangle mesh at time code ``frame`` (``UsdGeom.Mesh`` at
        ``SURFACE_PATH``, created on first use).

        Args:
            frame: the frame number (an int); an existing mesh frame is overwritten.
            positions: (V, 3) vertex positions in m.
            triangles: (T, 3) vertex indices into ``positions``, counter-clockwise seen from
                the front (the normals' side).
            primvars: per-vertex arrays by name, each (V,) or (V, k) with k <= 4, typed as in
                ``add_frame``; names must be USD identifiers and not one of points, normals,
                faceVertexCounts, faceVertexIndices.
            normals: optional (V, 3) vertex normals (for smooth shading).

        Raises:
            ValueError: a shape, value, type, index or name is wrong (the message names it).
        """
        time = _time_code(frame)
        points = _vectors("positions", positions, None)
        n = len(points)
        faces = _triangles(triangles, n)
        normal = None if normals is None else _vectors("normals", normals, n)
        values = [self._primvar_value(name, array, n, _MESH_RESERVED, "Mesh")
                  for name, array in (primvars or {}).items()]
        mesh = self.mesh
        if mesh is not None:
            api = UsdGeom.PrimvarsAPI(mesh)
            _check_types(api, values)
            earlier = [t for t in mesh.GetPointsAttr().GetTimeSamples() if t != time.GetValue()]
        else:
            mesh = UsdGeom.Mesh.Define(self.stage, SURFACE_PATH)
            mesh.CreateSubdivisionSchemeAttr().Set(UsdGeom.Tokens.none)
            mesh.CreateDoubleSidedAttr().Set(True)
            mesh.CreateOrientationAttr().Set(UsdGeom.Tokens.rightHanded)
            mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
            _bind_soap_film(self.stage, mesh.GetPrim())
            earlier = [t for t in self.points.GetPointsAttr().GetTimeSamples()
                       if t != time.GetValue()]
            for t in earlier:  # USD would hold the first mesh back to the earlier frames
                for attribute in (mesh.CreatePointsAttr(), mesh.CreateFaceVertexCountsAttr(),
                                  mesh.CreateFaceVertexIndicesAttr(), mesh.CreateExtentAttr()):
                    attribute.Set(Sdf.ValueBlock(), t)
            self.mesh = mesh
            api = UsdGeom.PrimvarsAPI(mesh)

        point_array = Vt.Vec3fArray.FromNumpy(points)
        mesh.CreatePointsAttr().Set(point_array, time)
        mesh.CreateFaceVertexCountsAttr().Set(
            Vt.IntArray.FromNumpy(np.full(len(faces), 3, dtype=np.int32)), time)
        mesh.CreateFaceVertexIndicesAttr().Set(Vt.IntArray.FromNumpy(faces.ravel()), time)
        mesh.CreateExtentAttr().Set(UsdGeom.PointBased.ComputeExtent(point_array), time)
        if normal is not None:
            mesh.CreateNormalsAttr().Set(Vt.Vec3fArray.FromNumpy(normal), time)
        elif mesh.GetNormalsAttr().GetNumTimeSamples():
            mesh.GetNormalsAttr().Set(Sdf.ValueBlock(), time)
        _set_primvars(api, values, time, earlier)
        self._extend_range(frame)

    def add_droplets(
        self,
        frame: int,
        positions: np.ndarray,
        velocities: np.ndarray,
        radii: np.ndarray,
        primvars: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Author the droplets at time code ``frame`` (``UsdGeom.Points`` at ``DROPLETS_PATH``,
        created on first use; ``widths`` = 2 x ``radii``).

        Args:
            frame: the frame number (an int); an existing droplets frame is overwritten.
            positions: (M, 3) droplet centres in m; M may be 0 (no droplets at this frame).
            velocities: (M, 3) velocities in m/s.
            radii: (M,) sphere radii in m, >= 0.
            primvars: per-droplet arrays by name, each (M,) or (M, k) with k <= 4, typed as in
                ``add_frame``; names must be USD identifiers and not one of points,
                velocities, widths.

        Raises:
            ValueError: a shape, value, type or name is wrong (the message names it).
        """
        time = _time_code(frame)
        points = _vectors("positions", positions, None)
        m = len(points)
        velocity = _vectors("velocities", velocities, m)
        try:
            radius = np.asarray(radii, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"radii: cannot be read as a float array ({exc})") from None
        if radius.shape != (m,) or not np.all(np.isfinite(radius)) or np.any(radius < 0.0):
            raise ValueError(f"radii: expected ({m},) finite values >= 0 m, got shape "
                             f"{radius.shape}")
        width = _widths(2.0 * radius, m)
        values = [self._primvar_value(name, array, m, _DROPLET_RESERVED)
                  for name, array in (primvars or {}).items()]
        drops = self.droplets
        if drops is not None:
            _check_types(UsdGeom.PrimvarsAPI(drops), values)
            earlier = [t for t in drops.GetPointsAttr().GetTimeSamples() if t != time.GetValue()]
        else:
            drops = UsdGeom.Points.Define(self.stage, DROPLETS_PATH)
            drops.SetWidthsInterpolation(UsdGeom.Tokens.vertex)
            earlier = [t for t in self.points.GetPointsAttr().GetTimeSamples()
                       if t != time.GetValue()]
            for t in earlier:  # USD would hold the first droplets back to the earlier frames
                for attribute in (drops.CreatePointsAttr(), drops.CreateVelocitiesAttr(),
                                  drops.CreateWidthsAttr(), drops.CreateExtentAttr()):
                    attribute.Set(Sdf.ValueBlock(), t)
            self.droplets = drops
        point_array = Vt.Vec3fArray.FromNumpy(points)
        width_array = Vt.FloatArray.FromNumpy(width)
        drops.CreatePointsAttr().Set(point_array, time)
        drops.CreateVelocitiesAttr().Set(Vt.Vec3fArray.FromNumpy(velocity), time)
        drops.CreateWidthsAttr().Set(width_array, time)
        extent = UsdGeom.Points.ComputeExtent(point_array, width_array)
        drops.CreateExtentAttr().Set(extent, time)
        _set_primvars(UsdGeom.PrimvarsAPI(drops), values, time, earlier)
        self._extend_range(frame)

    def mesh_frames(self) -> list[int]:
        """The frame numbers at which a mesh is authored (not blocked), sorted."""
        pending: set[int] = set()
        if self.mesh is not None:
            attribute = self.mesh.GetPointsAttr()
            pending = {int(t) for t in attribute.GetTimeSamples() if attribute.Get(t) is not None}
        return sorted(pending | self._mesh_saved)

    @staticmethod
    def _primvar_value(
        name: str, value: object, n: int, reserved: tuple[str, ...] = _RESERVED,
        prim: str = "Points",
    ) -> tuple[str, Sdf.ValueTypeName, object]:
        where = f"primvars[{name!r}]"
        if not isinstance(name, str) or not Tf.IsValidIdentifier(name):
            raise ValueError(
                f"{where}: the name must be a USD identifier (letters, digits, _; not starting "
                "with a digit)"
            )
        if name in reserved:
            raise ValueError(f"{where}: the name is reserved for the {prim} attribute {name}")
        array = np.asarray(value)
        if array.ndim not in (1, 2) or len(array) != n:
            raise ValueError(f"{where}: expected shape ({n},) or ({n}, k), got {array.shape}")
        components = 1 if array.ndim == 1 else array.shape[1]
        if array.dtype.kind == "f":
            table, dtype = _FLOAT_TYPES, np.float32
        elif array.dtype.kind in "biu":
            table, dtype = _INT_TYPES, np.int32
            if array.size and (array.min() < _INT32.min or array.max() > _INT32.max):
                raise ValueError(f"{where}: integer values do not fit in int32")
        else:
            raise ValueError(f"{where}: dtype {array.dtype} is not a float, int or bool type")
        if components not in table:
            raise ValueError(f"{where}: {components} components; USD primvars take 1 to 4")
        type_name, vt_class = table[components]
        if name == "displayColor" and array.dtype.kind == "f" and components == 3:
            type_name = Sdf.ValueTypeNames.Color3fArray  # the standard display colour
        data = np.ascontiguousarray(array, dtype=dtype)
        return name, type_name, vt_class.FromNumpy(data)

    def frames(self) -> list[int]:
        """The frame numbers authored so far (including those kept on resume), sorted."""
        pending = {int(t) for t in self.points.GetPointsAttr().GetTimeSamples()}
        return sorted(pending | set(self._clips))

    def save(self) -> None:
        """Write the stage to ``path`` atomically (one file), or the frames authored since the
        last save to their layers and then the top-level file (per-frame layers).

        Raises:
            OSError: a file cannot be written (``errno.ENOSPC``: the disk is full); the files
                written before stay complete.
        """
        if self.clip_dir is None:
            _export(self.stage.GetRootLayer(), self.path)
            return
        layer = self.stage.GetRootLayer()
        sampled = _sampled_properties(layer)
        times = sorted({t for path in sampled for t in layer.ListTimeSamplesForPath(path)})
        if times:
            self.clip_dir.mkdir(parents=True, exist_ok=True)
        for time in times:
            clip = Sdf.Layer.CreateAnonymous(".usdc")
            clip.TransferContent(layer)
            if len(times) > 1:
                for path in sampled:
                    for other in clip.ListTimeSamplesForPath(path):
                        if other != time:
                            clip.EraseTimeSample(path, other)
            if int(time) in self._clips:  # a frame saved before: keep what is not replaced
                try:
                    _keep_other_prims(clip, _open_layer(self.path.parent
                                                        / self._clips[int(time)]), time)
                except ValueError:
                    pass  # its layer is gone or damaged: the frame is what is given now
            self._write_clip(int(time), clip)
        _clear_samples(layer, sampled)
        self._write_top()

    def _write_clip(self, frame: int, clip: Sdf.Layer) -> None:
        file = self.clip_dir / clip_layer_name(self.path.stem, frame)
        _export(clip, file)
        mesh = Sdf.Path(SURFACE_PATH + ".points")
        has_mesh = (float(frame) in clip.ListTimeSamplesForPath(mesh)
                    and not isinstance(clip.QueryTimeSample(mesh, float(frame)), Sdf.ValueBlock))
        self._note_clip(frame, Path(os.path.relpath(file, self.path.parent)).as_posix(), clip,
                        has_mesh)

    def _write_top(self) -> None:
        """The manifest (when the animated attributes changed) and the top-level file."""
        manifest = self.clip_dir / f"{self.path.stem}{_MANIFEST_SUFFIX}"
        if self._animated != self._manifest_written or not manifest.is_file():
            layer = Sdf.Layer.CreateAnonymous(".usda")
            for name, type_name in sorted(self._animated.items()):
                path = Sdf.Path(name)
                prim = Sdf.CreatePrimInLayer(layer, path.GetPrimPath())
                Sdf.AttributeSpec(prim, path.name, Sdf.ValueTypeNames.Find(type_name))
            self.clip_dir.mkdir(parents=True, exist_ok=True)
            _export(layer, manifest)
            self._manifest_written = dict(self._animated)
        top = Sdf.Layer.CreateAnonymous(".usdc")
        top.TransferContent(self.stage.GetRootLayer())
        frames = sorted(self._clips)
        if frames:
            top.startTimeCode, top.endTimeCode = float(frames[0]), float(frames[-1])
            assets = [self._clips[f] for f in frames]
            top.GetPrimAtPath("/film").SetInfo("clips", {"default": {
                "assetPaths": Sdf.AssetPathArray([Sdf.AssetPath(a) for a in assets]),
                "primPath": "/film",
                "active": Vt.Vec2dArray([(float(f), float(k)) for k, f in enumerate(frames)]),
                "times": Vt.Vec2dArray([(float(f), float(f)) for f in frames]),
                "manifestAssetPath": Sdf.AssetPath(
                    Path(os.path.relpath(manifest, self.path.parent)).as_posix()),
            }})
        _export(top, self.path)


def _bind_soap_film(stage: Usd.Stage, prim: Usd.Prim) -> None:
    """Bind the soap-film preview material (``MATERIAL_PATH``, defined on first use) to
    ``prim``."""
    from pxr import UsdShade

    material = UsdShade.Material.Get(stage, MATERIAL_PATH)
    if not material:
        material = UsdShade.Material.Define(stage, MATERIAL_PATH)
        shader = UsdShade.Shader.Define(stage, f"{MATERIAL_PATH}/surface")
        shader.CreateIdAttr("UsdPreviewSurface")
        reader = UsdShade.Shader.Define(stage, f"{MATERIAL_PATH}/display_color")
        reader.CreateIdAttr("UsdPrimvarReader_float3")
        reader.CreateInput("varname", Sdf.ValueTypeNames.String).Set("displayColor")
        reader.CreateOutput("result", Sdf.ValueTypeNames.Float3)
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(
            reader.ConnectableAPI(), "result")
        shader.CreateInput("opacity", Sdf.ValueTypeNames.Float).Set(SOAP_FILM_OPACITY)
        shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.05)
        shader.CreateInput("ior", Sdf.ValueTypeNames.Float).Set(1.33)
        material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(material)


def add_usd_mesh(
    target: UsdPointsWriter | str | os.PathLike[str],
    frame: int,
    positions: np.ndarray,
    triangles: np.ndarray,
    primvars: Mapping[str, np.ndarray] | None = None,
    *,
    normals: np.ndarray | None = None,
    frames_per_second: float | None = None,
) -> None:
    """Add a film mesh frame to a USD file (``UsdPointsWriter.add_mesh``: a time-sampled
    ``UsdGeom.Mesh`` at ``/film/surface``).

    Args:
        target: an open ``UsdPointsWriter`` (the caller saves it), or the path of a ``.usdc``
            file: an existing file is resumed, the frame added and the file saved; a new one is
            created (then ``frames_per_second`` is required).
        frame: the frame number (time code).
        positions: (N, 3) vertex positions, m.
        triangles: (T, 3) vertex indices (``lamella.mesh.film_mesh``).
        primvars: per-vertex (N,) or (N, k) arrays by name (e.g. thickness in m).
        normals: optional (N, 3) vertex normals.
        frames_per_second: frame rate of a new file, 1/s (an existing file keeps its own).

    Raises:
        ValueError: bad input or file (the message names the argument or file).
        OSError: the file cannot be written.
    """
    if isinstance(target, UsdPointsWriter):
        target.add_mesh(frame, positions, triangles, dict(primvars or {}), normals)
        return
    try:
        file = Path(target)
    except TypeError:
        raise ValueError(
            f"target: {type(target).__name__}; allowed: a UsdPointsWriter or a path"
        ) from None
    if file.is_file():
        try:
            fps = float(Sdf.Layer.OpenAsAnonymous(str(file)).timeCodesPerSecond)
        except (Tf.ErrorException, AttributeError):
            fps = 1.0  # unreadable: UsdPointsWriter names the file in its error
        writer = UsdPointsWriter(file, fps, resume=True)
    else:
        if frames_per_second is None:
            raise ValueError(
                f"frames_per_second: required to create the new file {file} (frames/s)"
            )
        writer = UsdPointsWriter(file, frames_per_second)
    writer.add_mesh(frame, positions, triangles, dict(primvars or {}), normals)
    writer.save()


def read_usd_frames(path: str | os.PathLike[str]) -> dict[int, dict[str, np.ndarray]]:
    """Every frame of a file written by ``UsdPointsWriter`` (one file, or a top-level file and
    its per-frame layers, read one layer at a time).

    Returns:
        frame number -> arrays by name: ``points`` (N, 3), ``normals`` (N, 3), ``velocities``
        (N, 3), ``widths`` (N,) as float32, and each primvar authored at that frame by its name
        (float32 or int32, (N,) or (N, k)).

    Raises:
        ValueError: the file (or a per-frame layer it refers to) is missing, unreadable or has
            no particles prim, or a time code is not a whole frame number.
    """
    file = Path(path)
    layer = _open_layer(file)
    clips = _clip_frames(file, layer)
    if clips is None:
        return _read_frames(file, layer, None)
    frames: dict[int, dict[str, np.ndarray]] = {}
    for frame, asset in sorted(clips.items()):
        clip_file = file.parent / asset
        frames.update(_read_frames(clip_file, _open_layer(clip_file), frame))
    return frames


def _read_frames(file: Path, layer: Sdf.Layer,
                 only: int | None) -> dict[int, dict[str, np.ndarray]]:
    """The frames of the particles in ``layer`` (all, or frame ``only``)."""
    stage = Usd.Stage.Open(layer)
    points = _particles(file, stage)
    attributes = {
        "points": points.GetPointsAttr(),
        "normals": points.GetNormalsAttr(),
        "velocities": points.GetVelocitiesAttr(),
        "widths": points.GetWidthsAttr(),
    }
    primvars = UsdGeom.PrimvarsAPI(points).GetPrimvars()
    frames: dict[int, dict[str, np.ndarray]] = {}
    times = attributes["points"].GetTimeSamples()
    if only is not None:
        times = [t for t in times if t == only]
        if not times:
            raise ValueError(f"{file}: holds no particles at frame {only}")
    for time in times:
        if not float(time).is_integer():
            raise ValueError(f"{file}: time code {time} is not a whole frame number")
        arrays: dict[str, np.ndarray] = {}
        for name, attribute in attributes.items():
            value = attribute.Get(time)
            if value is not None:
                arrays[name] = np.array(value)
        for primvar in primvars:
            value = primvar.Get(time)
            if value is not None:
                arrays[primvar.GetPrimvarName()] = np.array(value)
        frames[int(time)] = arrays
    return frames
