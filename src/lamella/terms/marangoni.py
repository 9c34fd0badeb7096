"""Marangoni force and the free-edge closure of its pair form.

The tangential acceleration 2 grad_s(gamma) / (rho h), discretised in one of two forms
(``MarangoniForm``):

- symmetric (default): the momentum-conserving SPH pair form of the 2-D pressure
  P = 2 (gamma_max - gamma) + p_b, a = -grad_s(P) / (rho h) (``physics.marangoni``). The
  reference is the film's LARGEST tension gamma_max of the step, not gamma0: P >= p_b then, with a
  mean close to p_b (the discrete form's spurious stiffness grows with the mean of P); a
  constant reference has no gradient, so the force is the same. With ``pressure_reference``
  'mean' it is the area-weighted mean tension (P of both signs; ``PressureReference``). The
  rims' mirror ghosts take part as sources. At free edges (``topology.edges``) the pair form's
  outward push of P is cancelled and the edge's tension 2 gamma per edge length acts instead,
  with the rim's shock viscosity.
- corrected: 2 grad(gamma) / (rho h) with the corrected gradient (exact at rest, unstable on
  disordered flat films, docs/design/dynamics.md).

Bound 'marangoni': dx / sqrt((E_max + p_b) / (rho h_min)), the in-plane elastic wave.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from lamella._validate import parse_enum
from lamella.parameters import parameter
from lamella.physics.marangoni import pair_pressure_acceleration
from lamella.physics.surfactant import elasticity
from lamella.terms.base import Term
from lamella.topology.edges import (
    dilated,
    edge_traction,
    rows_subset,
    shock_viscosity_acceleration,
)

__all__ = ["Marangoni", "MarangoniForm", "PressureReference"]


class MarangoniForm(enum.Enum):
    """How the tangential (Marangoni) force is discretised."""

    SYMMETRIC = "symmetric"  # pair form of 2 (gamma_max - gamma) + p_b: conservative, regular
    CORRECTED = "corrected"  # 2 grad(gamma) / (rho h), corrected gradient: exact at rest, but
    # unstable on disordered flat films (docs/design/dynamics.md)


class PressureReference(enum.Enum):
    """The constant tension gamma_ref of the pair form's 2-D pressure 2 (gamma_ref - gamma) + p_b.
    A constant has no gradient, but the pair form of a uniform pressure P resists the shear of
    the particle arrangement, with a rigidity that grows with P: the slow buoyant flow of a
    Rayleigh-Taylor film ran at 0.81 of its rate with the largest tension as reference (P about
    1e-4 N/m at the step, hydrostatically) and 0.97 with the mean (docs/design/dynamics.md)."""

    LARGEST = "largest"  # gamma_max of the step: P >= p_b everywhere (no tensile instability)
    MEAN = "mean"  # the area-weighted mean tension: P of both signs, mean p_b; needs
    # another regulariser than p_b (solver.shifting)


@dataclass(frozen=True)
class Marangoni(Term):
    """The Marangoni force (see the module docstring), (N, 3) m/s^2."""

    name = "marangoni"

    form: MarangoniForm | str = parameter(
        MarangoniForm.SYMMETRIC, unit="", scene="solver.marangoni_form",
        description="'symmetric': the pair form of the 2-D pressure 2 (gamma_max - gamma) + "
        "p_b (momentum-conserving, keeps particles regular); 'corrected': 2 grad(gamma) / "
        "(rho h) with the corrected gradient (no spurious flow at rest, unstable on disordered "
        "flat films).")
    background_pressure: float = parameter(
        0.01, unit="N/m", ge=0, scene="solver.background_pressure",
        description="p_b: a constant 2-D pressure added to the tangential pair force; its "
        "gradient is zero, it only keeps the particles regular.")
    pressure_reference: PressureReference | str = parameter(
        PressureReference.LARGEST, unit="", scene="solver.pressure_reference",
        description="gamma_ref of the pair form's pressure 2 (gamma_ref - gamma) + p_b: "
        "'largest' (the film's largest tension: the pressure is >= p_b) or 'mean' (the "
        "area-weighted mean tension: the pressure's mean is p_b, so the pair form's spurious "
        "shear rigidity is least; for films kept regular by solver.shifting).")

    def __post_init__(self) -> None:
        object.__setattr__(self, "form", parse_enum(MarangoniForm, self.form, "marangoni_form"))
        object.__setattr__(self, "pressure_reference", parse_enum(
            PressureReference, self.pressure_reference, "pressure_reference"))
        super().__post_init__()

    def acceleration(self, model, state, ws):
        p, film, surface = model.params, state.film, ws.surface
        if self.form is MarangoniForm.CORRECTED:
            rho_h = p.density * ws.thickness
            return (2.0 / rho_h)[:, None] * surface.gradient(ws.surface_tension)
        thickness, kind = ws.thickness, p.kernel.code
        tension = ws.surface_tension
        if self.pressure_reference is PressureReference.MEAN:
            reference = float(np.sum(ws.areas * tension) / np.sum(ws.areas))
        else:
            reference = float(tension.max())
        pressure = 2.0 * (reference - tension) + self.background_pressure
        acc = surface.source_sum(pair_pressure_acceleration, (thickness, pressure, film.volumes),
                                 film.positions, surface.tangent1, surface.tangent2,
                                 film.volumes, thickness, pressure, p.density,
                                 surface.support_radius, kind)
        acc += free_edge_acceleration(model, state, ws, pressure)
        return acc

    def dt_bounds(self, model, state, ws):
        p = model.params
        modulus = float(elasticity(ws.concentration, p.equation_of_state, p.temperature,
                                   p.saturation_concentration, p.collapse_concentration).max()
                        ) + self.background_pressure
        if modulus <= 0.0:
            return {}
        return {"marangoni": model.spacing / math.sqrt(
            modulus / (p.density * ws.thickness.min()))}


def free_edge_acceleration(model, state, ws, pressure: np.ndarray) -> np.ndarray:
    """Tension on free edges and the rim's shock viscosity (``topology.edges``), (N, 3) m/s^2;
    zero on films without free edges. ``pressure``: the pair form's 2-D pressure P, (N,) N/m."""
    p, film, surface = model.params, state.film, ws.surface
    weight = ws.edge_weight
    if not weight.any():
        return np.zeros((film.count, 3))
    nb = surface.neighbors
    omega = dilated(nb.offsets, nb.indices, weight)
    rows = np.flatnonzero(omega > 0.0)
    thickness = ws.thickness
    offsets, indices = rows_subset(nb.offsets, nb.indices, rows)
    unit_push = np.zeros((film.count, 3))  # the pair form's push at P = 1 on the rows
    unit_push[rows] = pair_pressure_acceleration(
        offsets, indices, film.positions, film.volumes, thickness, np.ones(film.count),
        film.volumes, film.positions[rows], surface.tangent1[rows], surface.tangent2[rows],
        film.volumes[rows], thickness[rows], np.ones(rows.size), p.density,
        surface.support_radius, p.kernel.code)
    acc = edge_traction(omega, unit_push, ws.inward, pressure, ws.surface_tension, thickness,
                        ws.areas, p.density, conserve=not ws.wire.any())
    alpha = model.topology.shock_viscosity
    if alpha > 0.0:
        signal = np.sqrt(2.0 * ws.surface_tension.max() / (p.density * thickness))
        acc += shock_viscosity_acceleration(
            nb.offsets, nb.indices, film.positions, film.velocities, surface.tangent1,
            surface.tangent2, film.volumes, thickness, weight, signal, alpha,
            0.5 * surface.support_radius, surface.support_radius, p.kernel.code)
    return acc
