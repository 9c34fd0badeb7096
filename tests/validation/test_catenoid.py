"""#9: a soap film between two rings of radius R at gap H stays a catenoid at H/R = 0.95 x
1.3255 and collapses and pinches off at 1.05 x 1.3255. Both start from a catenoid stretched to
the gap (the critical one for 1.05, where none exists, and the one of 0.90 x for 0.95). The
pinch-off: the collapsing neck's liquid piles up (its tension reaches zero) when the neck is
about a kernel support wide, becomes droplets, and no film is left at the neck; liquid volume
and surfactant of film + droplets stay exact."""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS, THICKNESS

from lamella import Simulation, SimulationError, with_concentration
from lamella.boundary import CircleRim
from lamella.sample import CATENOID_MAX_ASPECT, catenoid, catenoid_parameter

pytestmark = pytest.mark.slow

RADIUS, SPACING = 0.01, 5e-4  # m


def stretched_catenoid(start_ratio, end_ratio):
    """The catenoid of gap start_ratio x 1.3255 R, stretched along its axis to end_ratio."""
    state = catenoid(RADIUS, start_ratio * CATENOID_MAX_ASPECT * RADIUS, SPACING, THICKNESS)
    scale = end_ratio / start_ratio
    state.positions[:, 2] *= scale
    state.rims = tuple(CircleRim(r.center * [1.0, 1.0, scale], r.radius, r.axis)
                       for r in state.rims)
    return with_concentration(state, GAMMA0)


def neck_radius(state):
    """The film's smallest distance from the axis near the middle plane, m (0 once no film is
    left there: pinched off)."""
    r = np.hypot(state.positions[:, 0], state.positions[:, 1])
    middle = np.abs(state.positions[:, 2]) < 2 * SPACING
    return float(r[middle].min()) if middle.any() else 0.0


def run(state, duration=4e-3):
    """Neck radius over time (m) until ``duration``, the simulation, and the error that stopped
    it (None)."""
    sim = Simulation(state, PARAMS)
    necks = [neck_radius(sim.state)]
    try:
        while sim.time < duration:
            sim.advance(2.5e-4)
            necks.append(neck_radius(sim.state))
    except SimulationError as exc:
        return necks, sim, str(exc)
    return necks, sim, None


def test_catenoid_stable_below_and_collapsing_above_the_critical_gap():
    stable, sim_stable, stopped_stable = run(stretched_catenoid(0.90, 0.95), duration=8e-3)
    expected = catenoid_parameter(RADIUS, 0.95 * CATENOID_MAX_ASPECT * RADIUS)
    start = stretched_catenoid(0.9999, 1.05)
    unstable, sim, stopped_unstable = run(start)
    pinched = next((k for k, neck in enumerate(unstable) if neck == 0.0), None)
    events = sim.diagnostics()["events"]
    print(f"\ncatenoid R = {RADIUS} m: at 0.95 x critical the neck stays within "
          f"{min(stable) / expected:.3f}-{max(stable) / expected:.3f} of the catenoid's "
          f"{expected * 1e3:.3f} mm over {len(stable) - 1} frames, events "
          f"{ {k: v for k, v in sim_stable.events.items() if v} }; at 1.05 x it falls to "
          f"{min(n for n in unstable if n > 0) / unstable[0]:.2f} of its start and pinches off "
          f"at frame {pinched} of 0.25 ms; events {events}")
    assert stopped_stable is None and stopped_unstable is None
    assert sim_stable.events["film_to_droplet"] == 0 and sim_stable.events["ruptures"] == 0
    # it starts 8 % wide of the catenoid and oscillates about it (down to about 0.92 of it):
    # no collapse, and the swing does not grow
    assert min(stable) > 0.8 * expected
    half = len(stable) // 2
    swing = [max(abs(np.asarray(part) / expected - 1)) for part in (stable[:half], stable[half:])]
    assert swing[1] <= swing[0] + 0.01
    assert min(n for n in unstable if n > 0) < 0.6 * unstable[0]  # collapses
    assert pinched is not None and all(n == 0.0 for n in unstable[pinched:])  # pinches off
    assert events["film_to_droplet"] > 0
    d = sim.diagnostics()
    volume, amount = start.volumes.sum(), start.surfactant_amount.sum()
    assert abs(d["liquid_volume"] + d["droplet_volume"] - volume) <= 1e-12 * volume
    assert abs(d["surfactant_amount"] + d["droplet_surfactant_amount"] - amount) <= 1e-12 * amount
