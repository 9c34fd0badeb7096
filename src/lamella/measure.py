"""Measurements on time series and frames that the validation tests and ``lamella sweep`` share:
zero crossings and an oscillation's frequency, the radius of a hole in a film."""

from __future__ import annotations

import numpy as np

__all__ = ["hole_radius", "oscillation_frequency", "zero_crossings"]


def zero_crossings(times, signal) -> np.ndarray:
    """Times (s) where the signal changes sign, by linear interpolation."""
    s = np.asarray(signal)
    k = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0)
    return np.asarray(times)[k] - s[k] * (np.asarray(times)[k + 1] - np.asarray(times)[k]) / (
        s[k + 1] - s[k])


def oscillation_frequency(times, signal) -> float:
    """Angular frequency (rad/s) of an oscillating signal sampled at ``times`` (s): pi over the
    mean time between the zero crossings of the signal minus its mean (as the l = 2 validation
    measures it); NaN with fewer than two crossings."""
    s = np.asarray(signal, dtype=float)
    crossings = zero_crossings(times, s - np.mean(s))
    if len(crossings) < 2:
        return float("nan")
    return float(np.pi / np.mean(np.diff(crossings)))


def hole_radius(positions: np.ndarray, center=(0.0, 0.0, 0.0)) -> float:
    """Distance (m) in the x-y plane from ``center`` (m) to the nearest particle of
    ``positions`` (m, (N, 3)): the radius of a hole opened about the vertical axis through
    ``center`` (the Taylor-Culick validation's innermost particle)."""
    offset = np.asarray(positions)[:, :2] - np.asarray(center, dtype=float)[:2]
    return float(np.hypot(offset[:, 0], offset[:, 1]).min())
