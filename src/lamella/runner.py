"""Running a scene into a run folder, with checkpoints and resume.

A run folder holds:

- ``frames/frame_NNNNN.vtp``: every frame's particles with all per-particle attributes
  (position, velocity, normal, thickness in m and nm, area, volume, surfactant concentration,
  surface tension, kind), and ``film.pvd``, the time series ParaView opens;
- ``frames/droplets_NNNNN.vtp`` and ``droplets.pvd``: every frame's droplets (liquid that left
  the film) as points with radius (m), velocity (m/s), volume (m^3) and surfactant amount
  (mol); written for every frame, also with no droplets, so that the series is regular;
- ``frames/surface_NNNNN.vtp`` and ``.ply`` and ``surface.pvd``: the film's triangle mesh
  (vertices at the particles, the same attributes) when ``output.mesh`` is on;
- ``film.usdc``: the same frames as USD points with primvars (Houdini, Blender), the droplets as
  the points ``/film/droplets`` (widths = diameters 2 r): a small top-level file that reaches
  one layer per frame, ``frames/film_NNNNN.usdc``, through value clips
  (``frames/film_manifest.usda``);
- ``checkpoints/checkpoint_NNNNN.npz``: the simulation state every ``checkpoint_every`` frames
  (and at the end, and on Ctrl-C), with a SHA-256 checksum that is verified on loading;
- ``run.json``: the scene as resolved, lamella's version, the parameters, timings, the
  diagnostics of every frame (with ``droplet_count`` and ``droplet_volume``, m^3), and the
  run's status.

Every file is written to a temporary name and renamed, so a killed run never leaves a
half-written file. Frame 0 is the state at t = 0. What a run folder holds after any
interruption, the lock and what a resume rebuilds: ``docs/design/runs.md``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time

try:
    import fcntl
except ImportError:  # not POSIX: run folders are not locked
    fcntl = None
from collections.abc import Callable
from pathlib import Path

import numpy as np

from lamella.droplets import DropletState
from lamella.interrupts import DeferredInterrupts
from lamella.io.atomic import atomic_write_text
from lamella.io.checkpoint import CheckpointError, jsonable, load_checkpoint, save_checkpoint
from lamella.io.recorder import FrameView, Recorder
from lamella.io.runrecord import RunRecordError, read_run_record
from lamella.scene.builders import build_simulation
from lamella.scene.schema import Output, Scene
from lamella.solver import Simulation

__all__ = ["CheckpointError", "RunFolderError", "RunInterrupted", "RunWriteError",
           "droplet_attributes", "frame_attributes", "load_checkpoint", "run", "save_checkpoint"]

KIND_NAMES = ("film", "wire")  # the codes of the per-particle 'kind' attribute


LOCK_NAME = ".lamella.lock"
"""The run folder's lock file: held (``flock``) by the process that runs into the folder, and
holding its process id; the operating system releases it when that process ends."""


class RunFolderError(ValueError):
    """The output folder cannot be used (not writable, holding another run, or in use)."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped the run. ``checkpoint``: the checkpoint of the last complete
    frame ``frame`` that the run wrote on its way out (None: the run stopped before its first
    frame, and nothing was written)."""

    def __init__(self, checkpoint: Path | None, frame: int | None) -> None:
        super().__init__(str(checkpoint))
        self.checkpoint, self.frame = checkpoint, frame


class RunWriteError(OSError):
    """A file of the run could not be written. ``frame``: the last frame that ``run.json``
    lists (None: none), ``checkpoint``: the last checkpoint's frame on disk (None: none)."""

    def __init__(self, error: OSError, frame: int | None, checkpoint: int | None) -> None:
        super().__init__(error.errno, error.strerror or str(error), error.filename)
        self.error, self.frame, self.checkpoint = error, frame, checkpoint

    def __str__(self) -> str:
        return str(self.error)


