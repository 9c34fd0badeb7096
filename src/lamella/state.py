"""The state of a simulation: exactly what a checkpoint holds.

- ``FilmState``: the film's particles, structure-of-arrays, float64. Derived quantities (the
  second tangent, neighbour lists, curvature) are not stored; they are computed from it
  (``tangent2`` and ``areas`` are properties).
- ``SimState``: the whole simulation at one instant: the film, the droplets, the gases, the
  clock, the event counts, the random stream, and the one derived thing that must be stored for a
  bit-exact resume (``SimState.fields``). ``lamella.io.checkpoint`` writes and reads it.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from lamella._validate import as_array, require_finite
from lamella.backends.numba.fields import row_lengths
from lamella.droplets import DropletState
from lamella.physics.gas import EnclosedGas

if TYPE_CHECKING:
    from lamella.boundary import Rim
    from lamella.workspace import Fields

__all__ = ["Clock", "FilmState", "ParticleFlag", "SimState"]


class ParticleFlag(enum.IntFlag):
    """Per-particle flags, stored as bits of ``FilmState.flags`` (uint32).

    In files they are written by name, never as integers.
    """

    NONE = 0
    RIM = 1  # sits on a wire frame (held by a boundary); its position is prescribed
    FIXED = 2  # position not integrated (obstacles, test fixtures)


UNIT_TOLERANCE = 1e-6  # allowed deviation of |normal| and |tangent1| from 1


@dataclass(eq=False)
class FilmState:
    """Particles on a film's mid-surface.

    Attributes (N particles):
        positions: (N, 3) mid-surface positions, m.
        velocities: (N, 3) velocities, m/s.
        normals: (N, 3) unit normals (oriented: outward for closed films).
        tangent1: (N, 3) unit first tangent, orthogonal to the normal; the second tangent is
            ``normal x tangent1`` (property ``tangent2``).
        volumes: (N,) liquid volume carried by each particle, m^3 (> 0).
        thickness: (N,) total film thickness carried by each particle (the advected thickness), m
            (> 0). The thickness measured from the particle distribution is
            ``PointSurface.thickness()``.
        surfactant_amount: (N,) surfactant carried by each particle, mol (>= 0).
        flags: (N,) uint32 bit set of ``ParticleFlag``.
        rims: wire frames that hold the film (geometry, not particle state); used for the rim
            compensation of the thickness.
        spacing: the nominal particle spacing the state was sampled at, m (sqrt of the area per
            particle), or None when unknown; then ``nominal_spacing`` estimates it.
        ids: (N,) int64 identity of each particle, kept while it lives (the output's ``id``,
            USD ``ids``: Houdini and Blender match points across frames by it); default 0..N-1.
            Merged particles keep the first one's id, a split particle's second half and other
            new particles get fresh ids from ``next_id``; an id is never reused.
        next_id: the id the next new particle gets (default: max(ids) + 1).
    """

    positions: np.ndarray
    velocities: np.ndarray
    normals: np.ndarray
    tangent1: np.ndarray
    volumes: np.ndarray
    thickness: np.ndarray
    surfactant_amount: np.ndarray
    flags: np.ndarray
    rims: tuple[Rim, ...] = field(default_factory=tuple)
    spacing: float | None = None
    ids: np.ndarray | None = None
    next_id: int | None = None

    def __post_init__(self) -> None:
        self.positions = as_array("positions", self.positions, ndim=2, width=3)
        n = self.positions.shape[0]
        if n == 0:
            raise ValueError("positions: empty point set (N = 0); a film needs N >= 1 particles")
        self.velocities = as_array("velocities", self.velocities, ndim=2, width=3, count=n)
        self.normals = as_array("normals", self.normals, ndim=2, width=3, count=n)
        self.tangent1 = as_array("tangent1", self.tangent1, ndim=2, width=3, count=n)
        self.volumes = as_array("volumes", self.volumes, ndim=1, count=n)
        self.thickness = as_array("thickness", self.thickness, ndim=1, count=n)
        self.surfactant_amount = as_array(
            "surfactant_amount", self.surfactant_amount, ndim=1, count=n
        )
        flags = np.asarray(self.flags)
        if flags.shape != (n,):
            raise ValueError(f"flags: shape {flags.shape}, expected ({n},)")
        if flags.size and (not np.issubdtype(flags.dtype, np.integer) or flags.min() < 0):
            raise ValueError("flags: must be non-negative integers (bits of ParticleFlag)")
        self.flags = np.ascontiguousarray(flags, dtype=np.uint32)
        for name in ("positions", "velocities", "normals", "tangent1", "volumes", "thickness",
                     "surfactant_amount"):
            require_finite(name, getattr(self, name))
        _require_positive("volumes", self.volumes, "m^3")
        _require_positive("thickness", self.thickness, "m")
        if self.surfactant_amount.min() < 0.0:
            i = int(np.argmin(self.surfactant_amount))
            raise ValueError(
                f"surfactant_amount: particle {i} has {float(self.surfactant_amount[i])!r} mol; "
                "allowed: >= 0"
            )
        _require_unit("normals", self.normals)
        _require_unit("tangent1", self.tangent1)
        dots = np.abs(np.einsum("ij,ij->i", self.normals, self.tangent1))
        if dots.max() > UNIT_TOLERANCE:
            i = int(np.argmax(dots))
            raise ValueError(
                f"tangent1: particle {i} is not orthogonal to its normal "
                f"(|n.t1| = {dots[i]:.3g}); allowed: <= {UNIT_TOLERANCE}"
            )
        if self.spacing is not None and not (np.isfinite(self.spacing) and self.spacing > 0):
            raise ValueError(f"spacing: {self.spacing!r}; allowed: a finite value > 0 (m) or None")
        self.rims = tuple(self.rims)
        ids = np.arange(n, dtype=np.int64) if self.ids is None else np.asarray(self.ids)
        if ids.shape != (n,) or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
            raise ValueError(f"ids: shape {ids.shape} of {ids.dtype}; allowed: ({n},) integers")
        self.ids = np.ascontiguousarray(ids, dtype=np.int64)
        highest = int(self.ids.max()) + 1
        self.next_id = highest if self.next_id is None else int(self.next_id)
        if self.next_id < highest:
            raise ValueError(f"next_id: {self.next_id}; allowed: > max(ids) = {highest - 1}")

    @property
    def count(self) -> int:
        """Number of particles."""
        return int(self.positions.shape[0])

    @property
    def areas(self) -> np.ndarray:
        """Film area of each particle, A_i = V_i / h_i, m^2 (from the advected thickness)."""
        return self.volumes / self.thickness

    @property
    def tangent2(self) -> np.ndarray:
        """Second unit tangent, normal x tangent1, (N, 3)."""
        return np.cross(self.normals, self.tangent1)

    @property
    def nominal_spacing(self) -> float:
        """Particle spacing, m: ``spacing`` if known, else sqrt of the median area per particle."""
        if self.spacing is not None:
            return float(self.spacing)
        return float(np.sqrt(np.median(self.areas)))

    def has_flag(self, flag: ParticleFlag) -> np.ndarray:
        """Boolean mask of the particles that carry ``flag``."""
        return (self.flags & np.uint32(flag)) != 0

    def copy(self) -> FilmState:
        """A deep copy (rims are immutable and shared)."""
        return FilmState(
            positions=self.positions.copy(),
            velocities=self.velocities.copy(),
            normals=self.normals.copy(),
            tangent1=self.tangent1.copy(),
            volumes=self.volumes.copy(),
            thickness=self.thickness.copy(),
            surfactant_amount=self.surfactant_amount.copy(),
            flags=self.flags.copy(),
            rims=self.rims,
            spacing=self.spacing,
            ids=self.ids.copy(),
            next_id=self.next_id,
        )

    @classmethod
    def from_points(
        cls,
        positions: np.ndarray,
        normals: np.ndarray,
        volumes: np.ndarray | float,
        thickness: np.ndarray | float,
        *,
        flags: np.ndarray | None = None,
        rims: Sequence[Rim] = (),
        spacing: float | None = None,
    ) -> FilmState:
        """A film at rest without surfactant from oriented points.

        Args:
            positions: (N, 3) positions, m.
            normals: (N, 3) normals (normalised here; zero vectors are an error).
            volumes: (N,) or scalar liquid volume per particle, m^3.
            thickness: (N,) or scalar film thickness, m.
            flags: optional (N,) ``ParticleFlag`` bits.
            rims: wire frames holding the film.
            spacing: nominal spacing, m, if known.
        """
        positions = as_array("positions", positions, ndim=2, width=3)
        n = positions.shape[0]
        normals = as_array("normals", normals, ndim=2, width=3, count=n)
        require_finite("normals", normals)
        norm = np.linalg.norm(normals, axis=1)
        if n and norm.min() <= 0.0:
            i = int(np.argmin(norm))
            raise ValueError(f"normals: particle {i} has a zero normal; allowed: non-zero vectors")
        normals = normals / norm[:, None]
        return cls(
            positions=positions,
            velocities=np.zeros((n, 3)),
            normals=normals,
            tangent1=orthogonal_tangent(normals),
            volumes=_per_particle("volumes", volumes, n, "m^3"),
            thickness=_per_particle("thickness", thickness, n, "m"),
            surfactant_amount=np.zeros(n),
            flags=np.zeros(n, dtype=np.uint32) if flags is None else flags,
            rims=tuple(rims),
            spacing=spacing,
        )


def _per_particle(name: str, value: object, n: int, unit: str) -> np.ndarray:
    """A scalar or an (n,) array of ``value`` as a new (n,) float64 array, else ValueError
    naming ``name`` and the allowed shape."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be read as numbers ({exc}); allowed: a number or "
                         f"shape ({n},), {unit}") from None
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.shape != (n,):
        raise ValueError(f"{name}: shape {array.shape}; allowed: a number or shape ({n},) "
                         f"(one value per particle), {unit}")
    return array.copy()


