"""The optional force terms, Trouton viscosity and thickness capillarity: each against its
closed form on a flat film, switched on from a scene file, and tightening the time step.

Closed forms on a flat film in z = 0 (PHYSICS.md names; thickness, tension, density SI):
- Trouton (the part the central viscosity leaves out): u = U sin(k x) x^ gives
  a = (mu / rho) d/dx(div u) = -(mu / rho) U k^2 sin(k x);
- thickness capillarity: h = h0 (1 + eps cos(k x)) gives
  a = (gamma / (2 rho)) d/dx(d^2 h / dx^2) = (gamma / (2 rho)) h0 eps k^3 sin(k x).
"""

import dataclasses
import math

import numpy as np
import pytest

from lamella import FilmParameters, FilmState, Simulation, sample
from lamella.physics.surfactant import with_concentration
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation
from lamella.terms import ThicknessCapillarity, TroutonViscosity, default_terms

SIDE, SPACING, THICKNESS = 0.01, 1.25e-4, 5e-7  # m: 81 x 81 particles
WAVELENGTH = 2.5e-3  # m: 20 spacings
CONCENTRATION = 4.1e-6  # mol/m^2: gamma = 0.03 N/m with the default linear law


def film(thickness=None, velocities=None) -> FilmState:
    state = sample.square(SIDE, SPACING, THICKNESS)
    if thickness is not None:
        state.volumes = state.volumes * thickness(state.positions[:, 0]) / THICKNESS
        state.thickness = thickness(state.positions[:, 0])
    if velocities is not None:
        state.velocities = velocities(state.positions)
    return with_concentration(state, CONCENTRATION)


def interior(state: FilmState) -> np.ndarray:
    """Particles more than 3 support radii from the wire."""
    margin = 0.5 * SIDE - 3 * 3.0 * SPACING
    return np.all(np.abs(state.positions[:, :2]) < margin, axis=1)


def relative_error(measured: np.ndarray, expected: np.ndarray) -> float:
    return float(np.max(np.abs(measured - expected)) / np.max(np.abs(expected)))


def trouton_error(wavelength: float) -> float:
    """Relative error of the Trouton term on u = U sin(k x) x^ inside the film."""
    k, speed = 2 * math.pi / wavelength, 1e-2  # 1/m, m/s
    params = FilmParameters()
    state = film(velocities=lambda x: np.column_stack(
        [speed * np.sin(k * x[:, 0]), np.zeros(len(x)), np.zeros(len(x))]))
    sim = Simulation(state, params, terms=default_terms(TroutonViscosity()))
    acc = sim.model.term(TroutonViscosity).acceleration(sim.model, sim.sim_state, sim.workspace)
    inside = interior(sim.state)
    x = sim.state.positions[inside, 0]
    expected = -params.viscosity / params.density * speed * k**2 * np.sin(k * x)
    assert np.abs(acc[inside, 1:]).max() < 1e-3 * np.abs(expected).max()
    return relative_error(acc[inside, 0], expected)


def capillarity_error(wavelength: float) -> float:
    """Relative error of the thickness capillarity on h = h0 (1 + eps cos(k x))."""
    k, eps = 2 * math.pi / wavelength, 0.05
    params = FilmParameters()
    state = film(thickness=lambda x: THICKNESS * (1 + eps * np.cos(k * x)))
    sim = Simulation(state, params, terms=default_terms(ThicknessCapillarity()))
    term = sim.model.term(ThicknessCapillarity)
    acc = term.acceleration(sim.model, sim.sim_state, sim.workspace)
    inside = interior(sim.state)
    x = sim.state.positions[inside, 0]
    # the closed form of the thickness the particles carry (the kernel sum smooths the ripple)
    measured = sim.workspace.thickness[inside]
    basis = np.column_stack([np.ones_like(x), np.cos(k * x)])
    (mean, amplitude), *_ = np.linalg.lstsq(basis, measured, rcond=None)
    assert abs(amplitude / (eps * THICKNESS) - 1) < 0.2 and abs(mean / THICKNESS - 1) < 0.01
    tension = sim.workspace.surface_tension[inside]
    expected = tension / (2 * params.density) * amplitude * k**3 * np.sin(k * x)
    return relative_error(acc[inside, 0], expected)


@pytest.mark.parametrize(("name", "error"), [("Trouton viscosity", trouton_error),
                                             ("thickness capillarity", capillarity_error)])
def test_optional_term_converges_to_its_closed_form(name, error):
    coarse, fine = error(WAVELENGTH), error(2 * WAVELENGTH)
    print(f"\n{name}: relative error {coarse:.2%} at 20 spacings per wavelength, {fine:.2%} at "
          f"40 (order {math.log2(coarse / fine):.2f})")
    assert fine < 0.03
    assert coarse / fine > 3.0  # second order: 4


@pytest.mark.parametrize(("key", "term", "bound"), [
    ("trouton_viscosity", TroutonViscosity, "viscous"),
    ("thickness_capillarity", ThicknessCapillarity, "thickness_capillarity"),
])
def test_optional_term_is_switched_on_from_a_scene_file(tmp_path, key, term, bound):
    overrides = {"geometry.spacing": 1e-3}
    off = build_simulation(load_scene("marangoni", overrides))
    on = build_simulation(load_scene("marangoni", {**overrides, f"terms.{key}.enabled": True}))
    assert off.model.term(term) is None and isinstance(on.model.term(term), term)
    assert [type(t) for t in on.model.terms if not isinstance(t, term)] == \
        [type(t) for t in off.model.terms]
    # its stability bound takes part (Trouton tightens the viscous bound by mu / rho)
    before, after = off.time_step_bounds(), on.time_step_bounds()
    assert after[bound] < before.get(bound, math.inf)
    for sim in (off, on):  # two steps: the film starts at rest, where Trouton is zero
        sim.step(1e-5)
        sim.step(1e-5)
    assert not np.array_equal(off.state.velocities, on.state.velocities)


def test_a_term_instance_is_its_parameters():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ThicknessCapillarity().name = "x"  # type: ignore[misc]
    assert ThicknessCapillarity in [type(t) for t in default_terms(ThicknessCapillarity())]
    assert ThicknessCapillarity not in [type(t) for t in default_terms()]