class _FolderLock:
    """An exclusive lock on a run folder (``LOCK_NAME``), released when the run ends or its
    process dies (no stale lock survives a crash)."""

    def __init__(self, folder: Path) -> None:
        self.path, self.stream = folder / LOCK_NAME, None

    def __enter__(self) -> _FolderLock:
        if fcntl is None:
            return self
        stream = open(self.path, "a+", encoding="utf-8")  # held until __exit__
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            stream.seek(0)
            holder = stream.read().strip() or "unknown"
            stream.close()
            raise RunFolderError(f"{self.path.parent}: in use by lamella process {holder} (its "
                                 f"lock {self.path}); wait for it to end, stop it, or choose "
                                 "another --out") from None
        stream.seek(0)
        stream.truncate()
        stream.write(f"{os.getpid()}\n")
        stream.flush()
        self.stream = stream
        return self

    def __exit__(self, *exc: object) -> None:
        if self.stream is not None:
            fcntl.flock(self.stream, fcntl.LOCK_UN)
            self.stream.close()
            self.stream = None


def _remove_temporaries(out_dir: Path) -> int:
    """Remove the temporaries (``.NAME.tmp-PID-RANDOM``, ``io.atomic``) that a killed run left
    in the run folder; the caller holds its lock, so no live writer owns them. Returns how many."""
    removed = 0
    for folder in (out_dir, out_dir / "frames", out_dir / "checkpoints"):
        for path in folder.glob(".*.tmp-*"):
            if path.is_file():
                path.unlink(missing_ok=True)
                removed += 1
    return removed


def _test_delays() -> dict[str, float]:
    """Tests widen the moments they interrupt: ``LAMELLA_TEST_DELAY="frame=0.2,step=0.01"``
    makes a run sleep that many seconds before each frame's files ("frame"), checkpoint
    ("checkpoint"), ``run.json`` ("record") or after each step ("step"); read once per run."""
    spec = os.environ.get("LAMELLA_TEST_DELAY", "")
    return {name: float(value) for name, value in
            (item.split("=") for item in spec.split(",") if item)}


def _version() -> str:
    from lamella import __version__

    return __version__


def frame_attributes(sim: Simulation) -> dict[str, np.ndarray]:
    """The per-particle attributes written for a frame (SI units; thickness also in nm; ``id``
    the particle's identity, ``FilmState.ids``)."""
    state, ws = sim.state, sim.workspace
    return {
        "velocity": state.velocities,
        "normal": ws.normals,
        "thickness": ws.thickness,
        "thickness_nm": ws.thickness * 1e9,
        "advected_thickness": state.thickness,
        "area": ws.areas,
        "volume": state.volumes,
        "surfactant_concentration": ws.concentration,
        "surface_tension": ws.surface_tension,
        "mean_curvature": ws.mean_curvature,
        "kind": ws.wire.astype(np.int32),
        "id": state.ids,
    }


def droplet_attributes(droplets: DropletState) -> dict[str, np.ndarray]:
    """The per-droplet attributes written for a frame: radius (m), velocity (m/s), volume
    (m^3), surfactant_amount (mol)."""
    return {
        "radius": droplets.radii,
        "velocity": droplets.velocities,
        "volume": droplets.volumes,
        "surfactant_amount": droplets.surfactant_amount,
    }


def frame_view(sim: Simulation, mesh: bool) -> FrameView:
    """What the output writers see of the simulation's current frame (``lamella.io.recorder``;
    SI units): its particles, ``frame_attributes``, droplets and spacing; ``mesh``: whether the
    frame has a film mesh."""
    attributes = frame_attributes(sim)
    return FrameView(time=sim.time, positions=sim.state.positions, normals=attributes["normal"],
                     velocities=sim.state.velocities, attributes=attributes,
                     droplet_positions=sim.droplets.positions,
                     droplets=droplet_attributes(sim.droplets), spacing=sim.spacing,
                     kind_names=KIND_NAMES, mesh=mesh)


def scene_hash(scene: Scene) -> str:
    """SHA-256 of the resolved scene: a checkpoint belongs to exactly one scene."""
    return hashlib.sha256(scene.model_dump_json().encode()).hexdigest()


