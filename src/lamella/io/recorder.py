"""The run folder's output writers behind one interface.

A ``Writer`` writes one format: it says from the scene's ``[output]`` table whether it is
``enabled``, is ``open``-ed once per run (a resumed run rebuilds its state from the frames
already written), gets every frame through ``write_frame(frame, view)`` and is ``close``-d at the
end. ``WRITERS`` is the ordered registry of the writer classes; ``Recorder`` opens the enabled
ones and calls them in that order each frame. The run folder's formats (``lamella.runner``
describes the files):

========== ===================== ================================================== ===========
name       class                 files                                              enabled by
========== ===================== ================================================== ===========
vtk        ``VtkFrameWriter``    ``frames/frame_NNNNN.vtp``, ``film.pvd``           vtk
droplets   ``DropletWriter``     ``frames/droplets_NNNNN.vtp``, ``droplets.pvd``    vtk
ply        ``PlyWriter``         ``frames/surface_NNNNN.ply``                       vtk, mesh
surface    ``SurfaceMeshWriter`` ``frames/surface_NNNNN.vtp``, ``surface.pvd``      vtk, mesh
usd        ``UsdWriter``         ``film.usdc``, ``frames/film_NNNNN.usdc``          usd
========== ===================== ================================================== ===========

Adding a format is one ``Writer`` subclass and one registration line,
``WRITERS["name"] = MyWriter`` (``del WRITERS["name"]`` removes it again).

What a writer reads of a frame is a ``FrameView``, built once per frame by the runner from the
simulation's public data; its film mesh (``FrameView.triangles``) is computed at the first use
and then shared by the mesh writers. All values are in SI units.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lamella.io.ply import write_ply
from lamella.io.runrecord import RunRecordError
from lamella.io.vtk import write_droplets_vtp, write_mesh_vtp, write_pvd, write_vtp
from lamella.mesh import run_mesh
from lamella.render.interference import display_color

if TYPE_CHECKING:
    from lamella.scene.schema import Output

__all__ = ["WRITERS", "DropletWriter", "FrameView", "PlyWriter", "Recorder", "RunInfo",
           "SurfaceMeshWriter", "UsdWriter", "VtkFrameWriter", "Writer", "frame_file"]

SURFACE_ARRAYS = ("thickness_nm", "normal")
"""The per-particle attributes a ``surface_NNNNN.vtp`` mesh carries."""

PLY_SCALARS = ("thickness_nm", "surfactant_concentration", "surface_tension")
"""The per-particle attributes a ``.ply`` mesh carries, in this order."""


@dataclass(frozen=True, eq=False)
class FrameView:
    """One frame as the writers see it (read-only; built once per frame).

    Attributes:
        time: the frame's simulated time, s.
        positions: (N, 3) particle positions, m.
        normals: (N, 3) unit particle normals.
        velocities: (N, 3) particle velocities, m/s.
        attributes: the per-particle (N,) or (N, k) arrays written with every frame, by name
            (``lamella.runner.frame_attributes``: velocity, normal, thickness in m and nm, area
            in m^2, ..., kind).
        droplet_positions: (M, 3) droplet centres, m.
        droplets: the per-droplet (M,) or (M, 3) arrays by name
            (``lamella.runner.droplet_attributes``: radius m, velocity m/s, volume m^3,
            surfactant_amount mol).
        spacing: the nominal particle spacing, m (the USD point widths).
        kind_names: the names of the codes of ``attributes["kind"]``.
        mesh: whether the frame has a film mesh (the scene's ``output.mesh``).
    """

    time: float
    positions: np.ndarray
    normals: np.ndarray
    velocities: np.ndarray
    attributes: Mapping[str, np.ndarray]
    droplet_positions: np.ndarray
    droplets: Mapping[str, np.ndarray]
    spacing: float
    kind_names: tuple[str, ...] = ("film", "wire")
    mesh: bool = True

    @cached_property
    def triangles(self) -> np.ndarray | None:
        """The film's (T, 3) int64 triangle mesh on the particles (``lamella.mesh.run_mesh``:
        ``film_mesh`` at the support radius of the particle areas, without floaters), computed
        at the first use and shared; None when ``mesh`` is off."""
        if not self.mesh:
            return None
        return run_mesh(self.positions, self.normals, self.attributes["area"])

    @property
    def field_data(self) -> dict[str, Any]:
        """The per-file values of a frame's ``.vtp`` files: time (s) and kind_names."""
        return {"time": self.time, "kind_names": ",".join(self.kind_names)}


