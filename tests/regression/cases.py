"""Regression cases: three tiny scenes run a fixed number of stable steps, and what they record.

Each case is one function that builds a ``lamella.Simulation`` at t = 0 through the public API
(``lamella.load_scene`` of a preset with ``--set``-style overrides, then
``lamella.scene.builders.build_simulation``); ``run_case`` advances it by ``STEPS[name]`` calls
of ``sim.step()`` (the stable dt) and returns the recorded results. All construction lives
here: if the API changes, adapt these functions, not the goldens.

- ``bubble``: a soap bubble of radius 1 cm with enclosed air, ringing in its l = 2 mode
  (amplitude 0.3 mm), 804 particles at 1.25 mm spacing.
- ``wire_film``: a flat film on a ring of radius 1 cm with a surfactant spot (Marangoni flow),
  sagging under gravity, 963 particles at 0.6 mm spacing.
- ``burst``: a bubble of radius 1 cm ruptured at its top at 0.5 ms (step 4): the hole's rim
  retracts and sheds droplets, the gas escapes; 804 particles at 1.25 mm spacing.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import lamella
from lamella.scene.builders import build_simulation

__all__ = ["CASES", "SCALES", "STEPS", "bubble", "burst", "run_case", "wire_film"]


def bubble() -> lamella.Simulation:
    """Preset ``oscillating_bubble`` at 1.25 mm spacing (radius 0.01 m)."""
    scene = lamella.load_scene("oscillating_bubble", {"geometry.spacing": 1.25e-3})
    return build_simulation(scene)


def wire_film() -> lamella.Simulation:
    """Preset ``marangoni`` (disk of radius 0.01 m on a ring, surfactant spot of radius 3 mm)
    at 0.6 mm spacing, with gravity 9.81 m/s^2 along -z (normal to the film)."""
    scene = lamella.load_scene("marangoni", {"geometry.spacing": 6e-4,
                                             "forces.gravity": [0.0, 0.0, -9.81]})
    return build_simulation(scene)


def burst() -> lamella.Simulation:
    """Preset ``bubble_burst`` (radius 0.01 m, rupture of radius 2.5 mm at the top at 0.5 ms)
    at 1.25 mm spacing."""
    scene = lamella.load_scene("bubble_burst", {"geometry.spacing": 1.25e-3})
    return build_simulation(scene)


CASES: dict[str, Callable[[], lamella.Simulation]] = {
    "bubble": bubble, "wire_film": wire_film, "burst": burst}
STEPS = {"bubble": 40, "wire_film": 30, "burst": 20}  # calls of sim.step() (stable dt)
SCALES = {"bubble": 0.01, "wire_film": 0.01, "burst": 0.01}  # size of each case (radius), m

DIAGNOSTICS = ("kinetic_energy", "liquid_volume", "surfactant_amount", "droplet_volume",
               "mean_thickness", "min_thickness", "max_thickness", "max_speed")


def record(sim: lamella.Simulation) -> dict[str, np.ndarray]:
    """What a golden holds of ``sim``'s current state, float64 (counts int64), public API only:
    ``state.*`` (m, m/s, m, mol), ``droplets.*`` (m^3, m, m/s), ``time`` (s), ``steps``, and
    ``diagnostics()`` scalars as ``diag.<name>``, gas lists as arrays, events as ``events.<name>``.
    """
    state, drops, diag = sim.state, sim.droplets, sim.diagnostics()
    out = {
        "positions": state.positions, "velocities": state.velocities,
        "thickness": state.thickness, "surfactant_amount": state.surfactant_amount,
        "particle_count": state.count, "droplet_count": drops.count,
        "droplet_volumes": drops.volumes, "droplet_positions": drops.positions,
        "droplet_velocities": drops.velocities, "time": sim.time, "steps": sim.steps,
        "gas_pressure_excess": diag["gas_pressure_excess"], "gas_volume": diag["gas_volume"],
    }
    out.update({f"diag.{name}": diag[name] for name in DIAGNOSTICS})
    out.update({f"events.{name}": count for name, count in diag["events"].items()})
    return {key: np.array(value, dtype=np.int64 if key.endswith("count") or key == "steps"
                          or key.startswith("events.") else np.float64)
            for key, value in out.items()}


def run_case(name: str) -> dict[str, np.ndarray]:
    """Build case ``name``, take ``STEPS[name]`` stable steps, and return ``record`` of the end
    state plus the per-step history ``history.time`` (s) and ``history.kinetic_energy`` (J)
    (where a run first departs from its golden) and ``initial_positions`` (m)."""
    sim = CASES[name]()
    initial = sim.state.positions.copy()
    times, energies = [], []
    for _ in range(STEPS[name]):
        sim.step()
        times.append(sim.time)
        energies.append(sim.diagnostics()["kinetic_energy"])
    result = record(sim)
    result["initial_positions"] = np.array(initial, dtype=np.float64)
    result["history.time"] = np.array(times, dtype=np.float64)
    result["history.kinetic_energy"] = np.array(energies, dtype=np.float64)
    return result