def _prepare(out_dir: Path, resume: bool, overwrite: bool) -> None:
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / f".lamella-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise RunFolderError(f"{out_dir}: not a writable folder ({exc.strerror}); choose "
                             "another --out") from None
    holds_run = (out_dir / "run.json").exists()
    if resume and not holds_run:
        raise RunFolderError(f"{out_dir}: no run to resume (no run.json)")
    if holds_run and not (resume or overwrite):
        raise RunFolderError(f"{out_dir}: holds another run; pass --resume to continue it or "
                             "--overwrite to replace it")
    if overwrite and not resume:
        # only lamella's files go, and only from a lamella run (or a folder of lamella's files)
        from lamella.io.runrecord import RunRecordError, lamella_files, read_run_record

        ours, others = lamella_files(out_dir)
        if others:
            try:
                read_run_record(out_dir / "run.json")
            except RunRecordError as exc:
                raise RunFolderError(
                    f"{out_dir}: not a lamella run folder ({exc}), and it holds "
                    f"{others[0].relative_to(out_dir)}; --overwrite replaces only a lamella run: "
                    "choose another --out") from None
        for old in ours:
            old.unlink(missing_ok=True)
    (out_dir / "frames").mkdir(exist_ok=True)
    (out_dir / "checkpoints").mkdir(exist_ok=True)


class Progress:
    """A one-line progress bar on stderr (frames, simulated time, steps per second, particles,
    ETA), and optionally a diagnostics line per frame."""

    def __init__(self, total: int, quiet: bool, diagnostics: bool, first_steps: int,
                 stream=None) -> None:
        self.total, self.quiet, self.diagnostics = total, quiet, diagnostics
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self.first_steps = first_steps

    def frame(self, frame: int, sim: Simulation, first: int) -> None:
        if self.quiet:
            return
        elapsed = time.perf_counter() - self.start
        done = frame - first
        rate = (sim.steps - self.first_steps) / elapsed if elapsed > 0 else 0.0
        eta = elapsed / done * (self.total - frame) if done > 0 else math.nan
        width = 24
        filled = int(width * frame / max(self.total, 1))
        eta_text = f"ETA {eta:.0f} s" if math.isfinite(eta) else ""
        clock = f"{sim.time * 1e3:.3f} ms" if sim.time < 10.0 else f"{sim.time:.1f} s"
        line = (f"[{'#' * filled}{'.' * (width - filled)}] frame {frame}/{self.total}  "
                f"t = {clock}  {rate:.0f} steps/s  {sim.state.count} particles  "
                f"{eta_text}")
        end = "\n" if self.diagnostics or not self.stream.isatty() or frame == self.total else ""
        print(("\r" if self.stream.isatty() else "") + line, end=end, file=self.stream,
              flush=True)
        if self.diagnostics:
            d = sim.diagnostics()
            print(f"  frame {frame}: steps {d['steps']}, dt {d['dt']:.3g} s ({d['dt_bound']}), "
                  f"max speed {d['max_speed']:.3g} m/s, thickness {d['min_thickness'] * 1e9:.0f}-"
                  f"{d['max_thickness'] * 1e9:.0f} nm, gas {d['gas_pressure_excess']}",
                  file=self.stream, flush=True)


def _params_json(sim: Simulation) -> dict:
    """The film parameters by name, and the force group's terms with their parameters."""
    model = sim.model
    return jsonable({**{f.name: getattr(model.params, f.name)
                        for f in dataclasses.fields(model.params)},
                     "terms": {t.name: {f.name: getattr(t, f.name) for f in dataclasses.fields(t)}
                               for t in model.terms}})


def _diag_json(sim: Simulation) -> dict:
    d = sim.diagnostics()
    d["momentum"] = list(d["momentum"])
    return jsonable(d)


