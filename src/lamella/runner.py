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
- ``film.usdc``: the same frames as time-sampled USD points with primvars (Houdini, Blender),
  the droplets as the points ``/film/droplets`` (widths = diameters 2 r);
- ``checkpoints/checkpoint_NNNNN.npz``: the simulation state every ``checkpoint_every`` frames
  (and at the end, and on Ctrl-C), with a SHA-256 checksum that is verified on loading;
- ``run.json``: the scene as resolved, lamella's version, the parameters, timings, the
  diagnostics of every frame (with ``droplet_count`` and ``droplet_volume``, m^3), and the
  run's status.

Every file is written to a temporary name and renamed, so a killed run never leaves a
half-written file. Frame 0 is the state at t = 0.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from lamella.droplets import DropletState
from lamella.io.atomic import atomic_write_text
from lamella.io.checkpoint import CheckpointError, jsonable, load_checkpoint, save_checkpoint
from lamella.io.recorder import FrameView, Recorder
from lamella.scene.builders import build_simulation
from lamella.scene.schema import Scene
from lamella.solver import Simulation

__all__ = ["CheckpointError", "RunFolderError", "droplet_attributes", "frame_attributes",
           "load_checkpoint", "run", "save_checkpoint"]

KIND_NAMES = ("film", "wire")  # the codes of the per-particle 'kind' attribute


class RunFolderError(ValueError):
    """The output folder cannot be used (not writable, or holding another run)."""


def _version() -> str:
    from lamella import __version__

    return __version__


def frame_attributes(sim: Simulation) -> dict[str, np.ndarray]:
    """The per-particle attributes written for a frame (SI units; thickness also in nm)."""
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
        for sub in ("frames", "checkpoints"):
            for old in (out_dir / sub).glob("*"):
                old.unlink()
        for name in ("film.pvd", "droplets.pvd", "surface.pvd", "film.usdc", "run.json"):
            (out_dir / name).unlink(missing_ok=True)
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
        line = (f"[{'#' * filled}{'.' * (width - filled)}] frame {frame}/{self.total}  "
                f"t = {sim.time * 1e3:.3f} ms  {rate:.0f} steps/s  {sim.state.count} particles  "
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
    scene: Scene,
    out_dir: str | Path,
    frames: int | None = None,
    *,
    resume: bool = False,
    overwrite: bool = False,
    quiet: bool = True,
    diagnostics: bool = False,
    scene_source: str = "",
    on_frame: Callable[[int, Simulation], None] | None = None,
) -> dict:
    """Run ``scene`` for ``frames`` frames (default: the scene's) into ``out_dir``.

    Returns the run record (what ``run.json`` holds). Raises RunFolderError for an unusable
    folder, CheckpointError for a bad checkpoint on resume, SimulationError if the run goes
    unstable (the last frame and checkpoint stay valid), OSError if a file cannot be written;
    KeyboardInterrupt writes a checkpoint first and is re-raised.
    """
    out = Path(out_dir)
    total = scene.output.frames if frames is None else int(frames)
    if total < 1:
        raise ValueError(f"frames: {total}; allowed: >= 1")
    _prepare(out, resume, overwrite)
    digest = scene_hash(scene)
    sim = build_simulation(scene)
    record: dict[str, Any]
    first = 0
    if resume:
        record = json.loads((out / "run.json").read_text())
        checkpoints = sorted((out / "checkpoints").glob("checkpoint_*.npz"))
        if not checkpoints:
            raise CheckpointError(f"{out}/checkpoints: no checkpoint to resume from")
        restored, first = load_checkpoint(checkpoints[-1], sim.model, digest,
                                          tuple(sim.events))
        sim.restore(restored)
        record["frames"] = [f for f in record["frames"] if f["frame"] <= first]
        record["checkpoints"] = [c for c in record["checkpoints"] if c <= first]
        record["status"] = "running"
    else:
        record = {"lamella_version": _version(), "scene_source": scene_source,
                  "scene": scene.model_dump(mode="json"), "scene_hash": digest,
                  "parameters": _params_json(sim), "kind_names": list(KIND_NAMES),
                  "frames": [], "checkpoints": [], "status": "running"}
    recorder = Recorder(scene.output).open(out, resume,
                                           [(f["frame"], f["time"]) for f in record["frames"]])
    progress = Progress(total, quiet, diagnostics, sim.steps)
    wall = time.perf_counter()

    def write_frame(frame: int) -> None:
        recorder.write_frame(frame, frame_view(sim, scene.output.mesh))
        record["frames"] = [f for f in record["frames"] if f["frame"] != frame] + [
            {"frame": frame, **_diag_json(sim)}]

    def checkpoint(frame: int) -> Path:
        path = out / "checkpoints" / f"checkpoint_{frame:05d}.npz"
        save_checkpoint(path, sim.sim_state, frame, digest)
        if frame not in record["checkpoints"]:
            record["checkpoints"].append(frame)
        return path

    def save_record(status: str) -> None:
        record["status"] = status
        record["timings"] = {**sim.timings, "wall_s": time.perf_counter() - wall}
        atomic_write_text(out / "run.json", json.dumps(jsonable(record), indent=1) + "\n")

    frame = first
    snapshot = (sim.snapshot(), sim.workspace)
    try:
        if not resume:
            write_frame(0)
            checkpoint(0)
            save_record("running")
        while frame < total:
            sim.advance(scene.output.frame_time)
            frame += 1
            write_frame(frame)
            snapshot = (sim.snapshot(), sim.workspace)
            if frame % scene.output.checkpoint_every == 0 or frame == total:
                checkpoint(frame)
            save_record("running")
            progress.frame(frame, sim, first)
            if on_frame is not None:
                on_frame(frame, sim)
    except KeyboardInterrupt:
        # the checkpoint holds the last complete frame, so that a resumed run equals an
        # uninterrupted one
        sim.restore(*snapshot)
        record["interrupted_checkpoint"] = str(checkpoint(frame))
        save_record("interrupted")
        raise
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
