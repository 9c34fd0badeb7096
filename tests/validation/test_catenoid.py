"""#9 (the dynamics half): a soap film between two rings of radius R at gap H stays a catenoid at
H/R = 0.95 x 1.3255 and collapses at 1.05 x 1.3255. Both start from a catenoid stretched to the
gap (the critical one for 1.05, where none exists, and the one of 0.90 x for 0.95). The pinch-off
that follows a collapse needs topology changes (issue #6): here the run ends when the neck has
collapsed, which the test detects before it."""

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
    r = np.hypot(state.positions[:, 0], state.positions[:, 1])
    middle = np.abs(state.positions[:, 2]) < 2 * SPACING
    return float(r[middle].min())


def run(state, duration=4e-3):
    """Neck radius over time (m), until ``duration`` or until the run stops."""
    sim = Simulation(state, PARAMS)
    necks = [neck_radius(sim.state)]
    try:
        while sim.time < duration:
            sim.advance(2.5e-4)
            necks.append(neck_radius(sim.state))
    except SimulationError as exc:  # the collapsed neck: what would pinch off
        return necks, str(exc)
    return necks, None


def test_catenoid_stable_below_and_collapsing_above_the_critical_gap():
    stable, stopped_stable = run(stretched_catenoid(0.90, 0.95), duration=8e-3)
    expected = catenoid_parameter(RADIUS, 0.95 * CATENOID_MAX_ASPECT * RADIUS)
    unstable, stopped_unstable = run(stretched_catenoid(0.9999, 1.05))
    print(f"\ncatenoid R = {RADIUS} m: at 0.95 x critical the neck stays within "
          f"{min(stable) / expected:.3f}-{max(stable) / expected:.3f} of the catenoid's "
          f"{expected * 1e3:.3f} mm over {len(stable) - 1} frames; at 1.05 x it falls to "
          f"{min(unstable) / unstable[0]:.2f} of its start in {len(unstable) - 1} frames"
          f" ({'then ' + stopped_unstable.split(';')[0] if stopped_unstable else 'no stop'})")
    assert stopped_stable is None
    # it starts 8 % wide of the catenoid and oscillates about it (down to about 0.92 of it):
    # no collapse, and the swing does not grow
    assert min(stable) > 0.8 * expected
    half = len(stable) // 2
    swing = [max(abs(np.asarray(part) / expected - 1)) for part in (stable[:half], stable[half:])]
    assert swing[1] <= swing[0] + 0.01
    assert min(unstable) < 0.6 * unstable[0]  # collapses