@dataclass(frozen=True)
class RunInfo:
    """What the writers learn of the run when they open.

    Attributes:
        output: the scene's ``[output]`` table (``lamella.scene.schema.Output``: the format
            flags, ``frame_time`` in s, ...).
        frames: (frame, time in s) of the frames the run folder already holds, in order
            (``run.json``'s, up to the checkpoint a resumed run starts from; empty for a new
            run).
    """

    output: Output
    frames: tuple[tuple[int, float], ...] = ()


class Writer:
    """One output format of a run folder (see the module docstring).

    A subclass overrides ``enabled`` and ``write_frame``, and ``open`` and ``close`` when it
    keeps state; every write must be atomic (``lamella.io.atomic``), so that a killed run
    leaves the last complete version of each file.
    """

    @classmethod
    def enabled(cls, output: Output) -> bool:
        """Whether the scene's ``[output]`` table asks for this format."""
        return True

    def open(self, out_dir: Path, resume: bool, run: RunInfo) -> None:
        """Prepare to write into the run folder ``out_dir``; ``resume``: the run continues after
        ``run.frames`` (the files of later frames are overwritten)."""
        self.out_dir = out_dir

    def write_frame(self, frame: int, view: FrameView) -> None:
        """Write frame number ``frame`` (an existing one is replaced)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release what ``open`` took; nothing more is written."""


