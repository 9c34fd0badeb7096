"""#6: the l = 2 shape oscillation of a soap bubble against the coupled normal-tangential modes of
PHYSICS.md 3b, without air and with the air's added mass (potential flow, on normal motion)."""

import numpy as np
import pytest
from conftest import (
    BUBBLE_RADIUS,
    BUBBLE_SPACING,
    ELASTICITY,
    PARAMS,
    TENSION,
    THICKNESS,
    coupled_l2_frequencies,
    l2_amplitude,
    soap_bubble,
)

from lamella.analytic import l2_energy, shape_mode_displacement, viscous_shape_mode_rate
from lamella.measure import oscillation_frequency, zero_crossings
from lamella.physics.air import bubble_added_mass
from lamella.solver import Simulation
from lamella.terms import Hyperviscosity
from lamella.terms.registry import default_terms

pytestmark = pytest.mark.slow

FILM_MASS = PARAMS.density * THICKNESS  # kg/m^2


def test_coupled_modes_reduce_to_the_membrane_formula_without_elasticity():
    radius, tension = 0.03, 0.03
    (low, high), _ = coupled_l2_frequencies(radius, tension, 1e-9, FILM_MASS)
    membrane = np.sqrt(2 * tension * (2 - 1) * (2 + 2) / (FILM_MASS * radius**2))
    # without elasticity the normal mode is the membrane's and the tangential one has no stiffness
    assert abs(high / membrane - 1) < 1e-6
    assert low < 1e-3 * membrane
    (low, high), _ = coupled_l2_frequencies(radius, tension, 0.02, FILM_MASS)
    print(f"\nR = 3 cm, E = 0.02: {low:.1f} and {high:.1f} rad/s (PHYSICS.md: 421.6 and 894.4); "
          f"membrane {membrane:.1f}")
    assert abs(low - 421.6) < 0.1 and abs(high - 894.4) < 0.1


def eigenmode(mode, air_mass=0.0):
    """omega (rad/s) and the shape (w, v), w = 1, of coupled l = 2 mode ``mode`` (0 low, 1 high)
    of the validation bubble."""
    omegas, vectors = coupled_l2_frequencies(BUBBLE_RADIUS, TENSION, ELASTICITY, FILM_MASS,
                                             air_mass)
    w, v = vectors[:, mode] / vectors[0, mode]
    return omegas[mode], w, v


def eigenmode_bubble(mode, air_mass, amplitude=1e-4, spacing=BUBBLE_SPACING):
    """A bubble displaced along eigenmode ``mode`` (0 low, 1 high), at rest, with its surfactant
    carried from the undisplaced sphere (so the stretch dilutes it as in the mode)."""
    omega, w, v = eigenmode(mode, air_mass)
    state = soap_bubble(spacing)
    state.positions = state.positions + shape_mode_displacement(state.positions, w, v, amplitude)
    return state, omega


@pytest.mark.parametrize(
    ("mode", "with_air"), [(0, False), (1, False), (0, True)],
    ids=["low mode, no air", "high mode, no air", "low mode, air added mass"],
)
def test_l2_frequency(mode, with_air):
    air = bubble_added_mass(BUBBLE_RADIUS, 2) if with_air else 0.0
    state, expected = eigenmode_bubble(mode, air)
    sim = Simulation(state, PARAMS.replace(air_added_mass=air), enclosed="all")
    period = 2 * np.pi / expected
    times, signal = [], []
    while sim.time < 3.2 * period:
        times.append(sim.time)
        signal.append(l2_amplitude(sim.state.positions)[1])
        sim.step()
    crossings = zero_crossings(times, np.asarray(signal) - np.mean(signal))
    measured = oscillation_frequency(times, signal)
    print(f"\nl = 2 {'low' if mode == 0 else 'high'} mode, R = {BUBBLE_RADIUS} m, air added mass "
          f"{air:.4g} kg/m^2 (film {FILM_MASS:.1e}): omega = {measured:.1f} rad/s, expected "
          f"{expected:.1f} rad/s ({measured / expected - 1:+.2%}; band 5%), {sim.steps} steps, "
          f"dt set by {sim.dt_bound}")
    assert len(crossings) >= 5
    assert abs(measured / expected - 1) < 0.05


