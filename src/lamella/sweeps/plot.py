"""``lamella sweep plot``: a summary against a varied key, the sweep's analytic law overlaid,
as PNG and SVG (matplotlib, Agg: no display needed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lamella.sweeps.batch import collect_rows
from lamella.sweeps.spec import SweepError

__all__ = ["plot_sweep"]


def plot_sweep(folder: str | Path, x: str, y: str, out: str | Path | None = None,
               log: bool | None = None) -> list[Path]:
    """Plot summary ``y`` of the complete cases of the sweep folder ``folder`` against the
    varied key ``x``, with every [[laws]] entry of the sweep for (x, y) as a line; write
    ``out`` (a path without suffix; default ``folder/plot_<y>_vs_<x>``) as .png and .svg and
    return both paths. ``log``: log-log axes (default: when x spans more than a factor 10).
    SweepError for an unknown key or summary, or no complete case."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from lamella.sweeps.laws import evaluate

    folder = Path(folder)
    manifest, spec, rows = collect_rows(folder)
    if x not in manifest["keys"]:
        raise SweepError(f"--x {x!r}: not a varied key of {folder}; allowed: "
                         f"{', '.join(manifest['keys'])}")
    if y not in spec.record:
        raise SweepError(f"--y {y!r}: not a summary of {folder}; allowed: "
                         f"{', '.join(spec.record) or '(none recorded)'}")
    points = sorted((float(r[x]), float(r[y])) for r in rows
                    if r["status"] == "complete" and isinstance(r[x], int | float)
                    and math.isfinite(float(r[y])))
    if not points:
        raise SweepError(f"{folder}: no complete case with a finite {y!r} to plot")
    xs, ys = np.array(points).T
    if log is None:
        log = xs.min() > 0 and xs.max() > 10 * xs.min() and ys.min() > 0
    figure = Figure(figsize=(5.0, 3.6), dpi=100)
    axes = figure.add_subplot()
    summary = spec.record[y]
    unit = f" ({summary.unit})" if summary.unit else ""
    axes.plot(xs, ys, "o", color="tab:blue", label=f"lamella ({len(xs)} cases)")
    for law in spec.laws:
        if law.x != x or law.y != y:
            continue
        dense = (np.geomspace(xs.min(), xs.max(), 200) if log and xs.min() > 0 else
                 np.linspace(xs.min(), xs.max(), 200))
        values = [evaluate(law.expression, {"x": float(v), **law.constants}) for v in dense]
        axes.plot(dense, values, "-", color="tab:red", label=law.label or law.expression)
    if log:
        axes.set_xscale("log")
        axes.set_yscale("log")
    axes.set_xlabel(x)
    axes.set_ylabel(f"{y}{unit}")
    axes.set_title(spec.sweep.name, fontsize=10)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    stem = Path(out) if out else folder / f"plot_{y}_vs_{x}"
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(stem.name + ".png"), stem.with_name(stem.name + ".svg")]
    for path in paths:
        figure.savefig(path, metadata={"Date": None} if path.suffix == ".svg" else None)
    return paths