def orthogonal_tangent(normals: np.ndarray) -> np.ndarray:
    """A unit vector orthogonal to each unit normal (N, 3), continuous away from +-x."""
    helper = np.zeros_like(normals)
    use_x = np.abs(normals[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    t = helper - np.einsum("ij,ij->i", helper, normals)[:, None] * normals
    return t / np.linalg.norm(t, axis=1)[:, None]


def _require_positive(name: str, values: np.ndarray, unit: str) -> None:
    if values.min() <= 0.0:
        i = int(np.argmin(values))
        raise ValueError(f"{name}: particle {i} has {float(values[i])!r} {unit}; allowed: > 0")


def _require_unit(name: str, vectors: np.ndarray) -> None:
    err = np.abs(row_lengths(vectors) - 1.0)
    if err.max() > UNIT_TOLERANCE:
        i = int(np.argmax(err))
        raise ValueError(
            f"{name}: particle {i} has length {np.linalg.norm(vectors[i]):.6g}; "
            f"allowed: unit vectors (within {UNIT_TOLERANCE})"
        )


@dataclass(eq=False)
class Clock:
    """Where the simulation is in time.

    Attributes:
        time: simulated time, s.
        steps: steps taken since t = 0.
        dt: the last step's time step, s (0 before the first).
        dt_bound: the name of the bound that set it ('flexural', 'max_dt', 'given', ...).
        last_acceleration: the largest |a| of the free particles in the last step, m/s^2 (the
            'force' bound of the next dt).
    """

    time: float = 0.0
    steps: int = 0
    dt: float = 0.0
    dt_bound: str = ""
    last_acceleration: float = 0.0


@dataclass(eq=False)
class SimState:
    """A simulation at one instant: exactly what a checkpoint holds, and nothing else.

    Attributes:
        film: the film's particles.
        droplets: the liquid that has left the film.
        gases: the gas enclosed by each closed film (indices into the film's particles).
        clock: time, steps, the last dt and its bound.
        events: counts of what happened (``Simulation.events`` names them).
        rng: the random stream of stochastic scene forces.
        film_gone: the whole film has turned into droplets (steps move only the droplets).
        fields: the derived fields of the last geometry (``lamella.workspace.Fields``). They
            are stored, although derived, because the advected thickness (``film.thickness``)
            is rescaled after the geometry that measured them (``match_volume``): recomputing
            them from the rescaled film would not give the same bits, and a resumed run must
            equal an uninterrupted one. Everything else derived (neighbours, frames,
            curvature fit) is recomputed from ``film``.
    """

    film: FilmState
    droplets: DropletState = field(default_factory=DropletState.empty)
    gases: list[EnclosedGas] = field(default_factory=list)
    clock: Clock = field(default_factory=Clock)
    events: dict[str, int] = field(default_factory=dict)
    rng: np.random.Generator = field(default_factory=np.random.default_rng)
    film_gone: bool = False
    fields: Fields | None = None

    def copy(self) -> SimState:
        """A deep copy (the fields are never written to in place and are shared)."""
        rng = np.random.default_rng()
        rng.bit_generator.state = self.rng.bit_generator.state
        return SimState(
            film=self.film.copy(), droplets=self.droplets.copy(),
            gases=[dataclasses.replace(g, particles=g.particles.copy()) for g in self.gases],
            clock=dataclasses.replace(self.clock), events=dict(self.events), rng=rng,
            film_gone=self.film_gone, fields=self.fields)