def ring(viscosity, steps):
    """The l = 2 high mode at R/dx = 10 (1.3k particles), no regulariser, rung for ``steps``
    steps: (the l = 2 energy's amplitude rate, 1/s; the whole film's energy change from the first
    tenth of the run to the last over the mode's energy; the mode's energy in the first and the
    last tenth, J; the simulation)."""
    omega, _, _ = eigenmode(1)
    state, _ = eigenmode_bubble(1, 0.0, spacing=BUBBLE_RADIUS / 10)
    sim = Simulation(state, PARAMS.replace(viscosity=viscosity),
                     terms=default_terms(Hyperviscosity(factor=0.0)), enclosed="all")
    times, mode, total = [], [], []
    for _ in range(steps):
        times.append(sim.time)
        mode.append(l2_energy(sim.state.positions, sim.state.velocities, omega))
        if sim.steps % 10 == 0:
            total.append(sim.diagnostics()["energy"])
        sim.step()
    tenth, n = len(mode) // 10, len(total) // 10
    change = (np.mean(total[-n:]) - np.mean(total[:n])) / mode[0]
    return (-0.5 * np.polyfit(times, np.log(mode), 1)[0], change, np.mean(mode[:tenth]),
            np.mean(mode[-tenth:]), sim)


def test_a_ringing_bubble_keeps_its_energy_and_viscosity_takes_it_at_the_rate_of_its_stress():
    """Issue #12, items 2 and 5: the l = 2 high mode rings for 10^4 steps (0.72 s, 310 periods)
    without dissipation, and 3000 steps (130 periods) with the film's viscosity (a shorter fit
    scatters: +27 % at 1500 steps against +8.6 % at 3000). Without dissipation the mode's
    energy must not change by more than a quarter of what the viscosity takes: with the kick by
    dt of a varying step (symplectic Euler; dt follows the thinnest particle, which rises and
    falls with the mode) it grew at 0.75 /s (benchmarks/inplane_damping.py, 40 periods); the
    leapfrog kick (``stages.integrate``) keeps it. The whole film's energy (kinetic + surface
    on the mesh's area + gas) stays within 30 % of the mode's energy (the rest of its drift:
    docs/design/dynamics.md, Energy). With viscosity the mode decays at the rate of the
    continuum stress rho h nu (2 D + tr D I), within the same quarter."""
    _, w, v = eigenmode(1)
    expected = viscous_shape_mode_rate(PARAMS.viscosity / PARAMS.density, BUBBLE_RADIUS, w, v)
    rate, change, first, last, sim = ring(0.0, 10_000)
    print(f"\nl = 2 high mode, R/dx = 10, {sim.steps} steps ({sim.time:.3f} s), no dissipation: "
          f"energy rate {rate:+.4f} /s (band {0.25 * expected:.4f} /s, a quarter of the viscous "
          f"rate), mode energy {first:.3e} -> {last:.3e} J ({last / first - 1:+.2%}), the "
          f"film's whole energy {change:+.2%} of the mode's (band 30%)")
    measured, viscous_change, first, last, viscous = ring(PARAMS.viscosity, 3000)
    print(f"with viscosity, {viscous.steps} steps: energy rate {measured:.4f} /s, expected "
          f"{expected:.4f} /s ({measured / expected - 1:+.1%}; band 25%), mode energy "
          f"{first:.3e} -> {last:.3e} J; the film's whole energy {viscous_change:+.2%} of the "
          "mode's")
    assert abs(rate) < 0.25 * expected
    assert abs(change) < 0.30
    assert abs(measured / expected - 1) < 0.25
    assert viscous_change < 0.0
