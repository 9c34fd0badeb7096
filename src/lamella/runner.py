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
import enum
import hashlib
import io
import json
import math
import os
import sys
import time
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from lamella.droplets import DropletState
from lamella.io.atomic import atomic_path, atomic_write_text
from lamella.io.usd import UsdPointsWriter
from lamella.io.vtk import write_droplets_vtp, write_pvd, write_vtp
from lamella.physics.gas import EnclosedGas
from lamella.render.mesh import film_mesh, write_mesh_vtp, write_ply
from lamella.scene.builders import build_simulation
from lamella.scene.schema import Scene
from lamella.solver import Simulation
from lamella.state import FilmState, ParticleFlag

__all__ = ["CheckpointError", "RunFolderError", "droplet_attributes", "frame_attributes",
           "load_checkpoint", "run", "save_checkpoint"]

KIND_NAMES = ("film", "wire")  # the codes of the per-particle 'kind' attribute
CHECKPOINT_FORMAT = 1
_STATE_FIELDS = ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
                 "surfactant_amount", "flags")
_DROPLET_FIELDS = ("positions", "velocities", "volumes", "surfactant_amount")


class RunFolderError(ValueError):
    """The output folder cannot be used (not writable, or holding another run)."""


class CheckpointError(ValueError):
    """A checkpoint that is missing, truncated, corrupted or from another scene."""


def _version() -> str:
    from lamella import __version__

    return __version__


