"""Integration kernels of the step: the normal/tangential split of an acceleration, the kick and
the drift, on flat (N, 3) float64 arrays.

These are streaming vector operations, bound by memory bandwidth: NumPy's vectorised loops run
them as fast as a Numba loop would, and give the bits the solver has always produced (a GPU back
end replaces them with device kernels of the same signatures).
"""

from __future__ import annotations

import numpy as np

__all__ = ["compose", "drift", "kick", "normal_component", "tangential_part"]


def normal_component(vectors: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """a . n per particle, (N,), units of ``vectors``."""
    return np.einsum("ij,ij->i", vectors, normals)


def tangential_part(vectors: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """a - (a . n) n per particle, (N, 3), units of ``vectors``."""
    return vectors - np.einsum("ij,ij->i", vectors, normals)[:, None] * normals


def compose(tangential: np.ndarray, normal: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """tangential + normal n, (N, 3)."""
    return tangential + normal[:, None] * normals


def kick(velocities: np.ndarray, accelerations: np.ndarray, dt: float) -> np.ndarray:
    """v + dt a, (N, 3) m/s (a new array); dt in s."""
    return velocities + dt * accelerations


def drift(positions: np.ndarray, velocities: np.ndarray, dt: float) -> np.ndarray:
    """x + dt v, (N, 3) m (a new array); dt in s."""
    return positions + dt * velocities
