"""Checkpoints: a ``SimState`` to an ``.npz`` file and back, bit for bit.

The file holds the film's arrays (with the particles' ids and, in ``meta``, the next id: format
4), the droplets', each gas's particle indices and mesh (format 3 added them),
the stored derived fields (``SimState.fields`` says why they are stored), and one JSON ``meta``
entry with the clock (floats as hex, so that they round-trip exactly), the event counts, the
random stream's state and the gases' scalars, plus a SHA-256 digest of all of it that
``load_checkpoint`` verifies. Files are written to a temporary name and renamed
(``io.atomic``). ``allow_pickle`` is off: loading a checkpoint runs no code from it.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import io
import json
import math
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from lamella.droplets import DropletState
from lamella.io.atomic import atomic_path
from lamella.model import Model
from lamella.physics.gas import EnclosedGas
from lamella.state import Clock, FilmState, SimState
from lamella.workspace import Fields

__all__ = ["CHECKPOINT_FORMAT", "CheckpointError", "checkpoint_digest", "jsonable",
           "load_checkpoint", "save_checkpoint"]

CHECKPOINT_FORMAT = 4
"""2: the fields are named as ``lamella.workspace.Fields`` names them (1: the first names)."""
_FILM_FIELDS = ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
                "surfactant_amount", "flags")
_DROPLET_FIELDS = ("positions", "velocities", "volumes", "surfactant_amount")
MAX_FRAME = 10**8
"""The largest output frame number a checkpoint may hold (no run writes that many frames)."""
_META_KEYS = ("format", "lamella", "scene_hash", "frame", "time", "steps", "dt", "dt_bound",
              "last_acceleration", "events", "spacing", "film_gone", "random_state", "gas",
              "next_id")
_GAS_KEYS = ("outside_pressure", "constant", "adiabatic_index", "pressure_excess", "volume",
             "volume_offset", "reference")
_NAME = re.compile(r"checkpoint_(\d+)\.npz")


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


def checkpoint_digest(arrays: dict[str, np.ndarray], meta: str) -> str:
    """The SHA-256 (hex) a checkpoint stores of its ``meta`` text and arrays."""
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
    arrays["ids"] = state.film.ids
    arrays.update({f"droplet_{name}": getattr(state.droplets, name) for name in _DROPLET_FIELDS})
    for k, gas in enumerate(state.gases):
        arrays[f"gas{k}_particles"] = gas.particles
        arrays[f"gas{k}_triangles"] = (np.full((0, 3), -1, dtype=np.int64)
                                       if gas.triangles is None else gas.triangles)
    if state.fields is not None:
        arrays.update({f"field_{name}": value for name, value in state.fields.arrays().items()})
    clock = state.clock
    meta = json.dumps(jsonable({
        "format": CHECKPOINT_FORMAT, "lamella": _version(), "scene_hash": scene_hash,
        "frame": frame, "time": clock.time.hex(), "steps": clock.steps, "dt": clock.dt.hex(),
        "dt_bound": clock.dt_bound, "last_acceleration": clock.last_acceleration.hex(),
        "events": state.events, "spacing": state.film.spacing, "film_gone": state.film_gone,
        "next_id": state.film.next_id,
        "random_state": state.rng.bit_generator.state,
        "gas": [{"outside_pressure": g.outside_pressure.hex(), "constant": g.constant.hex(),
                 "adiabatic_index": g.adiabatic_index.hex(),
                 "pressure_excess": g.pressure_excess.hex(), "volume": g.volume.hex(),
                 "volume_offset": g.volume_offset.hex(),
                 "reference": None if g.reference is None else [v.hex() for v in g.reference]}
                for g in state.gases],
    }), sort_keys=True)
    buffer = io.BytesIO()
    digest = checkpoint_digest(arrays, meta).encode()
    np.savez(buffer, meta=np.frombuffer(meta.encode(), dtype=np.uint8),
             digest=np.frombuffer(digest, dtype=np.uint8), **arrays)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(buffer.getvalue())


def load_checkpoint(path: Path, model: Model, scene_hash: str,
                    events: tuple[str, ...] = (), *,
                    frame_time: float | None = None) -> tuple[SimState, int]:
    """The ``SimState`` stored at ``path`` and its output frame index.

    The film may hold another number of particles than the model's initial film (topology
    changes), and other gases; its wire particles (RIM or FIXED) must be the model's, in their
    order. ``events``: the event names of this lamella (counts added since the file was
    written start at 0). ``frame_time``: the run's output frame time (s); when given, the
    clock's time must be the frame number times it (to 1e-6 of a frame).

    CheckpointError (one line naming the file and the fault) if the file is missing,
    truncated, corrupted (checksum), of another format or of another scene; also for a file
    whose checksum matches but whose content is not what ``save_checkpoint`` writes (it may
    have been crafted): a meta entry missing or of the wrong type, a frame number that is
    negative, above ``MAX_FRAME``, other than the file name's (``checkpoint_NNNNN.npz``) or
    (with ``frame_time``) not the clock's time over the frame time, a time, dt or gas value
    that is not finite, an array missing, unknown, of another dtype or shape, or not finite,
    a state that ``FilmState``,
    ``DropletState`` or ``EnclosedGas`` refuse, or wire particles or gas indices that do not
    fit.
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
    except (KeyError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise CheckpointError(f"{path}: not a lamella checkpoint ({exc})") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path}: not a lamella checkpoint (its meta entry is a JSON "
                              f"{type(meta).__name__}, not an object)")
    if checkpoint_digest(contents, meta_text) != digest:
        raise CheckpointError(f"{path}: checksum mismatch: the file is corrupted")
    if meta.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')!r}; this lamella "
                              f"reads format {CHECKPOINT_FORMAT}")
    if meta.get("scene_hash") != scene_hash:
        raise CheckpointError(f"{path}: written for another scene (the scene or its overrides "
                              "changed since); start a new run or restore the scene")
    frame = _check_meta(path, meta)
    if frame_time is not None:
        time = float.fromhex(meta["time"])
        if abs(time - frame * frame_time) > 1e-6 * frame_time:
            raise _bad(path, f"frame {frame} at t = {time!r} s, but frame {frame} is at "
                       f"{frame * frame_time!r} s ({frame_time!r} s per frame)")
    _check_arrays(path, contents, meta)
    try:
        state = _state(path, contents, meta, model, events)
    except CheckpointError:
        raise
    except (ValueError, TypeError, KeyError, OverflowError) as exc:
        raise CheckpointError(f"{path}: not a valid lamella checkpoint ({exc})") from None
    return state, frame


