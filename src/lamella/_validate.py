"""Argument checks shared by the public functions: errors name the argument, the value and what
is allowed, so that nothing invalid reaches a Numba kernel."""

from __future__ import annotations

import enum
import math
from typing import TypeVar

import numpy as np

__all__ = ["as_array", "as_triangles", "parse_enum", "positive", "require_finite", "seed",
           "unit_normals"]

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


def seed(value: object, name: str = "seed") -> int:
    """``value`` as a seed of NumPy's generators: an integer >= 0 (not a bool), else ValueError
    naming ``name``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer) \
            or value < 0:
        raise ValueError(f"{name}: {value!r}; allowed: an integer >= 0")
    return int(value)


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


def as_triangles(name: str, value: object, n_vertices: int | None = None) -> np.ndarray:
    """``value`` as (T, 3) int64 vertex indices of triangles (integral floats accepted; an empty
    input gives (0, 3)), each row of three different indices >= 0 and below ``n_vertices`` if
    given, else ValueError naming ``name``."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as an integer array ({exc})") from None
    if array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name}: shape {array.shape}; allowed: (T, 3)")
    if array.dtype.kind not in "iu":
        if array.dtype.kind == "f" and np.all(np.isfinite(array)) and np.all(
                array == np.round(array)):
            array = array.astype(np.int64)
        else:
            raise ValueError(f"{name}: dtype {array.dtype}; allowed: integer vertex indices")
    array = array.astype(np.int64)
    if array.size:
        if array.min() < 0:
            raise ValueError(f"{name}: negative vertex index {int(array.min())}")
        if n_vertices is not None and array.max() >= n_vertices:
            raise ValueError(
                f"{name}: vertex index {int(array.max())} out of range for {n_vertices} "
                "vertices"
            )
        degenerate = (array[:, 0] == array[:, 1]) | (array[:, 1] == array[:, 2]) | (
            array[:, 2] == array[:, 0])
        if degenerate.any():
            raise ValueError(
                f"{name}: row {int(np.flatnonzero(degenerate)[0])} repeats a vertex"
            )
    return array


def unit_normals(name: str, normals: np.ndarray) -> np.ndarray:
    """The (N, 3) float rows of ``normals`` scaled to unit length, else ValueError naming
    ``name`` and the first zero row."""
    length = np.linalg.norm(normals, axis=1)
    if length.size and length.min() <= 0.0:
        i = int(np.argmin(length))
        raise ValueError(f"{name}: particle {i} has a zero normal; allowed: non-zero vectors")
    return normals / length[:, None]
