"""``SimulationError``: a step went unstable, with the step, the quantity and the particle."""

from __future__ import annotations

__all__ = ["SimulationError"]


class SimulationError(RuntimeError):
    """A step went unstable. ``step``, ``quantity`` and ``particle`` (-1: the whole film) say
    where; the simulation's ``state`` is still the last good one."""

    def __init__(self, step: int, quantity: str, particle: int, detail: str) -> None:
        self.step, self.quantity, self.particle, self.detail = step, quantity, particle, detail
        where = f"{quantity} of particle {particle}" if particle >= 0 else quantity
        super().__init__(f"step {step}: {where} {detail}; the state of step {step - 1} is kept")