def run(
    scene: Scene | Simulation,
    out_dir: str | Path,
    frames: int | None = None,
    *,
    resume: bool = False,
    overwrite: bool = False,
    quiet: bool = True,
    diagnostics: bool = False,
    scene_source: str = "",
    on_frame: Callable[[int, Simulation], None] | None = None,
    output: Output | None = None,
    name: str = "simulation",
) -> dict:
    """Run ``scene`` for ``frames`` frames (default: the scene's) into ``out_dir``.

    ``scene`` is a ``Scene`` (built here with ``build_simulation``) or a ``Simulation`` you
    built yourself (``Simulation.from_model``; it is stepped in place from its current state).
    For a Simulation, ``output`` (a ``lamella.scene.schema.Output``: frames, frame_time,
    checkpoint_every, which files; default ``Output()``) says what to write and ``name`` names
    the run in ``run.json`` (whose ``scene`` then holds only ``scene.name`` and ``output``);
    resuming needs a Simulation built the same way (the checkpoints carry a hash of its
    parameters, particle count and output). With a Scene, ``output`` and ``name`` must be left
    out (the scene's ``[output]`` and name are used).

    ``on_frame(frame, sim)`` is called after each frame is written (frame 1, 2, ...; its files
    and run.json entry exist, the checkpoint if it was due); an exception it raises ends the
    run as failed (run.json says so, the written frames stay).

    Returns the run record (what ``run.json`` holds). The folder is locked for the run (a second
    run into it is refused, naming the holder's process id). Raises RunFolderError for an
    unusable folder, CheckpointError for a bad checkpoint on resume, SimulationError if the run
    goes unstable (the last frame and checkpoint stay valid), RunWriteError if a file cannot be
    written (it says what is kept); RunInterrupted (a KeyboardInterrupt) after Ctrl-C or
    SIGTERM, which land only between steps and between frames: the run writes the checkpoint of
    its last complete frame first.
    """
    out = Path(out_dir)
    if isinstance(scene, Simulation):
        sim = scene
        output = Output() if output is None else output
        if not isinstance(output, Output):
            raise ValueError(f"output: {type(output).__name__}; allowed: a "
                             "lamella.scene.schema.Output")
        if not (isinstance(name, str) and name.strip()):
            raise ValueError(f"name: {name!r}; allowed: a non-empty string")
        described = {"scene": {"name": name}, "output": output.model_dump(mode="json")}
        digest = hashlib.sha256(json.dumps(jsonable(
            {"parameters": _params_json(sim), "particles": sim.state.count,
             **described}), sort_keys=True).encode()).hexdigest()
    elif isinstance(scene, Scene):
        if output is not None or name != "simulation":
            raise ValueError("output, name: given with a Scene; allowed only with a Simulation "
                             "(a scene's [output] and scene.name are used)")
        sim, output = None, scene.output
        described, digest = scene.model_dump(mode="json"), scene_hash(scene)
    else:
        raise ValueError(f"scene: {type(scene).__name__}; allowed: a lamella Scene "
                         "(lamella.load_scene) or a Simulation")
    total = output.frames if frames is None else int(frames)
    if total < 1:
        raise ValueError(f"frames: {total}; allowed: >= 1")
    if sim is None:
        try:  # first, so that a scene refused while it is built leaves no folder behind
            sim = build_simulation(scene)
        except KeyboardInterrupt:
            raise RunInterrupted(None, None) from None
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunFolderError(f"{out}: not a writable folder ({exc.strerror}); choose another "
                             "--out") from None
    with _FolderLock(out):
        return _run_locked(described, digest, output, sim, out, total, resume, overwrite,
                           quiet, diagnostics, scene_source, on_frame)


def _resume_record(out: Path, sim: Simulation, digest: str, scene_frame_time: float
                   ) -> tuple[dict, int]:
    """The run record and the frame to continue from: the newest checkpoint restored into
    ``sim``; ``run.json``'s frames after it dropped, and a frame that the checkpoint holds but
    ``run.json`` does not yet list (a run killed between the two) added from the checkpoint."""
    try:
        record = read_run_record(out / "run.json")
    except RunRecordError as exc:
        raise RunFolderError(str(exc)) from None
    checkpoints = sorted((out / "checkpoints").glob("checkpoint_*.npz"))
    if not checkpoints:
        raise CheckpointError(f"{out}/checkpoints: no checkpoint to resume from")
    restored, first = load_checkpoint(checkpoints[-1], sim.model, digest, tuple(sim.events),
                                      frame_time=scene_frame_time)
    sim.restore(restored)
    record["frames"] = [f for f in record["frames"] if f["frame"] <= first]
    if not any(f["frame"] == first for f in record["frames"]):
        record["frames"].append({"frame": first, **_diag_json(sim)})
    record["checkpoints"] = sorted({c for c in record["checkpoints"] if c <= first} | {first})
    record["status"] = "running"
    record.pop("interrupted_checkpoint", None)
    return record, first


