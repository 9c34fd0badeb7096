"""Load a scene from a preset name or a TOML file, apply ``key.path=value`` overrides, validate.

Every error is a ``SceneError`` (a ValueError) that names the file, the key path, the value and
what is allowed, one line per problem; an unknown key comes with a did-you-mean suggestion. A
file that is not UTF-8 text (a binary file) is one such line too.

Loading runs the tables' own checks and the cheap cross-checks of
``lamella.scene.builders.scene_problems`` (no particles are made);
``lamella.scene.builders.prepare_simulation`` adds those that need the particles (``lamella
validate`` and ``lamella run`` both run it).
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from lamella.scene.schema import Scene, scene_model

__all__ = ["QUALITIES", "SceneError", "load_scene", "parse_override", "preset_names",
           "preset_path"]

PRESETS = Path(__file__).parent / "presets"
QUALITIES = ("default", "paper")
"""Preset variants: 'default' (a few thousand particles, minutes on a laptop) and 'paper' (the
paper's particle count and kind of initial conditions, in ``presets/paper``; hours on 2 cores,
each file's header says how long)."""
MAX_SCENE_BYTES = 1 << 20  # a scene is a few kB: a larger file is something else (read no more)


class SceneError(ValueError):
    """A scene that cannot be used, with a message that says where and why."""


def _folder(quality: str) -> Path:
    if quality not in QUALITIES:
        raise SceneError(f"--quality {quality!r}: allowed: {', '.join(QUALITIES)}")
    return PRESETS if quality == "default" else PRESETS / quality


def preset_names(quality: str = "default") -> list[str]:
    """The names of the shipped presets of ``quality`` (``QUALITIES``), sorted."""
    return sorted(p.stem for p in _folder(quality).glob("*.toml"))


def preset_path(name: str, quality: str = "default") -> Path:
    """The TOML file of preset ``name`` in its ``quality`` variant; SceneError listing the
    presets if there is none."""
    path = _folder(quality) / f"{name}.toml"
    if not path.is_file():
        names = preset_names(quality)
        close = difflib.get_close_matches(name, names, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        what = "presets" if quality == "default" else f"presets with a {quality!r} variant"
        raise SceneError(f"{name!r} is neither a scene file nor a preset{hint}; {what}: "
                         f"{', '.join(names)}")
    return path


def parse_override(text: str) -> tuple[str, Any]:
    """``key.path=value`` from the command line: the value is read as a TOML value (numbers,
    booleans, strings in quotes, arrays), else as a number if Python reads it as one (``.5``,
    ``1.``), else taken as a bare string; so that an override keeps its type (the scene's
    types are strict: ``"3"`` is no integer)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise SceneError(f"--set {text!r}: allowed: key.path=value, e.g. solver.courant=0.5")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = _number(value.strip())
    return key.strip(), parsed


def _number(text: str) -> Any:
    """``text`` as an int or a float if Python reads it as one, else ``text``."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            continue
    return text


def _apply(raw: dict, key: str, value: Any, source: str) -> None:
    parts = key.split(".")
    node = raw
    for depth, part in enumerate(parts[:-1]):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise SceneError(f"{source}: override {key!r}: {'.'.join(parts[:depth + 1])} is "
                             "not a table")
        node = child
    node[parts[-1]] = value


def _model_at(loc: tuple, root: type[BaseModel] | None = None) -> type[BaseModel] | None:
    """The model class of the table at ``loc`` of ``root`` (default: the scene model), for
    did-you-mean."""
    model: Any = scene_model() if root is None else root
    keyed = False  # the next part is a key of a table of tables (dict[str, Model])
    for part in loc:
        if isinstance(part, int) or keyed:
            keyed = False
            continue
        field = model.model_fields.get(part) if isinstance(model, type) else None
        if field is None:
            return None
        annotation = field.annotation
        keyed = any(getattr(a, "__origin__", None) is dict
                    for a in (annotation, *getattr(annotation, "__args__", ())))
        candidates = [annotation, *getattr(annotation, "__args__", ())]
        for args in list(candidates):
            candidates.extend(getattr(args, "__args__", ()))
        model = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)),
                     None)
        if model is None:
            return None
    return model


