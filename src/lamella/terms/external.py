"""Gravity (``FilmParameters.gravity_at``: fixed, or turning at a rate) and the scene forces of
``Boundaries.forces`` (``physics.external``), evaluated at the start of the step."""

from __future__ import annotations

from dataclasses import dataclass

from lamella.physics.external import external_acceleration
from lamella.terms.base import Term

__all__ = ["External"]


@dataclass(frozen=True)
class External(Term):
    """Gravity plus scene forces, (N, 3) m/s^2."""

    name = "external"

    def acceleration(self, model, state, ws):
        return external_acceleration(model.params.gravity_at(state.clock.time),
                                     model.boundaries.forces,
                                     state.clock.time, state.film)
