"""Soap-film parameters and scene builders for the physical validation tests (PHYSICS.md 6).

One parameter set, the default ``FilmParameters``: rho = 1000 kg/m^3, mu = 1e-3 Pa s, a linear
equation of state with gamma0 = 0.04 N/m at T = 293.15 K; with the surfactant concentration
GAMMA0 = 4.1e-6 mol/m^2 the tension is gamma = 0.03 N/m per face and the film elasticity
E = 2 R T Gamma = 0.020 N/m (PHYSICS.md 3b). Films are 500 nm thick.
"""


from lamella import sample
from lamella.analytic import coupled_shape_modes, shape_amplitude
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


l2_amplitude = shape_amplitude


def coupled_l2_frequencies(radius, tension, elasticity, film_mass, air_mass=0.0, degree=2):
    """The coupled shape modes of ``lamella.analytic`` (PHYSICS.md 3b, normal-only air mass)."""
    return coupled_shape_modes(radius, tension, elasticity, film_mass, air_mass, degree)