_WANTED = {  # pydantic's type errors (strict: no coercion) -> what a scene file must hold
    "float_type": "a number (a TOML integer or float, not in quotes)",
    "int_type": "an integer (a TOML integer: no quotes, no decimal point)",
    "bool_type": "true or false (not in quotes)",
    "string_type": "a string in quotes",
    "tuple_type": "an array",
    "list_type": "an array",
    "model_type": "a table",
    "dict_type": "a table",
}
_TOML_TYPES = {str: "a string", bool: "a boolean", int: "an integer", float: "a float",
               list: "an array", dict: "a table"}


def describe_error(error: dict, source: str, root: type[BaseModel] | None = None) -> str:
    """One line for one pydantic error of a TOML file ``source`` validated by ``root`` (default:
    the scene model): the file, the key path, the value and what is allowed."""
    loc = tuple(error["loc"])
    path = ".".join(str(p) for p in loc) or "(top level)"
    kind = error["type"]
    if kind == "extra_forbidden":
        parent = _model_at(loc[:-1], root)
        names = list(parent.model_fields) if parent else []
        close = difflib.get_close_matches(str(loc[-1]), names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return f"{source}: {path}: unknown key{hint} (allowed: {', '.join(names)})"
    if kind == "missing":
        return f"{source}: {path}: required key is missing"
    value = error.get("input")
    if kind in _WANTED:
        return (f"{source}: {path}: {value!r} is {_TOML_TYPES.get(type(value), 'a value')}; "
                f"allowed: {_WANTED[kind]}")
    message = error["msg"]
    if kind == "value_error":
        message = message.removeprefix("Value error, ")
    return f"{source}: {path}: {message} (value {value!r})"


def validate(raw: Mapping, source: str) -> Scene:
    """A Scene from a parsed TOML document; SceneError listing every problem otherwise (the
    tables' own checks, then those across tables and against the particles:
    ``lamella.scene.builders.scene_problems``)."""
    try:
        scene = scene_model().model_validate(raw)
    except ValidationError as exc:
        lines = [describe_error(e, source) for e in exc.errors()]
        raise SceneError("\n".join(lines)) from None
    from lamella.scene.builders import scene_problems  # builders imports this module

    problems = scene_problems(scene)
    if problems:
        raise SceneError("\n".join(f"{source}: {line}" for line in problems))
    return scene.loaded_from(source)


def load_scene(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None,
               quality: str = "default") -> Scene:
    """The validated scene of a preset name (its ``quality`` variant, ``QUALITIES``) or a TOML
    file, with ``overrides`` (dotted keys, as ``--set``) applied before validation."""
    path = Path(name_or_path)
    if not path.suffix == ".toml" and not path.exists():
        path = preset_path(str(name_or_path), quality)
    elif quality != "default":
        _folder(quality)
        raise SceneError(f"{path}: --quality {quality} chooses a preset's variant; allowed "
                         "with a preset name, not a scene file")
    source = str(path)
    raw = read_toml(path)
    for key, value in (overrides or {}).items():
        _apply(raw, key, value, source)
    return validate(raw, source)


def read_toml(path: Path, what: str = "scene") -> dict:
    """The parsed TOML document of a ``what`` file (a scene, a sweep) of at most
    ``MAX_SCENE_BYTES``; SceneError naming the file when it cannot be read, is too large, is not
    UTF-8 text or not TOML."""
    source = str(path)
    try:
        with path.open("rb") as file:
            data = file.read(MAX_SCENE_BYTES + 1)
    except OSError as exc:
        raise SceneError(f"{source}: cannot be read ({exc.strerror})") from None
    if len(data) > MAX_SCENE_BYTES:
        raise SceneError(f"{source}: more than {MAX_SCENE_BYTES} bytes, not a {what} file; "
                         f"allowed: a TOML {what} file (a few kilobytes)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{source}: not a text file (byte 0x{data[exc.start]:02x} at offset "
                         f"{exc.start} is not UTF-8); allowed: a TOML {what} file in UTF-8"
                         ) from None
    if "\x00" in text:
        raise SceneError(f"{source}: not a text file (a NUL byte at offset "
                         f"{data.index(0)}); allowed: a TOML {what} file in UTF-8")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{source}: not valid TOML: {exc}") from None
