"""Operator accuracy report: every operator form measured on a sphere and a plane against the
exact answer (``lamella accuracy``, ``make demo``).

Sphere: radius 5 cm, Fibonacci lattice jittered by 0.2 spacing, at R/dx = 20, 40, 80. Plane: a
1 cm disk held by a ring, spacing 0.25 mm, the same jitter (the rim ring stays on the wire).
Errors are relative: RMS over particles for fields, max or median where said.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lamella import sample
from lamella.state import ParticleFlag
from lamella.surface import PointSurface

__all__ = ["Row", "format_report", "plane_rows", "sphere_rows"]

SPHERE_RADIUS = 0.05  # m
DISK_RADIUS = 0.01  # m
THICKNESS = 5e-7  # m
JITTER = 0.2  # of the spacing


@dataclass(frozen=True)
class Row:
    """One measured quantity: what, on which sampling, the error, and what it is compared with."""

    surface: str
    count: int
    quantity: str
    form: str
    error: float
    metric: str


def _rms(error: np.ndarray, exact: np.ndarray) -> float:
    return float(np.sqrt(np.mean(error**2)) / np.sqrt(np.mean(exact**2)))


def sphere_rows(ratios: tuple[int, ...] = (20, 40, 80), seed: int = 1) -> list[Row]:
    """Normals, curvature, thickness, gradient and Laplacians on jittered spheres."""
    rows: list[Row] = []
    radius = SPHERE_RADIUS
    for ratio in ratios:
        state = sample.sphere(radius, radius / ratio, THICKNESS, seed=seed, jitter=JITTER)
        surface = PointSurface(state)
        label = f"sphere R/dx={ratio}"
        n = state.count

        def add(quantity: str, form: str, error: float, metric: str, n: int = n,
                label: str = label) -> None:
            rows.append(Row(label, n, quantity, form, error, metric))

        exact_normals = state.positions / radius
        cosine = np.clip(np.einsum("ij,ij->i", surface.normals, exact_normals), -1.0, 1.0)
        add("normal", "PCA", float(np.degrees(np.arccos(cosine)).max()), "max angle, deg")
        kappa = surface.mean_curvature()
        add("mean curvature 2/R", "height fit", float(np.abs(kappa * radius / 2 - 1).max()),
            "max rel.")
        lb_x = surface.laplacian(state.positions, form="brookshaw")
        kappa_paper = -np.einsum("ij,ij->i", lb_x, surface.normals)
        add("mean curvature 2/R", "-LB(x).n brookshaw",
            float(np.abs(kappa_paper * radius / 2 - 1).max()), "max rel.")
        thickness = surface.thickness() / THICKNESS - 1
        add("thickness h0", "sum V W", float(np.median(np.abs(thickness))), "median rel.")
        z = state.positions[:, 2]
        exact_grad = np.array([0.0, 0.0, 1.0]) - (z / radius)[:, None] * exact_normals
        for form in ("corrected", "difference", "symmetric"):
            grad = surface.gradient(z, form=form)
            add("gradient of z", form, _rms(grad - exact_grad, exact_grad), "RMS rel.")
        y20 = 0.5 * (3 * (z / radius) ** 2 - 1)
        exact_lb = -6.0 / radius**2 * y20
        for form in ("corrected", "fit", "brookshaw"):
            add("Laplacian of Y_2^0", form, _rms(surface.laplacian(y20, form=form) - exact_lb,
                                                 exact_lb), "RMS rel.")
        for form in ("corrected", "paper"):
            div = surface.divergence(exact_grad, form=form)
            exact_div = -2.0 * z / radius**2  # div_s(grad_s z) = LB z, z is a degree-1 harmonic
            add("divergence of grad z", form, _rms(div - exact_div, exact_div), "RMS rel.")
    return rows


def plane_rows(seed: int = 2) -> list[Row]:
    """Gradient, divergence, Laplacian and thickness on a jittered disk, interior and rim."""
    state = sample.disk(DISK_RADIUS, 2.5e-4, THICKNESS, seed=seed, jitter=JITTER)
    surface = PointSurface(state)
    n = state.count
    p = state.positions
    r = np.linalg.norm(p[:, :2], axis=1)
    rim = r > DISK_RADIUS - surface.support_radius
    rows: list[Row] = []

    def add(quantity: str, form: str, error: np.ndarray, where: str, metric: str) -> None:
        mask = rim if where == "rim" else ~rim
        value = float(np.median(error[mask]) if metric.startswith("median") else
                      error[mask].max())
        rows.append(Row(f"disk ({where})", n, quantity, form, value, metric))

    f = 3.0 * p[:, 0] - 2.0 * p[:, 1]
    for form in ("corrected", "difference", "symmetric"):
        error = np.abs(surface.gradient(f, form=form) - [3.0, -2.0, 0.0]).max(axis=1) / 3.0
        for where in ("interior", "rim"):
            add("gradient of a linear field", form, error, where, "max rel.")
    u = np.column_stack([2.0 * p[:, 0] + p[:, 1], 0.5 * p[:, 1], np.zeros(n)])
    for form in ("corrected", "paper"):
        error = np.abs(surface.divergence(u, form=form) - 2.5) / 2.5
        for where in ("interior", "rim"):
            add("divergence of a linear field", form, error, where, "max rel.")
    q = (p[:, 0] ** 2 + p[:, 1] ** 2) / DISK_RADIUS**2
    for form in ("corrected", "fit", "brookshaw"):
        error = np.abs(surface.laplacian(q, form=form) * DISK_RADIUS**2 / 4 - 1)
        add("Laplacian of x^2 + y^2", form, error, "interior", "max rel.")
    on_wire = state.has_flag(ParticleFlag.RIM)
    for compensated in (True, False):
        error = np.abs(surface.thickness(compensated=compensated) / THICKNESS - 1)
        form = "mirror ghosts" if compensated else "uncompensated"
        rows.append(Row("disk (interior)", n, "thickness h0", form,
                        float(np.median(error[~rim])), "median rel."))
        rows.append(Row("disk (on the wire)", n, "thickness h0", form,
                        float(np.median(error[on_wire])), "median rel."))
    return rows


def format_report(rows: list[Row]) -> str:
    """A fixed-width table of the rows."""
    header = ("surface", "N", "quantity", "form", "error", "metric")
    table = [(r.surface, str(r.count), r.quantity, r.form, f"{r.error:.2e}", r.metric)
             for r in rows]
    widths = [max(len(line[k]) for line in [header, *table]) for k in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(line, widths, strict=True)).rstrip()
             for line in [header, *table]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def report() -> str:
    """The full report as text."""
    intro = (
        "lamella operator accuracy: jittered samplings (0.2 spacing), support 3 spacings, "
        "Wendland C2.\nSphere R = 5 cm; disk R = 1 cm held by a ring. Exact answers: "
        "kappa = 2/R, LB Y_2^0 = -6/R^2 Y_2^0,\nlinear fields exact, h = h0 = 500 nm.\n"
    )
    return intro + "\n" + format_report(sphere_rows()) + "\n\n" + format_report(plane_rows())
