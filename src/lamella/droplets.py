"""Droplets: liquid that has left the film, as a separate set of lumped spherical drops.

Each droplet is one sphere of liquid (volume V, radius r = (3 V / (4 pi))^(1/3)) that moves with
one velocity: gravity (turning, if the scene turns it) and the air's drag act on it (scene forces
act on the film only), two droplets that touch (|x_i - x_j| < r_i + r_j) coalesce into one, and
a droplet that touches the film merges back into it. Coalescence and merging conserve volume,
surfactant and momentum exactly (sums, and the mass-weighted mean velocity).

Why lumped drops and not a resolved 3-D SPH fluid (docs/design/topology.md): a film particle of
a 500 nm film at 0.3-0.7 mm spacing holds 4e-14 to 2e-13 m^3 of liquid, a sphere of 20-40 um
radius, 10-30 times smaller than the film's spacing. A weakly compressible SPH fluid resolving
such drops needs a sound speed of about 10 x the rim speed (130 m/s) and dt = 0.4 r / c of about
1e-7 s, a hundred times below the film's step; a drop's own capillary time sqrt(rho r^3 /
gamma) is about 1e-5 s, so a drop relaxes to a sphere within a film step, which is what the
lumped model assumes.

Drag (SI, on a sphere of radius r in air of density rho_a and viscosity mu_a):
    F = -6 pi mu_a r v (1 + 0.15 Re^0.687),  Re = 2 r rho_a |v| / mu_a   (Schiller-Naumann)
taken implicitly in the step (exact decay for the linear part), so it stays stable for the
smallest drops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lamella._validate import as_array, require_finite

__all__ = ["DropletState", "coalesce", "drag_factor"]


@dataclass(eq=False)
class DropletState:
    """Droplets, structure-of-arrays (M droplets, M >= 0).

    Attributes:
        positions: (M, 3) centres, m.
        velocities: (M, 3) velocities, m/s.
        volumes: (M,) liquid volume of each droplet, m^3 (> 0).
        surfactant_amount: (M,) surfactant carried, mol (>= 0).
    """

    positions: np.ndarray
    velocities: np.ndarray
    volumes: np.ndarray
    surfactant_amount: np.ndarray

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=np.float64).reshape(-1, 3)
        m = self.positions.shape[0]
        self.velocities = np.asarray(self.velocities, dtype=np.float64).reshape(-1, 3)
        self.volumes = np.asarray(self.volumes, dtype=np.float64).reshape(-1)
        self.surfactant_amount = np.asarray(self.surfactant_amount, dtype=np.float64).reshape(-1)
        for name in ("velocities", "volumes", "surfactant_amount"):
            if getattr(self, name).shape[0] != m:
                raise ValueError(f"{name}: {getattr(self, name).shape[0]} rows; allowed: {m} "
                                 "(one per droplet)")
        if m:
            as_array("positions", self.positions, ndim=2, width=3)
            require_finite("velocities", self.velocities)
            if not np.all(self.volumes > 0.0):
                raise ValueError("volumes: allowed: > 0 m^3 for every droplet")
            if not np.all(self.surfactant_amount >= 0.0):
                raise ValueError("surfactant_amount: allowed: >= 0 mol for every droplet")

    @classmethod
    def empty(cls) -> DropletState:
        """No droplets."""
        return cls(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0))

    @property
    def count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def radii(self) -> np.ndarray:
        """(M,) sphere radius of each droplet, m."""
        return np.cbrt(3.0 * self.volumes / (4.0 * math.pi))

    def copy(self) -> DropletState:
        return DropletState(self.positions.copy(), self.velocities.copy(), self.volumes.copy(),
                            self.surfactant_amount.copy())

    def append(self, positions, velocities, volumes, surfactant_amount) -> DropletState:
        """A new state with these droplets added at the end."""
        return DropletState(np.concatenate([self.positions, np.reshape(positions, (-1, 3))]),
                            np.concatenate([self.velocities, np.reshape(velocities, (-1, 3))]),
                            np.concatenate([self.volumes, np.ravel(volumes)]),
                            np.concatenate([self.surfactant_amount, np.ravel(surfactant_amount)]))

    def select(self, keep: np.ndarray) -> DropletState:
        """The droplets where the boolean mask ``keep`` is true."""
        return DropletState(self.positions[keep], self.velocities[keep], self.volumes[keep],
                            self.surfactant_amount[keep])


def drag_factor(radii: np.ndarray, speeds: np.ndarray, dt: float, air_density: float,
                air_viscosity: float, density: float) -> np.ndarray:
    """(M,) factor by which the air's drag scales each droplet's velocity over ``dt``:
    exp(-dt / tau), tau = m / (6 pi mu_a r (1 + 0.15 Re^0.687)) (Schiller-Naumann), s.

    Args: radii, m; speeds, m/s; dt, s; air_density, kg/m^3; air_viscosity, Pa s; density:
    the liquid's, kg/m^3.
    """
    if air_viscosity <= 0.0 or radii.size == 0:
        return np.ones_like(radii)
    reynolds = 2.0 * radii * air_density * speeds / air_viscosity
    mass = density * 4.0 / 3.0 * math.pi * radii**3
    rate = 6.0 * math.pi * air_viscosity * radii * (1.0 + 0.15 * reynolds**0.687) / mass
    return np.exp(-dt * rate)


def coalesce(drops: DropletState) -> tuple[DropletState, int]:
    """Merge every group of touching droplets (|x_i - x_j| < r_i + r_j, transitively) into one
    at the group's centre of mass, with the summed volume and surfactant and the
    momentum-conserving velocity; returns the new state and the number of merges."""
    m = drops.count
    if m < 2:
        return drops, 0
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    radii = drops.radii
    tree = cKDTree(drops.positions)
    pairs = tree.query_pairs(2.0 * float(radii.max()), output_type="ndarray")
    if pairs.size == 0:
        return drops, 0
    gap = np.linalg.norm(drops.positions[pairs[:, 0]] - drops.positions[pairs[:, 1]], axis=1)
    pairs = pairs[gap < radii[pairs[:, 0]] + radii[pairs[:, 1]]]
    if pairs.size == 0:
        return drops, 0
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    groups, label = connected_components(graph, directed=False)
    volume = np.bincount(label, drops.volumes, groups)
    amount = np.bincount(label, drops.surfactant_amount, groups)
    x = np.stack([np.bincount(label, drops.volumes * drops.positions[:, d], groups)
                  for d in range(3)], axis=1) / volume[:, None]
    v = np.stack([np.bincount(label, drops.volumes * drops.velocities[:, d], groups)
                  for d in range(3)], axis=1) / volume[:, None]
    return DropletState(x, v, volume, amount), m - groups
