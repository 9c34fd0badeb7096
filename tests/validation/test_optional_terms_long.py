"""The optional terms over 10^4 steps, on a film no preset uses (an 8 mm square at 0.4 mm
spacing, 0.1 dx jitter, 800 nm, 3.0e-6 mol/m^2): Trouton viscosity damping an in-plane shear wave,
thickness capillarity smoothing a 5 % thickness ripple. Neither may blow up or gain energy: the
kinetic energy, sampled every 500 steps, ends below 1 % of its peak, and no sample of the second
half reaches a tenth of the first half's largest."""

import math

import numpy as np
import pytest

from lamella import ParticleFlag, Simulation, sample
from lamella.physics.surfactant import with_concentration
from lamella.terms import ThicknessCapillarity, TroutonViscosity, default_terms

pytestmark = pytest.mark.slow

STEPS, EVERY = 10_000, 500
WAVENUMBER = 2 * math.pi / 4e-3  # 1/m


def film(term: str):
    state = sample.square(0.008, 4e-4, 8e-7, seed=3, jitter=0.1)
    x = state.positions[:, 0]
    if term == "trouton_viscosity":  # an in-plane shear wave of 2 cm/s
        state.velocities[:, 0] = 0.02 * np.sin(WAVENUMBER * x)
    else:  # a thickness ripple at rest
        ripple = 1 + 0.05 * np.cos(WAVENUMBER * x)
        state.volumes = state.volumes * ripple
        state.thickness = state.thickness * ripple
    state.velocities[state.has_flag(ParticleFlag.RIM)] = 0.0
    return with_concentration(state, 3.0e-6)


@pytest.mark.parametrize(("name", "term"), [("trouton_viscosity", TroutonViscosity()),
                                            ("thickness_capillarity", ThicknessCapillarity())])
def test_optional_term_is_stable_over_ten_thousand_steps(name, term):
    sim = Simulation(film(name), terms=default_terms(term))
    energy = []
    for step in range(STEPS):
        sim.step()
        if step % EVERY == 0:
            energy.append(sim.diagnostics()["kinetic_energy"])
    final = sim.diagnostics()["kinetic_energy"]
    half = len(energy) // 2
    print(f"\n{name}: {sim.state.count} particles, {sim.steps} steps to t = {sim.time:.4g} s "
          f"(dt {sim.dt:.3g} s, {sim.dt_bound}); kinetic energy peak {max(energy):.3g} J, "
          f"largest in the second half {max(energy[half:]):.3g} J, final {final:.3g} J")
    assert sim.steps == STEPS
    assert final < 0.01 * max(energy)
    assert max(energy[half:]) < 0.1 * max(energy[:half])
