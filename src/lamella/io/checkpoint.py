"""Checkpoints: a ``SimState`` to an ``.npz`` file and back, bit for bit.

The file holds the film's arrays, the droplets', each gas's particle indices, the stored derived
fields (``SimState.fields`` says why they are stored), and one JSON ``meta`` entry with the clock
(floats as hex, so that they round-trip exactly), the event counts, the random stream's state and
the gases' scalars, plus a SHA-256 digest of all of it that ``load_checkpoint`` verifies. Files
are written to a temporary name and renamed (``io.atomic``). ``allow_pickle`` is off: loading a
checkpoint runs no code from it.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from lamella.droplets import DropletState
from lamella.io.atomic import atomic_path
from lamella.model import Model, wire_mask
from lamella.physics.gas import EnclosedGas
from lamella.state import Clock, FilmState, SimState
from lamella.workspace import Fields

__all__ = ["CHECKPOINT_FORMAT", "CheckpointError", "jsonable", "load_checkpoint",
           "save_checkpoint"]

CHECKPOINT_FORMAT = 2
"""2: the fields are named as ``lamella.workspace.Fields`` names them (1: the first names)."""
_FILM_FIELDS = ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
                "surfactant_amount", "flags")
_DROPLET_FIELDS = ("positions", "velocities", "volumes", "surfactant_amount")


class CheckpointError(ValueError):
    """A checkpoint that is missing, truncated, corrupted or from another scene."""


def jsonable(value: Any) -> Any:
    """``value`` with enums, NumPy arrays and scalars turned into JSON types."""
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def _digest(arrays: dict[str, np.ndarray], meta: str) -> str:
    h = hashlib.sha256(meta.encode())
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(np.ascontiguousarray(arrays[name]).tobytes())
    return h.hexdigest()


def _version() -> str:
    from lamella import __version__

    return __version__


def save_checkpoint(path: Path, state: SimState, frame: int, scene_hash: str) -> None:
    """Write ``state`` as output frame ``frame`` of the scene ``scene_hash`` to ``path``
    (.npz), atomically."""
    arrays = {name: getattr(state.film, name) for name in _FILM_FIELDS}
    arrays.update({f"droplet_{name}": getattr(state.droplets, name) for name in _DROPLET_FIELDS})
    for k, gas in enumerate(state.gases):
        arrays[f"gas{k}_particles"] = gas.particles
    if state.fields is not None:
        arrays.update({f"field_{name}": value for name, value in state.fields.arrays().items()})
    clock = state.clock
    meta = json.dumps(jsonable({
        "format": CHECKPOINT_FORMAT, "lamella": _version(), "scene_hash": scene_hash,
        "frame": frame, "time": clock.time.hex(), "steps": clock.steps, "dt": clock.dt.hex(),
        "dt_bound": clock.dt_bound, "last_acceleration": clock.last_acceleration.hex(),
        "events": state.events, "spacing": state.film.spacing, "film_gone": state.film_gone,
        "random_state": state.rng.bit_generator.state,
        "gas": [{"outside_pressure": g.outside_pressure.hex(), "constant": g.constant.hex(),
                 "adiabatic_index": g.adiabatic_index.hex(),
                 "pressure_excess": g.pressure_excess.hex(), "volume": g.volume.hex(),
                 "reference": None if g.reference is None else [v.hex() for v in g.reference]}
                for g in state.gases],
    }), sort_keys=True)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.frombuffer(meta.encode(), dtype=np.uint8),
             digest=np.frombuffer(_digest(arrays, meta).encode(), dtype=np.uint8), **arrays)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(buffer.getvalue())


def load_checkpoint(path: Path, model: Model, scene_hash: str,
                    events: tuple[str, ...] = ()) -> tuple[SimState, int]:
    """The ``SimState`` stored at ``path`` and its output frame index.

    The film may hold another number of particles than the model's initial film (topology
    changes), and other gases; its wire particles (RIM or FIXED) must be the model's, in their
    order. ``events``: the event names of this lamella (counts added since the file was
    written start at 0).

    CheckpointError if the file is missing, truncated, corrupted (checksum), of another format
    or of another scene, or its wire particles or gas indices do not fit.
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
    clock = Clock(time=float.fromhex(meta["time"]), steps=meta["steps"],
                  dt=float.fromhex(meta["dt"]), dt_bound=meta["dt_bound"],
                  last_acceleration=float.fromhex(meta["last_acceleration"]))
    film = FilmState(**{name: contents[name] for name in _FILM_FIELDS},
                     rims=model.rims_at(clock.time), spacing=meta["spacing"])
    wires = int(np.count_nonzero(wire_mask(film)))
    if wires != model.wire_count:
        raise CheckpointError(f"{path}: {wires} wire particles (RIM or FIXED); the scene has "
                              f"{model.wire_count}")
    for k in range(len(meta["gas"])):
        particles = contents[f"gas{k}_particles"]
        if particles.size and not 0 <= particles.min() <= particles.max() < film.count:
            raise CheckpointError(f"{path}: gas{k}_particles: indices outside the "
                                  f"{film.count} particles")
    droplets = DropletState(*(contents[f"droplet_{name}"] for name in _DROPLET_FIELDS))
    gases = [EnclosedGas(
        contents[f"gas{k}_particles"], float.fromhex(g["outside_pressure"]),
        float.fromhex(g["constant"]), float.fromhex(g["adiabatic_index"]),
        float.fromhex(g["pressure_excess"]), float.fromhex(g["volume"]),
        None if g["reference"] is None else np.array([float.fromhex(v) for v in g["reference"]]),
    ) for k, g in enumerate(meta["gas"])]
    stored = {name[6:]: contents[name] for name in contents if name.startswith("field_")}
    names = [f.name for f in dataclasses.fields(Fields)]
    if stored and (sorted(stored) != sorted(names)
                   or any(len(v) != film.count for v in stored.values())):
        raise CheckpointError(f"{path}: its stored fields ({', '.join(sorted(stored))}) are not "
                              f"the {film.count} particles' {', '.join(names)}")
    fields = Fields(**stored) if stored else None
    rng = np.random.default_rng()
    rng.bit_generator.state = meta["random_state"]
    state = SimState(film=film, droplets=droplets, gases=gases, clock=clock,
                     events={**dict.fromkeys(events, 0), **meta["events"]}, rng=rng,
                     film_gone=bool(meta["film_gone"]), fields=fields)
    return state, int(meta["frame"])
