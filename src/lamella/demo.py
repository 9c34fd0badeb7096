"""``lamella demo``: a soap bubble rings. A 1 cm bubble (500 nm, gamma 0.03 N/m, E 0.02 N/m,
with the air's added mass) starts in its lowest l = 2 shape mode; the run prints its shape,
pressure and speed, then the measured frequency against the coupled normal-tangential theory."""

from __future__ import annotations

import math
import time

import numpy as np

from lamella import sample
from lamella.params import FilmParameters
from lamella.physics.air import bubble_added_mass
from lamella.physics.surfactant import GAS_CONSTANT, with_concentration
from lamella.solver import Simulation

RADIUS = 0.01  # m
THICKNESS = 5e-7  # m
CONCENTRATION = 4.1e-6  # mol/m^2


def l2_modes(radius: float, tension: float, elasticity: float, film: float, air: float):
    """Frequencies (rad/s) and (normal, tangential) eigenvectors of the l = 2 modes."""
    big_l = 6.0
    stiffness = np.array([[2 * tension * 4 + 4 * elasticity, -2 * elasticity * big_l],
                          [-2 * elasticity * big_l, elasticity * big_l**2]]) / radius**2
    values, vectors = np.linalg.eig(np.linalg.solve(np.diag([film + air, film * big_l]),
                                                    stiffness))
    order = np.argsort(values.real)
    return np.sqrt(values.real[order]), vectors.real[:, order]


def shape_amplitude(positions: np.ndarray) -> float:
    """The P_2 coefficient of r(theta) - mean r, m."""
    offset = positions - positions.mean(axis=0)
    r = np.linalg.norm(offset, axis=1)
    p2 = 0.5 * (3 * (offset[:, 2] / r) ** 2 - 1)
    return float(np.sum((r - r.mean()) * p2) / np.sum(p2 * p2))


def run(periods: float = 2.5, spacing: float = RADIUS / 15, amplitude: float = 1e-4) -> int:
    params = FilmParameters(air_added_mass=bubble_added_mass(RADIUS))
    tension = params.tension_clean - GAS_CONSTANT * params.temperature * CONCENTRATION
    elasticity = 2 * GAS_CONSTANT * params.temperature * CONCENTRATION
    omegas, vectors = l2_modes(RADIUS, tension, elasticity, params.density * THICKNESS,
                               params.air_added_mass)
    w, v = vectors[:, 0] / vectors[0, 0]
    state = with_concentration(sample.sphere(RADIUS, spacing, THICKNESS), CONCENTRATION)
    x = state.positions
    r = np.linalg.norm(x, axis=1)
    cos_t = x[:, 2] / r
    sin_t = np.sqrt(np.maximum(0.0, 1 - cos_t**2))
    rho = np.maximum(r * sin_t, 1e-300)
    e_theta = np.column_stack([cos_t * x[:, 0] / rho, cos_t * x[:, 1] / rho, -sin_t])
    p2 = 0.5 * (3 * cos_t**2 - 1)
    state.positions = x + amplitude * (w * p2[:, None] * x / r[:, None]
                                       + v * (-3 * cos_t * sin_t)[:, None] * e_theta)
    sim = Simulation(state, params, enclosed="all")
    print(f"lamella demo: a {RADIUS * 100:.0f} cm soap bubble, {state.count} particles, "
          f"h = {THICKNESS * 1e9:.0f} nm, gamma = {tension:.3f} N/m, E = {elasticity:.3f} N/m, "
          f"air added mass {params.air_added_mass:.4f} kg/m^2")
    period = 2 * math.pi / omegas[0]
    times, signal, start = [], [], time.perf_counter()
    next_report = 0.0
    while sim.time < periods * period:
        times.append(sim.time)
        signal.append(shape_amplitude(sim.state.positions))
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
