"""One declaration per parameter: a dataclass field whose metadata carries its unit, bounds,
description and scene key.

``FilmParameters``, ``TopologyParameters`` and every force term (``lamella.terms``) declare their
parameters with ``parameter(...)``; ``check(instance)`` enforces the bounds on construction, and
the scene layer generates its tables, their JSON Schema and ``docs/scene-format.md`` from the same
metadata (``lamella.scene.schema``). A new parameter therefore appears in scene files, checks and
docs by itself.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Any

import numpy as np

__all__ = ["Bounds", "check", "describe", "parameter", "parameters_of"]


@dataclass(frozen=True)
class Bounds:
    """Allowed values: gt / ge / lt / le limits (None: unbounded); ``integer`` asks for an int."""

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    integer: bool = False

    def allows(self, value: float) -> bool:
        return ((self.gt is None or value > self.gt) and (self.ge is None or value >= self.ge)
                and (self.lt is None or value < self.lt) and (self.le is None or value <= self.le))

    def text(self, name: str, unit: str) -> str:
        """The bounds as a user reads them: 'a finite value > 0 kg/m^3', '0 < courant <= 1'."""
        unit_text = f" {unit}" if unit not in ("", "-") else ""
        lower = [(op, limit) for op, limit in ((">", self.gt), (">=", self.ge))
                 if limit is not None]
        upper = [(op, limit) for op, limit in (("<", self.lt), ("<=", self.le))
                 if limit is not None]
        if lower and upper:
            (lo_op, lo), (hi_op, hi) = lower[0], upper[0]
            lo_op = {">": "<", ">=": "<="}[lo_op]
            return f"{lo:g} {lo_op} {name} {hi_op} {hi:g}{unit_text}"
        what = "an integer" if self.integer else "a finite value"
        parts = [f"{op} {limit:g}" for op, limit in lower + upper]
        return f"{what} {parts[0]}{unit_text}" if parts else what


def parameter(default: Any = MISSING, *, unit: str, description: str, gt: float | None = None,
              ge: float | None = None, lt: float | None = None, le: float | None = None,
              integer: bool = False, scene: str | None = None, optional: bool = False,
              default_factory: Any = MISSING) -> Any:
    """A dataclass field for a parameter.

    Args:
        default: its default value.
        unit: SI unit ('-' for dimensionless, '' for flags, names and choices).
        description: what it is, one or two sentences (it becomes the scene file's docs).
        gt, ge, lt, le: bounds of a number (checked by ``check``).
        integer: an integer count.
        scene: its key in scene files, 'table.key' (default: decided by the owner, see
            ``lamella.scene.schema``); '-' keeps it out of scene files.
        optional: None is allowed (e.g. 'default: derived').
    """
    metadata = {"unit": unit, "description": description,
                "bounds": Bounds(gt, ge, lt, le, integer), "scene": scene, "optional": optional}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def parameters_of(cls_or_instance: Any) -> tuple[Field, ...]:
    """The fields of a parameter dataclass that were declared with ``parameter``."""
    return tuple(f for f in fields(cls_or_instance) if "unit" in f.metadata)


def describe(f: Field) -> str:
    """A field's description with its unit and bounds, for docs and error messages."""
    meta = f.metadata
    unit = meta["unit"]
    bounds: Bounds = meta["bounds"]
    extra = bounds.text(f.name, unit) if any(
        v is not None for v in (bounds.gt, bounds.ge, bounds.lt, bounds.le)) else ""
    return meta["description"] + (f" Allowed: {extra}." if extra else "")


def _is_real(value: object) -> bool:
    """A real number (NumPy scalars included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def check(instance: Any) -> None:
    """ValueError ``name: value; allowed: ...`` for the first field of ``instance`` outside its
    declared bounds (numbers must be finite; flags must be bools; enums are parsed by their
    owner before this check)."""
    for f in parameters_of(instance):
        value = getattr(instance, f.name)
        meta = f.metadata
        bounds: Bounds = meta["bounds"]
        if value is None and meta["optional"]:
            continue
        if isinstance(f.default, bool):
            if not isinstance(value, bool | np.bool_):
                raise ValueError(f"{f.name}: {value!r}; allowed: true or false")
            continue
        if isinstance(f.default, enum.Enum | tuple):  # choices and vectors: parsed by the owner
            continue
        if bounds.integer:
            ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and \
                bounds.allows(value)
        else:
            ok = _is_real(value) and math.isfinite(value) and bounds.allows(value)
        if not ok:
            allowed = bounds.text(f.name, meta["unit"])
            if meta["optional"]:
                allowed += " or None"
            raise ValueError(f"{f.name}: {value!r}; allowed: {allowed}")