def frame_attributes(sim: Simulation) -> dict[str, np.ndarray]:
    """The per-particle attributes written for a frame (SI units; thickness also in nm)."""
    state, fields = sim.state, sim._fields
    kind = (state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED)).astype(np.int32)
    return {
        "velocity": state.velocities,
        "normal": sim._surface.normals,
        "thickness": fields["thickness"],
        "thickness_nm": fields["thickness"] * 1e9,
        "advected_thickness": state.thickness,
        "area": fields["areas"],
        "volume": state.volumes,
        "surfactant_concentration": fields["concentration"],
        "surface_tension": fields["tension"],
        "mean_curvature": fields["kappa"],
        "kind": kind,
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


# --- checkpoints -------------------------------------------------------------------------------


def _digest(arrays: dict[str, np.ndarray], meta: str) -> str:
    h = hashlib.sha256(meta.encode())
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(np.ascontiguousarray(arrays[name]).tobytes())
    return h.hexdigest()


def _jsonable(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def save_checkpoint(path: Path, sim: Simulation, frame: int, scene_hash: str) -> None:
    """Write the simulation's state and counters to ``path`` (.npz), atomically."""
    arrays = {name: getattr(sim.state, name) for name in _STATE_FIELDS}
    arrays.update({f"droplet_{name}": getattr(sim.droplets, name) for name in _DROPLET_FIELDS})
    for k, gas in enumerate(sim.gas):
        arrays[f"gas{k}_particles"] = gas.particles
    # the fields of the step's last geometry: the advected thickness was rescaled after it
    # (match_volume), so recomputing them on load would not give the same bits
    arrays.update({f"field_{name}": value for name, value in sim._fields.items()})
    meta = json.dumps(_jsonable({
        "format": CHECKPOINT_FORMAT, "lamella": _version(), "scene_hash": scene_hash,
        "frame": frame, "time": sim.time.hex(), "steps": sim.steps, "dt": sim.dt.hex(),
        "dt_bound": sim.dt_bound, "last_acceleration": sim._last_acceleration.hex(),
        "events": sim.events, "spacing": sim.state.spacing, "film_gone": sim.film_gone,
        "random_state": sim.rng.bit_generator.state,
        "gas": [{"outside_pressure": g.outside_pressure.hex(), "constant": g.constant.hex(),
                 "adiabatic_index": g.adiabatic_index.hex(),
                 "pressure_excess": g.pressure_excess.hex(), "volume": g.volume.hex(),
                 "reference": None if g.reference is None else [v.hex() for v in g.reference]}
                for g in sim.gas],
    }), sort_keys=True)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.frombuffer(meta.encode(), dtype=np.uint8),
             digest=np.frombuffer(_digest(arrays, meta).encode(), dtype=np.uint8), **arrays)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(buffer.getvalue())


def load_checkpoint(path: Path, sim: Simulation, scene_hash: str) -> int:
    """Restore ``sim`` from the checkpoint at ``path``; returns its frame index.

    The film may hold another number of particles than the scene's initial state (topology
    changes), and other gases (index arrays, count); its wire particles (RIM or FIXED) must be
    the scene's, in their order. A checkpoint without droplet arrays restores no droplets.

    CheckpointError if the file is missing, truncated, corrupted (checksum), of another format
    or of another scene, or its wire particles or gas indices do not fit; ``sim`` is untouched
    then.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            contents = {name: data[name] for name in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from None
    try:
        meta_text = contents.pop("meta").tobytes().decode()
        digest = contents.pop("digest").tobytes().decode()
        meta = json.loads(meta_text)
    except (KeyError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: not a lamella checkpoint ({exc})") from None
    if _digest(contents, meta_text) != digest:
        raise CheckpointError(f"{path}: checksum mismatch: the file is corrupted")
    if meta.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')!r}; this lamella "
                              f"reads format {CHECKPOINT_FORMAT}")
    if meta["scene_hash"] != scene_hash:
        raise CheckpointError(f"{path}: written for another scene (the scene or its overrides "
                              "changed since); start a new run or restore the scene")
    state = FilmState(**{name: contents[name] for name in _STATE_FIELDS},
                      rims=sim._moved_rims(float.fromhex(meta["time"])), spacing=meta["spacing"])
    wire = state.has_flag(ParticleFlag.RIM) | state.has_flag(ParticleFlag.FIXED)
    if np.count_nonzero(wire) != np.count_nonzero(sim._wire):
        raise CheckpointError(f"{path}: {np.count_nonzero(wire)} wire particles (RIM or FIXED); "
                              f"the scene has {np.count_nonzero(sim._wire)}")
    for k in range(len(meta["gas"])):
        particles = contents[f"gas{k}_particles"]
        if particles.size and not 0 <= particles.min() <= particles.max() < state.count:
            raise CheckpointError(f"{path}: gas{k}_particles: indices outside the "
                                  f"{state.count} particles")
    if "droplet_positions" in contents:
        droplets = DropletState(*(contents[f"droplet_{name}"] for name in _DROPLET_FIELDS))
    else:
        droplets = DropletState.empty()
    gas = [EnclosedGas(
        contents[f"gas{k}_particles"], float.fromhex(g["outside_pressure"]),
        float.fromhex(g["constant"]), float.fromhex(g["adiabatic_index"]),
        float.fromhex(g["pressure_excess"]), float.fromhex(g["volume"]),
        None if g["reference"] is None else np.array([float.fromhex(v) for v in g["reference"]]),
    ) for k, g in enumerate(meta["gas"])]
    sim._surface = sim._geometry(state, meta["steps"], strict=not sim.topology.enabled)
    saved = {name[6:]: contents[name] for name in contents if name.startswith("field_")}
    if saved:  # exactly the fields the saved simulation would have stepped with
        sim._fields = {**sim._fields, **saved}
    sim.state, sim._wire, sim.gas, sim.droplets = state, wire, gas, droplets
    sim.time = float.fromhex(meta["time"])
    sim.steps = meta["steps"]
    sim.dt = float.fromhex(meta["dt"])
    sim.dt_bound = meta["dt_bound"]
    sim._last_acceleration = float.fromhex(meta["last_acceleration"])
    sim.events = {**dict.fromkeys(sim.events, 0), **meta["events"]}  # counters added since: 0
    sim.rng.bit_generator.state = meta["random_state"]
    sim.film_gone = bool(meta.get("film_gone", False))
    return int(meta["frame"])


# --- the run -----------------------------------------------------------------------------------


def _snapshot(sim: Simulation) -> dict:
    """What a checkpoint needs of ``sim`` at a frame's end, in memory."""
    return {"state": sim.state.copy(), "surface": sim._surface, "fields": sim._fields,
            "droplets": sim.droplets.copy(), "wire": sim._wire.copy(),
            "time": sim.time, "steps": sim.steps, "dt": sim.dt, "dt_bound": sim.dt_bound,
            "last_acceleration": sim._last_acceleration, "events": dict(sim.events),
            "gas": [dataclasses.replace(g, particles=g.particles.copy()) for g in sim.gas],
            "film_gone": sim.film_gone, "random_state": sim.rng.bit_generator.state}


def _restore_snapshot(sim: Simulation, snap: dict) -> None:
    sim.state, sim._surface, sim._fields = snap["state"], snap["surface"], snap["fields"]
    sim.droplets, sim._wire = snap["droplets"], snap["wire"]
    sim.time, sim.steps, sim.dt, sim.dt_bound = snap["time"], snap["steps"], snap["dt"], \
        snap["dt_bound"]
    sim._last_acceleration, sim.events, sim.gas = snap["last_acceleration"], snap["events"], \
        snap["gas"]
    sim.rng.bit_generator.state = snap["random_state"]
    sim.film_gone = snap["film_gone"]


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
    return _jsonable({f.name: getattr(sim.params, f.name)
                      for f in dataclasses.fields(sim.params)})


def _diag_json(sim: Simulation) -> dict:
    d = sim.diagnostics()
    d["momentum"] = list(d["momentum"])
    return _jsonable(d)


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
        first = load_checkpoint(checkpoints[-1], sim, digest)
        record["frames"] = [f for f in record["frames"] if f["frame"] <= first]
        record["checkpoints"] = [c for c in record["checkpoints"] if c <= first]
        record["status"] = "running"
    else:
        record = {"lamella_version": _version(), "scene_source": scene_source,
                  "scene": scene.model_dump(mode="json"), "scene_hash": digest,
                  "parameters": _params_json(sim), "kind_names": list(KIND_NAMES),
                  "frames": [], "checkpoints": [], "status": "running"}
    fps = 1.0 / scene.output.frame_time
    usd = UsdPointsWriter(out / "film.usdc", fps, resume=resume and (out / "film.usdc").exists()
                          ) if scene.output.usd else None
    pvd = [(f["time"], f"frames/frame_{f['frame']:05d}.vtp") for f in record["frames"]]
    progress = Progress(total, quiet, diagnostics, sim.steps)
    wall = time.perf_counter()

    surfaces = [(t, name.replace("frame_", "surface_")) for t, name in pvd]
    drops = [(t, name.replace("frame_", "droplets_")) for t, name in pvd
             if (out / name.replace("frame_", "droplets_")).exists()]  # none in older runs

    def write_frame(frame: int) -> None:
        attributes, drop = frame_attributes(sim), droplet_attributes(sim.droplets)
        name = f"frames/frame_{frame:05d}.vtp"
        field_data = {"time": sim.time, "kind_names": ",".join(KIND_NAMES)}
        triangles = None
        if scene.output.mesh:
            triangles = film_mesh(sim.state.positions, sim._surface.normals,
                                  3.0 * math.sqrt(float(np.median(attributes["area"]))))
        if scene.output.vtk:
            write_vtp(out / name, sim.state.positions, attributes, field_data)
            pvd[:] = [entry for entry in pvd if entry[1] != name] + [(sim.time, name)]
            write_pvd(out / "film.pvd", pvd)
            drop_name = name.replace("frame_", "droplets_")
            write_droplets_vtp(out / drop_name, sim.droplets.positions, drop["radius"],
                               drop["velocity"], drop["volume"], drop["surfactant_amount"],
                               sim.time)
            drops[:] = [e for e in drops if e[1] != drop_name] + [(sim.time, drop_name)]
            write_pvd(out / "droplets.pvd", drops)
            if triangles is not None:
                surface = name.replace("frame_", "surface_")
                write_mesh_vtp(out / surface, sim.state.positions, triangles, attributes,
                               field_data)
                write_ply(out / surface.replace(".vtp", ".ply"), sim.state.positions, triangles,
                          {k: attributes[k] for k in ("thickness_nm", "surfactant_concentration",
                                                      "surface_tension")},
                          normals=sim._surface.normals)
                surfaces[:] = [e for e in surfaces if e[1] != surface] + [(sim.time, surface)]
                write_pvd(out / "surface.pvd", surfaces)
        if usd is not None:
            primvars = {k: v for k, v in attributes.items() if k not in ("velocity", "normal")}
            usd.add_frame(frame, sim.state.positions, sim._surface.normals,
                          sim.state.velocities, np.full(sim.state.count, sim.spacing), primvars)
            if triangles is not None:
                usd.add_mesh(frame, sim.state.positions, triangles,
                             {"thickness_nm": attributes["thickness_nm"]},
                             normals=sim._surface.normals)
            usd.add_droplets(frame, sim.droplets.positions, drop["velocity"], drop["radius"],
                             {k: drop[k] for k in ("volume", "surfactant_amount")})
            usd.save()
        record["frames"] = [f for f in record["frames"] if f["frame"] != frame] + [
            {"frame": frame, **_diag_json(sim)}]

    def checkpoint(frame: int) -> Path:
        path = out / "checkpoints" / f"checkpoint_{frame:05d}.npz"
        save_checkpoint(path, sim, frame, digest)
        if frame not in record["checkpoints"]:
            record["checkpoints"].append(frame)
        return path

    def save_record(status: str) -> None:
        record["status"] = status
        record["timings"] = {**sim.timings, "wall_s": time.perf_counter() - wall}
        atomic_write_text(out / "run.json", json.dumps(_jsonable(record), indent=1) + "\n")

    frame = first
    snapshot = _snapshot(sim)
    try:
        if not resume:
            write_frame(0)
            checkpoint(0)
            save_record("running")
        while frame < total:
            sim.advance(scene.output.frame_time)
            frame += 1
            write_frame(frame)
            snapshot = _snapshot(sim)
            if frame % scene.output.checkpoint_every == 0 or frame == total:
                checkpoint(frame)
            save_record("running")
            progress.frame(frame, sim, first)
            if on_frame is not None:
                on_frame(frame, sim)
    except KeyboardInterrupt:
        # the checkpoint holds the last complete frame, so that a resumed run equals an
        # uninterrupted one
        _restore_snapshot(sim, snapshot)
        record["interrupted_checkpoint"] = str(checkpoint(frame))
        save_record("interrupted")
        raise
    except Exception:
        try:
            save_record("failed")
        except OSError:
            pass
        raise
    save_record("complete")
    return record
