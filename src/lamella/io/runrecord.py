"""A run folder's record (``run.json``) read with checks, and the names of the files lamella
writes into a run folder.

``read_run_record`` is the one reader of ``run.json`` (``lamella run --resume``,
``lamella info``): a missing, empty, truncated, binary or foreign file is a ``RunRecordError``
with one line naming the file and what is wrong, never a ``json`` or ``KeyError`` traceback.

``lamella_files`` lists what ``lamella run`` writes in a run folder (by name:
``lamella.runner`` describes the files) apart from everything else, so that ``--overwrite``
deletes only lamella's files and refuses a folder that holds other things but no run.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

__all__ = ["RECORD_KEYS", "RunRecordError", "lamella_files", "read_run_record"]

RECORD_KEYS = ("lamella_version", "scene", "scene_hash", "frames", "checkpoints", "status")
"""The keys every ``run.json`` that lamella writes has."""

MAX_RECORD_BYTES = 1 << 30  # a run.json above 1 GiB is not lamella's (1,000 frames: ~1 MB)

_NUMBER = r"\d{5,}"
_TOP = {"run.json", "film.pvd", "droplets.pvd", "surface.pvd", "film.usdc"}
_IN_FOLDER = {
    "frames": re.compile(rf"(?:(?:frame|droplets|surface)_{_NUMBER}\.vtp|surface_{_NUMBER}\.ply"
                         rf"|film_{_NUMBER}\.usdc|film_manifest\.usda)"),
    "checkpoints": re.compile(rf"checkpoint_{_NUMBER}\.npz"),
}
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.tmp-\d+-[0-9a-f]+(?:\.\w+)?")  # io.atomic's names
_IGNORED = re.compile(r"\.lamella\.lock|\.lamella-probe-\d+")  # the run's lock and probe


class RunRecordError(ValueError):
    """A run folder's ``run.json`` (or another of its files) that cannot be read or used."""


def _where(error: json.JSONDecodeError) -> str:
    return f"line {error.lineno} column {error.colno}: {error.msg}"


def read_run_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The run record at ``path`` (a folder's ``run.json``), checked to be lamella's.

    Checked: the file is a readable UTF-8 JSON object of at most ``MAX_RECORD_BYTES``, with the
    ``RECORD_KEYS``; ``scene`` an object with ``scene.name`` a string; ``frames`` a list of
    objects with an integer ``frame`` >= 0 and a finite number ``time``; ``checkpoints`` a list
    of integers >= 0; ``status`` a string.

    Raises:
        RunRecordError: the file is missing, unreadable, empty, not UTF-8, not JSON (e.g.
            truncated) or not a lamella run record; one line naming the file and the fault.
    """
    file = Path(path)
    try:
        size = file.stat().st_size
        if size > MAX_RECORD_BYTES:
            raise RunRecordError(f"{file}: {size} bytes, not a lamella run record (at most "
                                 f"{MAX_RECORD_BYTES} bytes)")
        data = file.read_bytes()
    except FileNotFoundError:
        raise RunRecordError(f"{file}: no run record (the file does not exist)") from None
    except IsADirectoryError:
        raise RunRecordError(f"{file}: a folder, not a run record") from None
    except OSError as exc:
        raise RunRecordError(f"{file}: cannot read the run record ({exc.strerror})") from None
    if not data.strip():
        raise RunRecordError(f"{file}: the run record is empty (the file is damaged)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise RunRecordError(f"{file}: not a run record (byte {exc.start} is not UTF-8 text; "
                             "the file is damaged or binary)") from None
    try:
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise RunRecordError(f"{file}: not a readable run record (invalid JSON at "
                             f"{_where(exc)}; the file is damaged or truncated)") from None
    except RecursionError:
        raise RunRecordError(f"{file}: not a run record (nested too deeply)") from None
    _check_record(file, record)
    return record


def _check_record(file: Path, record: object) -> None:
    def bad(what: str) -> RunRecordError:
        return RunRecordError(f"{file}: not a lamella run record ({what})")

    if not isinstance(record, dict):
        raise bad(f"a JSON {type(record).__name__}, not an object")
    missing = [key for key in RECORD_KEYS if key not in record]
    if missing:
        raise bad(f"no {', '.join(missing)}")
    scene = record["scene"]
    if not (isinstance(scene, dict) and isinstance(scene.get("scene"), dict)
            and isinstance(scene["scene"].get("name"), str)):
        raise bad("scene.scene.name is not a string")
    frames = record["frames"]
    if not isinstance(frames, list):
        raise bad("frames is not a list")
    for index, entry in enumerate(frames):
        if not isinstance(entry, dict):
            raise bad(f"frames[{index}] is not an object")
        frame, time = entry.get("frame"), entry.get("time")
        if not isinstance(frame, int) or isinstance(frame, bool) or frame < 0:
            raise bad(f"frames[{index}].frame is {frame!r}, not an integer >= 0")
        if (not isinstance(time, int | float) or isinstance(time, bool)
                or time != time or time in (float("inf"), float("-inf"))):
            raise bad(f"frames[{index}].time is {time!r}, not a finite number")
    checkpoints = record["checkpoints"]
    if not isinstance(checkpoints, list) or not all(
            isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in checkpoints):
        raise bad("checkpoints is not a list of integers >= 0")
    if not isinstance(record["status"], str):
        raise bad("status is not a string")


def _ours(name: str, pattern: re.Pattern[str] | None) -> bool:
    """Whether ``name`` (in a folder with ``pattern``, or at the top if None) is lamella's."""
    temporary = _TEMPORARY.fullmatch(name)
    if temporary:
        name = temporary["name"]
    if pattern is None:
        return name in _TOP
    return pattern.fullmatch(name) is not None


def lamella_files(folder: str | os.PathLike[str]) -> tuple[list[Path], list[Path]]:
    """The files of the run folder ``folder`` that lamella writes, and every other entry.

    Lamella's: ``run.json``, ``film.pvd``, ``droplets.pvd``, ``surface.pvd``, ``film.usdc``;
    in ``frames/`` ``frame_NNNNN.vtp``, ``droplets_NNNNN.vtp``, ``surface_NNNNN.vtp``,
    ``surface_NNNNN.ply``, ``film_NNNNN.usdc`` and ``film_manifest.usda``; in ``checkpoints/``
    ``checkpoint_NNNNN.npz``; and the temporaries of all of these (``.NAME.tmp-PID-RANDOM``).
    The folders ``frames`` and ``checkpoints`` and the run's lock are in neither list; any
    other file, folder or link (also a link with a lamella name) is in the second.
    """
    root = Path(folder)
    ours: list[Path] = []
    others: list[Path] = []
    if not root.is_dir():
        return ours, others
    for entry in sorted(root.iterdir()):
        name = entry.name
        if _IGNORED.fullmatch(name):
            continue
        if name in _IN_FOLDER and entry.is_dir() and not entry.is_symlink():
            for inner in sorted(entry.iterdir()):
                plain = inner.is_file() and not inner.is_symlink()
                (ours if plain and _ours(inner.name, _IN_FOLDER[name]) else others).append(inner)
            continue
        plain = entry.is_file() and not entry.is_symlink()
        (ours if plain and _ours(name, None) else others).append(entry)
    return ours, others