def _run_locked(described: dict, digest: str, output: Output, sim: Simulation, out: Path,
                total: int, resume: bool, overwrite: bool, quiet: bool, diagnostics: bool,
                scene_source: str, on_frame: Callable[[int, Simulation], None] | None) -> dict:
    _prepare(out, resume, overwrite)
    _remove_temporaries(out)
    first = 0
    if resume:
        record, first = _resume_record(out, sim, digest, output.frame_time)
    else:
        record = {"lamella_version": _version(), "scene_source": scene_source,
                  "scene": described, "scene_hash": digest,
                  "parameters": _params_json(sim), "kind_names": list(KIND_NAMES),
                  "frames": [], "checkpoints": [], "status": "running"}
    saved = {"frame": first if resume else None, "checkpoint": first if resume else None}
    recorder = Recorder(output).open(out, resume,
                                           [(f["frame"], f["time"]) for f in record["frames"]])
    progress = Progress(total, quiet, diagnostics, sim.steps)
    wall = time.perf_counter()
    delays = _test_delays()

    def delay(where: str) -> None:
        if where in delays:
            time.sleep(delays[where])

    def write_frame(frame: int) -> None:
        delay("frame")
        recorder.write_frame(frame, frame_view(sim, output.mesh))
        record["frames"] = [f for f in record["frames"] if f["frame"] != frame] + [
            {"frame": frame, **_diag_json(sim)}]

    def checkpoint(frame: int) -> Path:
        delay("checkpoint")
        path = out / "checkpoints" / f"checkpoint_{frame:05d}.npz"
        save_checkpoint(path, sim.sim_state, frame, digest)
        saved["checkpoint"] = frame
        if frame not in record["checkpoints"]:
            record["checkpoints"].append(frame)
        return path

    def save_record(status: str) -> None:
        delay("record")
        record["status"] = status
        record["timings"] = {**sim.timings, "wall_s": time.perf_counter() - wall}
        atomic_write_text(out / "run.json", json.dumps(jsonable(record), indent=1) + "\n")
        saved["frame"] = record["frames"][-1]["frame"] if record["frames"] else None

    def between_steps() -> None:
        delay("step")
        interrupts.check()

    frame = first
    snapshot = (sim.snapshot(), sim.workspace)
    try:
        with DeferredInterrupts() as interrupts:
            if not resume:
                write_frame(0)
                checkpoint(0)
                save_record("running")
                interrupts.check()
            while frame < total:
                sim.advance(output.frame_time, between_steps)
                frame += 1
                write_frame(frame)
                snapshot = (sim.snapshot(), sim.workspace)
                if frame % output.checkpoint_every == 0 or frame == total:
                    checkpoint(frame)
                save_record("running")
                progress.frame(frame, sim, first)
                if on_frame is not None:
                    on_frame(frame, sim)
                interrupts.check()
    except KeyboardInterrupt:
        if saved["frame"] is None:  # before frame 0 was complete: nothing to continue from
            raise RunInterrupted(None, None) from None
        # the checkpoint of the last complete frame, so that a resumed run equals an
        # uninterrupted one
        sim.restore(*snapshot)
        path = checkpoint(frame)
        record["interrupted_checkpoint"] = str(path)
        save_record("interrupted")
        raise RunInterrupted(path, frame) from None
    except OSError as exc:
        try:
            save_record("failed")
        except OSError:
            pass
        raise RunWriteError(exc, saved["frame"], saved["checkpoint"]) from exc
    except Exception:
        try:
            save_record("failed")
        except OSError:
            pass
        raise
    finally:
        recorder.close()
    save_record("complete")
    return record
