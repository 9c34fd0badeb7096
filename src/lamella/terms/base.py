"""The ``Term`` protocol: one force term of the film's momentum equation.

A term is a frozen dataclass whose fields are its parameters, each declared with
``lamella.parameters.parameter`` (unit, bounds, description, scene key), and one of three kinds:

- ``"force"``: ``acceleration(model, state, ws)`` returns (N, 3) m/s^2 (or None: nothing this
  step). The solver sums the force terms in registry order; the normal part of the sum is divided
  by the normal inertia (film plus air) and the tangential part by the film's.
- ``"normal"``: ``acceleration`` returns the normal acceleration per film mass, (N,) m/s^2, for
  stresses that act along the normal only (the capillary pressure).
- ``"filter"``: ``velocity_change(model, state, ws, velocities)`` returns (N, 3) m/s to subtract
  from the velocities after the kick (a regulariser).

``dt_bounds(model, state, ws)`` returns the term's stability bounds on dt, s, by name (before
the Courant factor). ``name`` is the term's key (scene table ``[terms.NAME]`` unless its fields
say otherwise); an ``optional`` term acts only when chosen (scene key ``enabled``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from lamella.parameters import check

if TYPE_CHECKING:
    from lamella.model import Model
    from lamella.state import SimState
    from lamella.workspace import Workspace

__all__ = ["Term"]


@dataclass(frozen=True)
class Term:
    """Base of the force terms (see the module docstring)."""

    name: ClassVar[str] = ""
    kind: ClassVar[str] = "force"
    optional: ClassVar[bool] = False

    def __post_init__(self) -> None:
        check(self)

    def acceleration(self, model: Model, state: SimState, ws: Workspace) -> np.ndarray | None:
        """The term's acceleration: (N, 3) m/s^2 ('force') or (N,) m/s^2 ('normal')."""
        raise NotImplementedError(f"{type(self).__name__} is a {self.kind!r} term")

    def velocity_change(self, model: Model, state: SimState, ws: Workspace,
                        velocities: np.ndarray) -> np.ndarray | None:
        """The velocity change to subtract after the kick, (N, 3) m/s ('filter' terms)."""
        raise NotImplementedError(f"{type(self).__name__} is a {self.kind!r} term")

    def dt_bounds(self, model: Model, state: SimState, ws: Workspace) -> dict[str, float]:
        """Stability bounds on dt, s, by name (before the Courant factor)."""
        return {}
