"""``lamella demo``: a soap bubble rings. A 1 cm bubble (500 nm, gamma 0.03 N/m, E 0.02 N/m,
with the air's added mass) starts in its lowest l = 2 shape mode; the run prints its shape,
pressure and speed, then the measured frequency against the coupled normal-tangential theory."""

from __future__ import annotations

import math
import time

import numpy as np

from lamella import sample
from lamella.analytic import coupled_shape_modes, shape_amplitude, shape_mode_displacement
from lamella.params import FilmParameters
from lamella.physics.air import bubble_added_mass
from lamella.physics.surfactant import GAS_CONSTANT, with_concentration
from lamella.solver import Simulation

RADIUS = 0.01  # m
THICKNESS = 5e-7  # m
CONCENTRATION = 4.1e-6  # mol/m^2


def run(periods: float = 2.5, spacing: float = RADIUS / 15, amplitude: float = 1e-4) -> int:
    params = FilmParameters(air_added_mass=bubble_added_mass(RADIUS))
    tension = params.tension_clean - GAS_CONSTANT * params.temperature * CONCENTRATION
    elasticity = 2 * GAS_CONSTANT * params.temperature * CONCENTRATION
    omegas, vectors = coupled_shape_modes(RADIUS, tension, elasticity,
                                          params.density * THICKNESS, params.air_added_mass)
    w, v = vectors[:, 0] / vectors[0, 0]
    # the surfactant is set on the sphere first, so that the mode's stretch dilutes it
    state = with_concentration(sample.sphere(RADIUS, spacing, THICKNESS), CONCENTRATION)
    state.positions = state.positions + shape_mode_displacement(state.positions, w, v, amplitude)
    sim = Simulation(state, params, enclosed="all")
    print(f"lamella demo: a {RADIUS * 100:.0f} cm soap bubble, {state.count} particles, "
          f"h = {THICKNESS * 1e9:.0f} nm, gamma = {tension:.3f} N/m, E = {elasticity:.3f} N/m, "
          f"air added mass {params.air_added_mass:.4f} kg/m^2")
    period = 2 * math.pi / omegas[0]
    times, signal, start = [], [], time.perf_counter()
    next_report = 0.0
    while sim.time < periods * period:
        times.append(sim.time)
        signal.append(shape_amplitude(sim.state.positions)[1])
        if sim.time >= next_report:
            d = sim.diagnostics()
            print(f"  t = {sim.time * 1e3:6.2f} ms  step {d['steps']:4d}  l=2 shape "
                  f"{signal[-1] * 1e6:+7.2f} um  p_in - p_out {d['gas_pressure_excess'][0]:.3f} "
                  f"Pa  max speed {d['max_speed'] * 1e3:6.2f} mm/s  dt {d['dt'] * 1e6:.1f} us "
                  f"({d['dt_bound']})", flush=True)
            next_report += period / 8
        sim.step()
    s = np.asarray(signal) - np.mean(signal)
    k = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0)
    t = np.asarray(times)
    crossings = t[k] - s[k] * (t[k + 1] - t[k]) / (s[k + 1] - s[k])
    measured = math.pi / float(np.mean(np.diff(crossings)))
    print(f"measured omega {measured:.1f} rad/s, theory {omegas[0]:.1f} rad/s "
          f"({measured / omegas[0] - 1:+.2%}); Laplace pressure 4 gamma/R = "
          f"{4 * tension / RADIUS:.3f} Pa; {sim.steps} steps in "
          f"{time.perf_counter() - start:.1f} s")
    return 0
