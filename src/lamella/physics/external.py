"""External accelerations: gravity, and a hook for scene forces (pokes, wind, rotating gravity).

A scene force is a callable ``force(time, state) -> (N, 3)`` returning an acceleration in m/s^2
(time in s, state the ``FilmState`` at the start of the step); it is added to gravity. A wrong
shape is a ValueError; a non-finite value surfaces as the solver's ``SimulationError`` for the
particle it hits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lamella.state import FilmState

__all__ = ["ExternalForce", "Poke", "external_acceleration"]

ExternalForce = Callable[[float, FilmState], np.ndarray]


def external_acceleration(gravity: tuple[float, float, float], forces: tuple[ExternalForce, ...],
                          time: float, state: FilmState) -> np.ndarray:
    """Gravity plus every scene force, (N, 3), m/s^2."""
    total = np.broadcast_to(np.asarray(gravity, dtype=np.float64), (state.count, 3)).copy()
    for force in forces:
        extra = np.asarray(force(time, state), dtype=np.float64)
        if extra.shape != (state.count, 3):
            raise ValueError(f"external force {force!r}: returned shape {extra.shape}; "
                             f"allowed: ({state.count}, 3) m/s^2")
        total += extra
    return total


@dataclass(frozen=True)
class Poke:
    """A Gaussian push: acceleration a0 exp(-|x - c|^2 / r^2) for time <= t < time + duration.

    Attributes: time and duration in s, center (3,) in m, radius in m, acceleration (3,) m/s^2.
    """

    time: float
    duration: float
    center: tuple[float, float, float]
    radius: float
    acceleration: tuple[float, float, float]

    def __call__(self, time: float, state: FilmState) -> np.ndarray:
        if not self.time <= time < self.time + self.duration:
            return np.zeros((state.count, 3))
        d2 = ((state.positions - np.asarray(self.center)) ** 2).sum(axis=1)
        return np.exp(-d2 / self.radius**2)[:, None] * np.asarray(self.acceleration)
