"""Regression goldens: each case of cases.py, rerun, equals its stored golden to round-off.

A refactor that changes no physics passes; a changed coefficient, a dropped term or a reordered
stage fails. ``pytest -s`` prints each field's measured deviation against its tolerance.

Tolerances, measured at commit 2dd466e on a 2-core machine. A rerun is bitwise identical, and so
is a run with NUMBA_NUM_THREADS=1 instead of 2. Round-off stand-ins (one ulp-level change in
every particle's velocity or position update each step, or a liquid density changed by 1e-14)
move the end state of bubble and wire_film by at most 4.7e-13 of a field's scale, and that of
burst by at most 6.6e-11 (droplet velocities: the retracting rim amplifies round-off). Physics
changes move the worst field far more: density x (1 + 1e-8) by 1.3e-8 (bubble), 5e-9 (wire_film)
and 9e-9 (burst, under its tolerance); the thickness blend rate x 1.0001 by 5e-8 to 2e-6; the
air's added mass x (1 + 1e-6) by 1.6e-6 (bubble) and 5.8e-6 (burst; wire_film has none);
dropping surface diffusion by 4e-7 to 8e-6; moving the positions update before the
hyperviscosity by 3e-2 to 2 (and burst's droplet and event counts).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from cases import CASES, SCALES, run_case

GOLDENS = Path(__file__).parent / "goldens"

RELATIVE = {"bubble": 1e-10, "wire_film": 1e-10, "burst": 1e-8}
"""Allowed deviation of every float field of a case, as a fraction of the field's scale: 200x
(burst 150x) the round-off stand-ins above, below the physics changes. The scale: for
positions (m) the case's size SCALES[name] (0.01 m: 1e-12 m for bubble), for every other field
max |golden| over the field (velocities m/s, thickness m, surfactant mol, droplet volumes m^3,
time s, energies J, ...); a field whose golden is all zero must stay exactly zero. Counts
(particles, droplets, steps, events) must be equal exactly."""

LENGTHS = ("positions", "initial_positions", "droplet_positions")  # scaled by the case's size


@functools.cache
def result(name: str) -> dict[str, np.ndarray]:
    """The case's run, once per test session."""
    return run_case(name)


def golden(name: str) -> dict[str, np.ndarray]:
    with np.load(GOLDENS / f"{name}.npz") as stored:
        return {key: stored[key] for key in stored.files if not key.startswith("meta.")}


def deviation(name: str, key: str, new: np.ndarray, old: np.ndarray) -> tuple[float, float]:
    """(max |new - old|, its scale) of one float field."""
    scale = SCALES[name] if key in LENGTHS else float(np.max(np.abs(old), initial=0.0))
    return float(np.max(np.abs(new - old), initial=0.0)), scale


@pytest.mark.parametrize("name", list(CASES))
def test_matches_golden(name):
    new, old = result(name), golden(name)
    assert sorted(new) == sorted(old), f"{name}: recorded fields differ from the golden's"
    failures, tolerance = [], RELATIVE[name]
    print(f"\n{name}: deviation / scale (tolerance {tolerance:g}; counts exact)")
    for key in sorted(old):
        if np.issubdtype(old[key].dtype, np.integer):
            same = new[key].shape == old[key].shape and np.array_equal(new[key], old[key])
            print(f"  {key:32s} {new[key].tolist()!s:>12} vs {old[key].tolist()!s:>12}"
                  f"  {'ok' if same else 'DIFFERENT'}")
            if not same:
                failures.append(f"{key}: {new[key].tolist()} != golden {old[key].tolist()}")
            continue
        if new[key].shape != old[key].shape:
            print(f"  {key:32s} shape {new[key].shape} vs golden {old[key].shape}  DIFFERENT")
            failures.append(f"{key}: shape {new[key].shape} != golden {old[key].shape}")
            continue
        error, scale = deviation(name, key, new[key], old[key])
        relative = error / scale if scale > 0.0 else (0.0 if error == 0.0 else np.inf)
        ok = relative <= tolerance
        print(f"  {key:32s} {relative:9.2e} (scale {scale:9.3e})  {'ok' if ok else 'OVER'}")
        if not ok:
            failures.append(f"{key}: max deviation {error:.3e} = {relative:.2e} x scale "
                            f"{scale:.3e} > {tolerance:g}")
    assert not failures, f"{name} departs from its golden (history.* shows the first step):\n" \
        + "\n".join(failures)


@pytest.mark.parametrize("name", list(CASES))
def test_case_does_something(name):
    """The run is not frozen: a golden of a run that does nothing cannot pass this."""
    r = result(name)
    assert int(r["steps"]) == r["history.time"].size > 0 and float(r["time"]) > 0.0
    assert np.all(np.diff(r["history.time"]) > 0.0)
    assert float(r["diag.kinetic_energy"]) > 0.0 and np.all(np.isfinite(r["velocities"]))
    if name == "bubble":  # the l = 2 mode moves the film by ~0.6 mm, the gas holds its pressure
        moved = np.linalg.norm(r["positions"] - r["initial_positions"], axis=1).max()
        assert moved > 1e-4, f"bubble moved {moved:.3g} m"
        assert r["gas_volume"].size == 1 and float(r["gas_pressure_excess"][0]) > 1.0
        assert int(r["events.ruptures"]) == 0 and int(r["droplet_count"]) == 0
    if name == "wire_film":  # Marangoni flow out of the spot, sag under gravity, rim held
        moved = np.linalg.norm(r["positions"] - r["initial_positions"], axis=1).max()
        assert moved > 3e-5, f"wire film moved {moved:.3g} m"
        assert r["positions"][:, 2].min() < -1e-6  # m: sagged along gravity
        assert r["positions"][:, 2].max() <= 0.0
        assert float(r["diag.min_thickness"]) < 0.95 * float(r["diag.max_thickness"])
    if name == "burst":  # rupture at 0.5 ms, droplets shed, gas released
        assert int(r["events.ruptures"]) == 1 and int(r["events.gas_released"]) == 1
        assert int(r["droplet_count"]) > 0 and np.all(r["droplet_volumes"] > 0.0)
        assert int(r["particle_count"]) < r["initial_positions"].shape[0]
        assert int(r["events.film_to_droplet"]) > 0
        assert float(r["diag.max_speed"]) > 5.0  # m/s: the rim retracts (Taylor-Culick ~11)
