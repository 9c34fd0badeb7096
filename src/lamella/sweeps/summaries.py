"""Summaries of a run folder: one number from a time series of its diagnostics (``run.json``'s
frames) or of a measure of its frame files, by a statistic over a window.

Series: a diagnostics key of ``Simulation.diagnostics`` (SI units), with ``[k]`` for an entry of
a list (``gas_pressure_excess[0]``, Pa) and ``.name`` for an entry of a table
(``events.ruptures``); or a frame measure ``frame:NAME`` read from ``frames/frame_NNNNN.vtp``:
``hole_radius`` (m, ``lamella.measure.hole_radius`` about the first rupture's centre, else the
origin), ``l2_amplitude`` and ``mean_radius`` (m, ``lamella.analytic.shape_amplitude``).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

__all__ = ["DIAGNOSTICS", "FRAME_MEASURES", "check_series", "summarize"]

DIAGNOSTICS = ("time", "steps", "dt", "particle_count", "liquid_volume", "surfactant_amount",
               "droplet_count", "droplet_volume", "droplet_surfactant_amount", "kinetic_energy",
               "air_kinetic_energy", "surface_energy", "gas_energy", "energy", "momentum",
               "max_speed", "gas_pressure_excess", "gas_volume", "mean_thickness",
               "min_thickness", "max_thickness", "events")
"""The numeric diagnostics of a frame in run.json (``Simulation.diagnostics``)."""
FRAME_MEASURES = ("hole_radius", "l2_amplitude", "mean_radius")
_SERIES = re.compile(r"(?P<key>[a-z_]+)(?:\[(?P<index>\d+)\]|\.(?P<entry>[a-z_]+))?")


def check_series(text: str) -> str | None:
    """What is wrong with a series name (None: nothing)."""
    if text.startswith("frame:"):
        if text[6:] in FRAME_MEASURES:
            return None
        return f"unknown frame measure; allowed: {', '.join('frame:' + m for m in FRAME_MEASURES)}"
    match = _SERIES.fullmatch(text)
    if match is None or match["key"] not in DIAGNOSTICS:
        return (f"unknown series; allowed: a diagnostics key ({', '.join(DIAGNOSTICS)}), with "
                "[k] for a list's entry or .name for a table's, or "
                f"{', '.join('frame:' + m for m in FRAME_MEASURES)}")
    return None


def _diagnostic(frames: list[dict], text: str) -> np.ndarray:
    match = _SERIES.fullmatch(text)
    values = []
    for frame in frames:
        value = frame.get(match["key"], math.nan)
        if match["index"] is not None:
            k = int(match["index"])
            value = value[k] if isinstance(value, list) and k < len(value) else math.nan
        elif match["entry"] is not None:
            value = value.get(match["entry"], math.nan) if isinstance(value, dict) else math.nan
        values.append(float(value) if isinstance(value, int | float) else math.nan)
    return np.asarray(values)


def _frame_measure(folder: Path, record: dict, frames: list[dict], name: str) -> np.ndarray:
    from lamella.analytic import shape_amplitude
    from lamella.measure import hole_radius
    from lamella.render.frames import read_frame

    ruptures = record.get("scene", {}).get("events", {}).get("ruptures") or []
    center = ruptures[0]["center"] if ruptures else (0.0, 0.0, 0.0)
    values = []
    for frame in frames:
        path = folder / "frames" / f"frame_{frame['frame']:05d}.vtp"
        positions = read_frame(path)[0]
        if name == "hole_radius":
            values.append(hole_radius(positions, center))
        else:
            mean, amplitude = shape_amplitude(positions)
            values.append(amplitude if name == "l2_amplitude" else mean)
    return np.asarray(values)


def _statistic(stat: str, times: np.ndarray, values: np.ndarray) -> float:
    from lamella.measure import oscillation_frequency

    if len(values) == 0:
        return math.nan
    if stat == "first":
        return float(values[0])
    if stat == "last":
        return float(values[-1])
    if stat in ("min", "max", "mean"):
        return float(getattr(np, stat)(values))
    if stat == "slope":
        return float(np.polyfit(times, values, 1)[0]) if len(values) >= 2 else math.nan
    omega = oscillation_frequency(times, values)
    return omega / (2 * math.pi) if stat == "frequency" else omega


def summarize(folder: str | Path, record: dict, summaries: dict) -> tuple[dict, list[str]]:
    """The summaries (name -> number, NaN where one cannot be computed) of the run folder
    ``folder`` whose run record is ``record``, for ``summaries`` (name -> a
    ``lamella.sweeps.spec.Summary``), and one note per NaN saying why (a frame measure of a run
    without frame files, output.vtk = false, is one: the run itself stays complete)."""
    folder = Path(folder)
    frames = sorted(record.get("frames", []), key=lambda f: f["frame"])
    times = np.asarray([f["time"] for f in frames], dtype=float)
    cache: dict[str, np.ndarray] = {}
    out, notes = {}, []
    for name, summary in summaries.items():
        series = summary.series
        if series not in cache:
            try:
                cache[series] = (_frame_measure(folder, record, frames, series[6:])
                                 if series.startswith("frame:") else _diagnostic(frames, series))
            except (OSError, ValueError) as exc:  # a frame file missing (output.vtk off), damaged
                cache[series] = exc
        values = cache[series]
        if isinstance(values, Exception):
            out[name] = math.nan
            notes.append(f"{name}: {series} cannot be read: {values}")
            continue
        keep = np.isfinite(values) & (times >= summary.from_time)
        if summary.to_time is not None:
            keep &= times <= summary.to_time
        if summary.values_between is not None:
            low, high = summary.values_between
            keep &= (values >= low) & (values <= high)
        value = _statistic(summary.stat, times[keep], values[keep])
        if not math.isfinite(value):
            notes.append(f"{name}: {summary.stat} of {series} over {int(keep.sum())} frames "
                         "is not defined (too few frames in the window, or no oscillation)")
        out[name] = value
    return out, notes
