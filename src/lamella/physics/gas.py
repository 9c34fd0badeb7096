"""Enclosed gas of closed films (bubbles): p V = const (isothermal) or p V^k = const (adiabatic),
with the pressure advanced implicitly.

Gas volume from the particles by the divergence theorem: V = (1/3) sum_i A_i (x_i - c) . n_i
(c: the particles' centroid; any point gives the same V on a closed film, the centroid keeps the
round-off small). The excess pressure q = p_in - p_out pushes each particle along its normal with
the force q A_i n_i.

Implicit step (PHYSICS.md 3b: an explicit gas caps dt near 1.4e-5 s at any resolution). With
symplectic Euler, v' = v + dt (a + q A n / m) and x' = x + dt v', so the volume after the step,
linearised exactly as dV = sum_i A_i (x'_i - x_i) . n_i, is V(q) = V* + K q with
V* = V + dt sum_i A_i (v_i + dt a_i) . n_i and K = dt^2 sum_i A_i^2 / m_i (m_i the normal
inertia: film plus added air mass). The state law (p_out + q) V(q)^k = C is solved for q: in
closed form for k = 1, by Newton's method otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lamella._validate import positive

__all__ = ["EnclosedGas", "gas_volume"]

ATMOSPHERE = 101_325.0  # Pa


def gas_volume(positions: np.ndarray, normals: np.ndarray, areas: np.ndarray,
               reference: np.ndarray | None = None) -> float:
    """Volume enclosed by a closed film, m^3 (positive with outward normals), by the divergence
    theorem about ``reference`` (m; default the particles' centroid). A film closed by a plane
    wall (a half bubble) encloses the right volume when the reference lies on the wall: the wall
    adds (x - c) . n = 0."""
    centre = positions.mean(axis=0) if reference is None else reference
    return float(np.einsum("ij,ij->i", positions - centre, normals) @ areas / 3.0)


@dataclass
class EnclosedGas:
    """The gas inside one closed film.

    Attributes:
        particles: indices of the film particles that enclose it.
        outside_pressure: p_out, Pa (> 0).
        constant: C of the state law p V^k = C, Pa m^(3k); set by ``at_equilibrium`` or given.
        adiabatic_index: k = 1 (isothermal, default) or the gas's heat-capacity ratio (1.4 air).
        pressure_excess: q = p_in - p_out of the last step, Pa.
        volume: V of the last step, m^3.
        reference: point of the divergence theorem, m (None: the particles' centroid).
    """

    particles: np.ndarray
    outside_pressure: float = ATMOSPHERE
    constant: float = 0.0
    adiabatic_index: float = 1.0
    pressure_excess: float = 0.0
    volume: float = 0.0
    reference: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.particles = np.asarray(self.particles, dtype=np.int64)
        if self.particles.ndim != 1 or self.particles.size < 4:
            raise ValueError(f"particles: {self.particles.size} given; allowed: >= 4 indices")
        self.outside_pressure = positive("outside_pressure", self.outside_pressure, "Pa")
        if self.reference is not None:
            self.reference = np.asarray(self.reference, dtype=np.float64).reshape(3)
        if not 1.0 <= self.adiabatic_index <= 5.0 / 3.0:
            raise ValueError(f"adiabatic_index: {self.adiabatic_index!r}; allowed: 1 to 5/3")

    @classmethod
    def at_equilibrium(cls, particles: np.ndarray, positions: np.ndarray, normals: np.ndarray,
                       areas: np.ndarray, pressure_excess: float,
                       outside_pressure: float = ATMOSPHERE,
                       adiabatic_index: float = 1.0,
                       reference: np.ndarray | None = None) -> EnclosedGas:
        """Gas filling the film's current volume at p_out + ``pressure_excess`` (Pa), e.g. the
        Laplace pressure 4 gamma / R of a bubble at rest."""
        gas = cls(particles, outside_pressure, adiabatic_index=adiabatic_index,
                  reference=reference)
        idx = gas.particles
        volume = gas_volume(positions[idx], normals[idx], areas[idx], gas.reference)
        if not volume > 0.0:
            raise ValueError(f"particles: they enclose a volume of {volume!r} m^3; allowed: > 0 "
                             "(a closed film with outward normals)")
        gas.volume = volume
        gas.pressure_excess = float(pressure_excess)
        gas.constant = (outside_pressure + pressure_excess) * volume**adiabatic_index
        return gas

    def solve(self, volume_predicted: float, compliance: float) -> float:
        """q with (p_out + q) (V* + K q)^k = C, Pa; V* (m^3) and K (m^3/Pa) as in the module doc.

        The left side grows monotonically in q where both factors are positive, so the root is
        unique there: in closed form (without cancellation) for k = 1, else by Newton's method
        safeguarded by bisection inside that bracket.
        """
        p_out, c, k = self.outside_pressure, self.constant, self.adiabatic_index
        if compliance <= 0.0:
            return c / volume_predicted**k - p_out
        b = volume_predicted + compliance * p_out
        disc = b * b - 4.0 * compliance * (p_out * volume_predicted - c)
        root = 2.0 * (c - p_out * volume_predicted) / (b + math.sqrt(max(disc, 0.0)))
        if k == 1.0:
            return root

        def residual(q: float) -> tuple[float, float]:
            v = volume_predicted + compliance * q
            return (p_out + q) * v**k - c, v**k + (p_out + q) * k * v ** (k - 1.0) * compliance

        lo = max(-p_out, -volume_predicted / compliance)
        hi = max(root, 1.0)
        while residual(hi)[0] < 0.0:
            hi = 2.0 * hi + p_out
        q = min(max(root, lo), hi)
        for _ in range(200):
            g, dg = residual(q)
            if abs(g) <= 1e-14 * c:
                break
            if g > 0.0:
                hi = q
            else:
                lo = q
            step = q - g / dg
            q = step if lo < step < hi else 0.5 * (lo + hi)
        return q
