"""Argument checks shared by the public functions: errors name the argument, the value and what
is allowed, so that nothing invalid reaches a Numba kernel."""

from __future__ import annotations

import enum
import math
from typing import TypeVar

import numpy as np

__all__ = ["as_array", "parse_enum", "positive", "require_finite"]

E = TypeVar("E", bound=enum.Enum)


def as_array(
    name: str,
    value: object,
    *,
    ndim: int,
    width: int | None = None,
    count: int | None = None,
) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of the expected shape, else ValueError.

    Args:
        name: the argument's name, for the message.
        ndim: 1 for (N,), 2 for (N, width).
        width: the second dimension when ndim == 2.
        count: the expected N, if known.
    """
    try:
        array = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as a float64 array ({exc})") from None
    expected = "(N,)" if ndim == 1 else f"(N, {width})"
    if count is not None:
        expected = expected.replace("N", str(count))
    if array.ndim != ndim or (ndim == 2 and array.shape[1] != width):
        raise ValueError(f"{name}: shape {array.shape}; allowed: {expected}")
    if count is not None and array.shape[0] != count:
        raise ValueError(f"{name}: shape {array.shape}; allowed: {expected}")
    return array


def require_finite(name: str, array: np.ndarray) -> None:
    """ValueError naming the first non-finite entry of ``array``."""
    bad = ~np.isfinite(array)
    if bad.any():
        index = np.argwhere(bad)[0]
        where = int(index[0]) if index.size == 1 else tuple(int(k) for k in index)
        raise ValueError(
            f"{name}: non-finite value {float(array[tuple(index)])!r} at index {where}; "
            "allowed: finite numbers"
        )


def positive(name: str, value: object, unit: str) -> float:
    """``value`` as a finite float > 0, else ValueError naming the unit."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: {value!r} is not a number; allowed: a finite value > 0 {unit}"
        ) from None
    if not math.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name}: {number!r}; allowed: a finite value > 0 {unit}")
    return number


def parse_enum(enum_type: type[E], value: object, name: str) -> E:
    """The member of ``enum_type`` whose value is ``value`` (or ``value`` itself), else a
    ValueError naming ``name`` and listing the allowed values."""
    if isinstance(value, enum_type):
        return value
    try:
        return enum_type(value)
    except ValueError:
        allowed = ", ".join(repr(member.value) for member in enum_type)
        raise ValueError(f"{name}: {value!r}; allowed: {allowed}") from None