def compact(arrays: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The arrays with float64 as float32 (the frame files' point data: 7 significant digits,
    what USD keeps too; positions stay float64), others as they are."""
    return {name: value.astype(np.float32) if value.dtype == np.float64 else value
            for name, value in arrays.items()}


def frame_file(kind: str, frame: int, suffix: str = ".vtp") -> str:
    """A per-frame file's name relative to the run folder: ``frames/{kind}_NNNNN{suffix}``."""
    return f"frames/{kind}_{frame:05d}{suffix}"


class _Series(Writer):
    """A writer of one ``.vtp`` file per frame listed in a ``.pvd`` collection, which is
    rewritten after every frame."""

    kind = ""  # the per-frame files' prefix
    collection = ""  # the .pvd file
    listed_if_present = False  # on resume list only the earlier frames whose files exist

    def open(self, out_dir: Path, resume: bool, run: RunInfo) -> None:
        super().open(out_dir, resume, run)
        self.entries = [(t, frame_file(self.kind, f)) for f, t in run.frames]
        if self.listed_if_present:
            self.entries = [e for e in self.entries if (out_dir / e[1]).exists()]

    def write_frame(self, frame: int, view: FrameView) -> None:
        name = frame_file(self.kind, frame)
        self.write_file(self.out_dir / name, view)
        self.entries = [e for e in self.entries if e[1] != name] + [(view.time, name)]
        write_pvd(self.out_dir / self.collection, self.entries)

    def write_file(self, path: Path, view: FrameView) -> None:
        raise NotImplementedError


class VtkFrameWriter(_Series):
    """``frames/frame_NNNNN.vtp``: the particles with all their attributes; ``film.pvd``."""

    kind, collection = "frame", "film.pvd"

    @classmethod
    def enabled(cls, output: Output) -> bool:
        return output.vtk

    def write_file(self, path: Path, view: FrameView) -> None:
        write_vtp(path, view.positions, compact(view.attributes), view.field_data,
                  normals="normal")


class DropletWriter(_Series):
    """``frames/droplets_NNNNN.vtp``: the droplets (also none); ``droplets.pvd``, which on
    resume lists only the earlier frames that have a droplets file (older runs had none)."""

    kind, collection, listed_if_present = "droplets", "droplets.pvd", True

    @classmethod
    def enabled(cls, output: Output) -> bool:
        return output.vtk

    def write_file(self, path: Path, view: FrameView) -> None:
        d = view.droplets
        write_droplets_vtp(path, view.droplet_positions, d["radius"], d["velocity"],
                           d["volume"], d["surfactant_amount"], view.time)


class SurfaceMeshWriter(_Series):
    """``frames/surface_NNNNN.vtp``: the film mesh on the particles with the point data that
    draw it (``SURFACE_ARRAYS``: thickness in nm, the normals, float32); ``surface.pvd``. The
    other attributes are in the frame file, on the same points in the same order."""

    kind, collection = "surface", "surface.pvd"

    @classmethod
    def enabled(cls, output: Output) -> bool:
        return output.vtk and output.mesh

    def write_file(self, path: Path, view: FrameView) -> None:
        write_mesh_vtp(path, view.positions, view.triangles,
                       compact({k: view.attributes[k] for k in SURFACE_ARRAYS}),
                       view.field_data, normals="normal")


class PlyWriter(Writer):
    """``frames/surface_NNNNN.ply``: the film mesh with normals and the ``PLY_SCALARS``."""

    @classmethod
    def enabled(cls, output: Output) -> bool:
        return output.vtk and output.mesh

    def write_frame(self, frame: int, view: FrameView) -> None:
        write_ply(self.out_dir / frame_file("surface", frame, ".ply"), view.positions,
                  view.triangles, {k: view.attributes[k] for k in PLY_SCALARS},
                  normals=view.normals)


class UsdWriter(Writer):
    """``film.usdc``: the particles (widths = the spacing; ids; every attribute but velocity,
    normal and id as a primvar, and ``displayColor``, the film's interference colour face on,
    ``interference.display_color``), the mesh with ``thickness_nm`` and ``displayColor`` when
    the frame has one (bound to a soap-film preview material, ``lamella.io.usd``), and the
    droplets, as one layer per frame ``frames/film_NNNNN.usdc`` that the small top-level
    ``film.usdc`` refers to as USD value clips (``lamella.io.usd``), with the clip manifest
    ``frames/film_manifest.usda``; memory stays flat and each frame is saved alone.

    A resumed run continues the existing files: it keeps the layers of the frames it resumes
    after (``RunInfo.frames``) that are intact, rebuilds the others (also a missing or damaged
    ``film.usdc``, or a one-file ``film.usdc`` of an older run) from the frame files
    ``frames/frame_NNNNN.vtp``, ``droplets_NNNNN.vtp`` and ``surface_NNNNN.vtp``, and refuses
    (``RunRecordError``) when a frame is in neither.
    """

    NAME = "film.usdc"

    @classmethod
    def enabled(cls, output: Output) -> bool:
        return output.usd

    def open(self, out_dir: Path, resume: bool, run: RunInfo) -> None:
        from lamella.io.usd import UsdPointsWriter  # pxr only for runs that write USD

        super().open(out_dir, resume, run)
        path = out_dir / self.NAME
        fps = 1.0 / run.output.frame_time
        if not resume:
            self.usd = UsdPointsWriter(path, fps, clip_dir=out_dir / "frames")
            return
        try:
            self.usd = UsdPointsWriter(path, fps, resume=True, clip_dir=out_dir / "frames")
        except ValueError as exc:
            raise RunRecordError(f"cannot continue the USD file: {exc}") from None
        wanted = [frame for frame, _ in run.frames]
        self.usd.keep_frames(wanted)
        missing = sorted(set(wanted) - set(self.usd.frames()))
        for frame in missing:
            if not (out_dir / frame_file("frame", frame)).is_file():
                raise RunRecordError(
                    f"{path}: frame {frame} is neither in its USD layers nor in "
                    f"{out_dir / frame_file('frame', frame)}, so the USD file cannot be rebuilt; "
                    "start the run again with --overwrite (or with output.usd = false)")
        spacing = _checkpoint_spacing(out_dir) if missing else None
        for frame in missing:
            self._rebuild(frame, run.output.mesh, spacing)
        self.usd.save()

    def _rebuild(self, frame: int, mesh: bool, spacing: float | None) -> None:
        """Frame ``frame``'s USD layer from its frame files (the values ``write_frame`` wrote:
        USD keeps float32, which the frame files hold exactly)."""
        from lamella.io.vtk import read_vtp, read_vtp_polys

        name = frame_file("frame", frame)
        try:
            positions, data, _ = read_vtp(self.out_dir / name)
            for key in ("normal", "velocity", "area"):
                if key not in data:
                    raise ValueError(f"{self.out_dir / name}: no {key!r} point data")
            width = spacing if spacing is not None else float(np.sqrt(np.median(data["area"])))
            normals = data["normal"].reshape(-1, 3)
            colour = display_color(np.asarray(data["thickness"], dtype=np.float64))
            self.usd.add_frame(frame, positions, normals, data["velocity"].reshape(-1, 3),
                               np.full(len(positions), width),
                               {**{k: v for k, v in data.items()
                                   if k not in ("velocity", "normal", "id")},
                                "displayColor": colour}, ids=data.get("id"))
            surface = self.out_dir / frame_file("surface", frame)
            if mesh and surface.is_file():
                points, mesh_data, _ = read_vtp(surface)
                self.usd.add_mesh(frame, points, read_vtp_polys(surface),
                                  {"thickness_nm": mesh_data["thickness_nm"],
                                   "displayColor": colour},
                                  normals=mesh_data["normal"].reshape(-1, 3))
            drops = self.out_dir / frame_file("droplets", frame)
            if drops.is_file():
                centres, d, _ = read_vtp(drops)
                self.usd.add_droplets(frame, centres, d["velocity"].reshape(-1, 3), d["radius"],
                                      {k: d[k] for k in ("volume", "surfactant_amount")})
        except (OSError, ValueError, KeyError) as exc:
            raise RunRecordError(f"cannot rebuild frame {frame} of {self.out_dir / self.NAME} "
                                 f"from its frame files: {exc}") from None
        self.usd.save()

    def write_frame(self, frame: int, view: FrameView) -> None:
        # from the thickness as the frame file holds it (float32), so that a layer rebuilt
        # from the frame files is the same
        colour = display_color(np.float32(view.attributes["thickness"]).astype(np.float64))
        primvars = {**{k: v for k, v in view.attributes.items()
                       if k not in ("velocity", "normal", "id")}, "displayColor": colour}
        self.usd.add_frame(frame, view.positions, view.normals, view.velocities,
                           np.full(view.positions.shape[0], view.spacing), primvars,
                           ids=view.attributes.get("id"))
        if view.triangles is not None:
            self.usd.add_mesh(frame, view.positions, view.triangles,
                              {"thickness_nm": view.attributes["thickness_nm"],
                               "displayColor": colour}, normals=view.normals)
        d = view.droplets
        self.usd.add_droplets(frame, view.droplet_positions, d["velocity"], d["radius"],
                              {k: d[k] for k in ("volume", "surfactant_amount")})
        self.usd.save()

    def close(self) -> None:
        self.usd = None


def _checkpoint_spacing(out_dir: Path) -> float | None:
    """The particle spacing (m, the USD point widths) stored in the newest readable checkpoint
    of the run folder, or None."""
    import json

    for path in sorted((out_dir / "checkpoints").glob("checkpoint_*.npz"), reverse=True):
        try:
            with np.load(path, allow_pickle=False) as data:
                spacing = json.loads(data["meta"].tobytes().decode()).get("spacing")
        except Exception:  # damaged: try the next one
            continue
        if isinstance(spacing, float) and np.isfinite(spacing) and spacing > 0:
            return spacing
    return None


WRITERS: dict[str, type[Writer]] = {
    "vtk": VtkFrameWriter,
    "droplets": DropletWriter,
    "ply": PlyWriter,
    "surface": SurfaceMeshWriter,
    "usd": UsdWriter,
}
"""The writer classes by name, in the order they write each frame."""


class Recorder:
    """The writers of a run: those of ``writers`` (default: ``WRITERS`` as it is now) that the
    scene's ``[output]`` table enables, called in order.

    Usage: ``open`` once, ``write_frame`` per frame, ``close`` at the end (or ``with``).
    """

    def __init__(self, output: Output, writers: Mapping[str, type[Writer]] | None = None) -> None:
        self.output = output
        registry = WRITERS if writers is None else writers
        self.writers = [cls() for cls in registry.values() if cls.enabled(output)]

    def open(self, out_dir: str | Path, resume: bool,
             frames: Iterable[tuple[int, float]] = ()) -> Recorder:
        """Open every writer on the run folder ``out_dir``, which holds ``frames`` already
        ((frame, time in s) pairs; on resume). A writer that fails to open closes the others."""
        run = RunInfo(self.output, tuple((int(f), float(t)) for f, t in frames))
        opened: list[Writer] = []
        try:
            for writer in self.writers:
                writer.open(Path(out_dir), resume, run)
                opened.append(writer)
        except BaseException:
            for writer in opened:
                writer.close()
            raise
        return self

    def write_frame(self, frame: int, view: FrameView) -> None:
        """Write frame number ``frame`` with every writer, in order."""
        for writer in self.writers:
            writer.write_frame(frame, view)

    def close(self) -> None:
        """Close every writer (all of them, also if one fails; the first error is raised)."""
        error: BaseException | None = None
        for writer in self.writers:
            try:
                writer.close()
            except Exception as exc:  # close the others first
                error = error or exc
        if error is not None:
            raise error

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
