"""The step's checks: non-finite values and speeds above ``FilmParameters.max_speed``."""

from __future__ import annotations

import numpy as np

from lamella.backends.numba.fields import all_finite, row_lengths
from lamella.errors import SimulationError

__all__ = ["check_fields"]


def check_fields(step: int, max_speed: float, **fields: np.ndarray) -> None:
    """SimulationError for the first non-finite value of the named fields (in the order given)
    and, if a 'velocity' is given, for a speed above ``max_speed`` (m/s)."""
    for name, values in fields.items():
        if values.flags.c_contiguous and all_finite(values):
            continue
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.argwhere(bad)[0][0])
            raise SimulationError(step, name.replace("_", " "), i, "is not finite")
    if "velocity" in fields:
        speed = row_lengths(fields["velocity"])
        i = int(np.argmax(speed))
        if speed[i] > max_speed:
            raise SimulationError(step, "speed", i, f"is {speed[i]:.4g} m/s, above "
                                  f"max_speed {max_speed} m/s")
