"""Soap-film parameters and scene builders for the physical validation tests (PHYSICS.md 6).

One parameter set, the default ``FilmParameters``: rho = 1000 kg/m^3, mu = 1e-3 Pa s, a linear
equation of state with gamma0 = 0.04 N/m at T = 293.15 K; with the surfactant concentration
GAMMA0 = 4.1e-6 mol/m^2 the tension is gamma = 0.03 N/m per face and the film elasticity
E = 2 R T Gamma = 0.020 N/m (PHYSICS.md 3b). Films are 500 nm thick.
"""

import numpy as np

from lamella import sample
from lamella.params import FilmParameters
from lamella.physics.surfactant import GAS_CONSTANT, with_concentration

THICKNESS = 5e-7  # m
GAMMA0 = 4.1e-6  # mol/m^2
PARAMS = FilmParameters()
TENSION = PARAMS.tension_clean - GAS_CONSTANT * PARAMS.temperature * GAMMA0  # N/m, ~0.030
ELASTICITY = 2.0 * GAS_CONSTANT * PARAMS.temperature * GAMMA0  # N/m, ~0.020
BUBBLE_RADIUS = 0.01  # m
BUBBLE_SPACING = BUBBLE_RADIUS / 15  # m: about 2.8k particles


def soap_bubble(spacing=BUBBLE_SPACING, radius=BUBBLE_RADIUS, **kwargs):
    """A sampled soap bubble (no gas yet) with the working surfactant concentration."""
    return with_concentration(sample.sphere(radius, spacing, THICKNESS, **kwargs), GAMMA0)


def l2_amplitude(positions: np.ndarray) -> tuple[float, float]:
    """Mean radius (m) and the P_2 coefficient of r(theta) - r_mean (m) of a near-sphere, from
    the particles' current directions (an Eulerian shape measure)."""
    centre = positions.mean(axis=0)
    offset = positions - centre
    r = np.linalg.norm(offset, axis=1)
    p2 = 0.5 * (3.0 * (offset[:, 2] / r) ** 2 - 1.0)
    mean = r.mean()
    return float(mean), float(np.sum((r - mean) * p2) / np.sum(p2 * p2))


def coupled_l2_frequencies(radius, tension, elasticity, film_mass, air_mass=0.0, degree=2):
    """omega (rad/s) of the two coupled normal-tangential shape modes of a bubble (PHYSICS.md 3b):
    K = [[T0 (l-1)(l+2) + 4E, -2 E L], [-2 E L, E L^2]] / R^2, M = diag(m_n, m_t L), with
    T0 = 2 gamma, L = l (l + 1), m_n = rho h + m_air (the air moves with normal motion only) and
    m_t = rho h. Returns the frequencies (low, high) and the eigenvectors (w, v) as columns."""
    t0, big_l = 2.0 * tension, degree * (degree + 1)
    stiffness = np.array([
        [t0 * (degree - 1) * (degree + 2) + 4 * elasticity, -2 * elasticity * big_l],
        [-2 * elasticity * big_l, elasticity * big_l**2],
    ]) / radius**2
    mass = np.diag([film_mass + air_mass, film_mass * big_l])
    values, vectors = np.linalg.eig(np.linalg.solve(mass, stiffness))
    order = np.argsort(values.real)
    return np.sqrt(values.real[order]), vectors.real[:, order]