def _bad(path: Path, what: str) -> CheckpointError:
    return CheckpointError(f"{path}: not a valid lamella checkpoint ({what})")


def _hex(path: Path, name: str, value: object, low: float = -math.inf,
         inclusive: bool = True) -> float:
    """The float stored as hex text ``value``; CheckpointError unless finite and >= (or >)
    ``low``."""
    try:
        number = float.fromhex(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise _bad(path, f"{name} is {value!r}, not a float in hex") from None
    if not math.isfinite(number) or number < low or (not inclusive and number == low):
        sign = ">=" if inclusive else ">"
        raise _bad(path, f"{name} is {number!r}; allowed: finite, {sign} {low}")
    return number


def _integer(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_meta(path: Path, meta: object) -> int:
    """The checked output frame number of ``meta``; CheckpointError for a missing or bad
    entry (``meta`` is a JSON object)."""
    missing = [key for key in _META_KEYS if key not in meta]
    if missing:
        raise _bad(path, f"meta lacks {', '.join(missing)}")
    steps, frame = meta["steps"], meta["frame"]
    if not _integer(steps) or steps < 0:
        raise _bad(path, f"steps is {steps!r}; allowed: an integer >= 0")
    if not _integer(frame) or not 0 <= frame <= MAX_FRAME:
        raise _bad(path, f"frame is {frame!r}; allowed: an integer from 0 to {MAX_FRAME}")
    named = _NAME.fullmatch(Path(path).name)
    if named and int(named[1]) != frame:
        raise _bad(path, f"it holds frame {frame}, its name says frame {int(named[1])}")
    if not _integer(meta["next_id"]) or meta["next_id"] < 1:
        raise _bad(path, f"next_id is {meta['next_id']!r}; allowed: an integer >= 1")
    _hex(path, "time", meta["time"], 0.0)
    _hex(path, "dt", meta["dt"], 0.0)
    _hex(path, "last_acceleration", meta["last_acceleration"], 0.0)
    if not isinstance(meta["dt_bound"], str):
        raise _bad(path, "dt_bound is not a string")
    events = meta["events"]
    if not isinstance(events, dict) or not all(
            isinstance(k, str) and _integer(v) and v >= 0 for k, v in events.items()):
        raise _bad(path, "events is not a table of counts >= 0")
    spacing = meta["spacing"]
    if spacing is not None and not (isinstance(spacing, int | float) and not
                                    isinstance(spacing, bool) and math.isfinite(spacing)
                                    and spacing > 0):
        raise _bad(path, f"spacing is {spacing!r}; allowed: a finite number > 0 (m) or null")
    if not isinstance(meta["film_gone"], bool):
        raise _bad(path, "film_gone is not true or false")
    if not isinstance(meta["random_state"], dict):
        raise _bad(path, "random_state is not a JSON object")
    gases = meta["gas"]
    if not isinstance(gases, list):
        raise _bad(path, "gas is not a list")
    for k, gas in enumerate(gases):
        if not isinstance(gas, dict) or any(key not in gas for key in _GAS_KEYS):
            raise _bad(path, f"gas[{k}] lacks one of {', '.join(_GAS_KEYS)}")
        for key in _GAS_KEYS[:-1]:
            _hex(path, f"gas[{k}].{key}", gas[key])
        reference = gas["reference"]
        if reference is not None:
            if not isinstance(reference, list):
                raise _bad(path, f"gas[{k}].reference is not a list")
            for i, value in enumerate(reference):
                _hex(path, f"gas[{k}].reference[{i}]", value)
    return frame


def _check_arrays(path: Path, contents: dict[str, np.ndarray], meta: dict) -> None:
    """CheckpointError unless ``contents`` holds exactly the arrays of a checkpoint, each of
    its dtype and shape, the floats finite."""
    vectors = ("positions", "velocities", "normals", "tangent1", "droplet_positions",
               "droplet_velocities", "field_inward",
               *(f"gas{k}_triangles" for k in range(len(meta["gas"]))))
    expected: dict[str, tuple[str, str]] = {  # name -> (dtype, rows: N film, M droplets, K any)
        **{name: ("<u4" if name == "flags" else "<f8", "N") for name in _FILM_FIELDS},
        "ids": ("<i8", "N"),
        **{f"droplet_{name}": ("<f8", "M") for name in _DROPLET_FIELDS},
        **{f"gas{k}_particles": ("int", "K") for k in range(len(meta["gas"]))},
        **{f"gas{k}_triangles": ("int", "K") for k in range(len(meta["gas"]))},
    }
    if any(name.startswith("field_") for name in contents):  # stored fields: all or none
        expected.update({f"field_{f.name}": ("|b1" if f.name == "defects" else "<f8", "N")
                         for f in dataclasses.fields(Fields)})
    missing = [name for name in expected if name not in contents]
    if missing:
        raise _bad(path, f"no array {', '.join(missing)}")
    extra = sorted(set(contents) - set(expected))
    if extra:
        raise _bad(path, f"unknown array {', '.join(extra)}")
    rows = {"N": contents["positions"].shape[0] if contents["positions"].ndim else 0,
            "M": (contents["droplet_positions"].shape[0]
                  if contents["droplet_positions"].ndim else 0)}
    if rows["N"] < 1:
        raise _bad(path, "the film has no particles")
    for name, (dtype, count) in expected.items():
        array = contents[name]
        if (array.dtype.kind not in "iu" or array.dtype.itemsize > 8 if dtype == "int"
                else array.dtype.str != dtype):
            allowed = "an integer type" if dtype == "int" else np.dtype(dtype).name
            raise _bad(path, f"{name} has dtype {array.dtype}; allowed: {allowed}")
        length = array.shape[0] if count == "K" and array.ndim else rows.get(count, -1)
        shape = (length, 3) if name in vectors else (length,)
        if array.shape != shape:
            symbol = {"N": "N", "M": "M", "K": "K"}[count]
            want = f"({symbol}, 3)" if name in vectors else f"({symbol},)"
            raise _bad(path, f"{name} has shape {array.shape}; expected {want} with "
                       f"{symbol} = {length}")
        if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
            row = int(np.flatnonzero(~np.isfinite(array.reshape(len(array), -1)).all(axis=1))[0])
            raise _bad(path, f"{name} is not finite at row {row}")


def _state(path: Path, contents: dict[str, np.ndarray], meta: dict, model: Model,
           events: tuple[str, ...]) -> SimState:
    """The SimState of checked ``contents`` and ``meta``."""
    clock = Clock(time=float.fromhex(meta["time"]), steps=meta["steps"],
                  dt=float.fromhex(meta["dt"]), dt_bound=meta["dt_bound"],
                  last_acceleration=float.fromhex(meta["last_acceleration"]))
    film = FilmState(**{name: contents[name] for name in _FILM_FIELDS},
                     rims=model.rims_at(clock.time), spacing=meta["spacing"],
                     ids=contents["ids"], next_id=meta["next_id"])
    droplets = DropletState(*(contents[f"droplet_{name}"] for name in _DROPLET_FIELDS))
    gases = [EnclosedGas(
        contents[f"gas{k}_particles"], float.fromhex(g["outside_pressure"]),
        float.fromhex(g["constant"]), float.fromhex(g["adiabatic_index"]),
        float.fromhex(g["pressure_excess"]), float.fromhex(g["volume"]),
        None if g["reference"] is None else np.array([float.fromhex(v) for v in g["reference"]]),
        contents[f"gas{k}_triangles"] if contents[f"gas{k}_triangles"].size else None,
        float.fromhex(g["volume_offset"]),
    ) for k, g in enumerate(meta["gas"])]
    problem = model.misfit(film, gases, "the scene")
    if problem is not None:
        raise CheckpointError(f"{path}: {problem}")
    stored = {name[6:]: contents[name] for name in contents if name.startswith("field_")}
    fields = Fields(**stored) if stored else None
    rng = np.random.default_rng()
    rng.bit_generator.state = meta["random_state"]
    return SimState(film=film, droplets=droplets, gases=gases, clock=clock,
                    events={**dict.fromkeys(events, 0), **meta["events"]}, rng=rng,
                    film_gone=bool(meta["film_gone"]), fields=fields)

