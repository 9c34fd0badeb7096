"""The closed-form physics terms: equations of state and elasticity, air added mass, enclosed
gas (volume, equilibrium, implicit pressure), advected thickness, surfactant set-up, XSPH."""

import itertools
import math

import numpy as np
import pytest

from lamella import PointSurface, Simulation, sample
from lamella.physics.air import AIR_DENSITY, bubble_added_mass, flat_film_added_mass
from lamella.physics.gas import EnclosedGas, gas_volume, mesh_area, mesh_volume
from lamella.physics.surfactant import (
    EquationOfState,
    collapse_concentration,
    elasticity,
    free_energy,
    surface_tension,
    with_concentration,
)
from lamella.physics.thickness import MAX_STRAIN, advect_thickness, match_volume, xsph_velocity

R_GAS = 8.31446261815324  # J/(mol K), CODATA 2018 (exact: N_A k_B)
T = 293.15  # K
GAMMA0 = 0.072  # N/m
G_INF = 6.0e-6  # mol/m^2
LINEAR, LANGMUIR = EquationOfState.LINEAR, EquationOfState.LANGMUIR


# --- equations of state and elasticity ----------------------------------------------------------


def test_linear_law():
    conc = np.linspace(0.0, 4e-6, 9)
    gamma = surface_tension(conc, LINEAR, GAMMA0, T, G_INF)
    assert np.allclose(gamma, GAMMA0 - R_GAS * T * conc, rtol=1e-9, atol=0.0)
    assert np.allclose(elasticity(conc, LINEAR, T, G_INF), 2.0 * R_GAS * T * conc,
                       rtol=1e-9, atol=0.0)


def test_langmuir_law():
    conc = np.linspace(0.0, 0.9 * G_INF, 10)
    gamma = surface_tension(conc, LANGMUIR, GAMMA0, T, G_INF)
    expected = GAMMA0 + R_GAS * T * G_INF * np.log(1.0 - conc / G_INF)
    assert np.allclose(gamma, expected, rtol=1e-9, atol=0.0)
    assert gamma[0] == GAMMA0
    assert np.all(np.diff(gamma) < 0.0)


@pytest.mark.parametrize("eos", [LINEAR, LANGMUIR])
def test_elasticity_is_two_gamma_times_the_slope(eos):
    conc = np.array([1e-7, 5e-7, 1e-6, 2e-6, 3e-6, 4.5e-6, 5.4e-6])
    step = 1e-6 * conc
    slope = (surface_tension(conc + step, eos, GAMMA0, T, G_INF)
             - surface_tension(conc - step, eos, GAMMA0, T, G_INF)) / (2.0 * step)
    expected = 2.0 * conc * np.abs(slope)
    assert np.allclose(elasticity(conc, eos, T, G_INF), expected, rtol=1e-6, atol=0.0)


@pytest.mark.parametrize(("eos", "clean"), [(LINEAR, 0.04), (LANGMUIR, 0.072)])
def test_a_compressed_surface_holds_the_minimum_tension_with_no_elasticity(eos, clean):
    minimum = 0.02
    collapse = collapse_concentration(eos, clean, T, G_INF, minimum)
    assert surface_tension(np.array([collapse]), eos, clean, T, G_INF)[0] == \
        pytest.approx(minimum, rel=1e-12)
    conc = collapse * np.array([0.5, 0.9, 0.999, 1.001, 1.5, 3.0])
    gamma = surface_tension(conc, eos, clean, T, G_INF, minimum)
    below = conc < collapse
    assert np.array_equal(gamma[below], surface_tension(conc[below], eos, clean, T, G_INF))
    assert np.all(gamma[~below] == minimum) and np.all(gamma[below] > minimum)
    modulus = elasticity(conc, eos, T, G_INF, collapse)
    assert np.all(modulus[~below] == 0.0)
    assert np.array_equal(modulus[below], elasticity(conc[below], eos, T, G_INF))
    # the free energy stays the one whose f - Gamma f' is the tension, and is continuous
    step = 1e-7 * collapse
    f = free_energy(conc, eos, clean, T, G_INF, minimum)
    slope = (free_energy(conc + step, eos, clean, T, G_INF, minimum)
             - free_energy(conc - step, eos, clean, T, G_INF, minimum)) / (2.0 * step)
    assert np.allclose(f - conc * slope, gamma, rtol=1e-6, atol=0.0)
    edge = free_energy(collapse * np.array([1 - 1e-9, 1 + 1e-9]), eos, clean, T, G_INF, minimum)
    assert abs(edge[1] - edge[0]) < 1e-6 * abs(edge[0])  # a jump would be of order f itself
    assert math.isinf(collapse_concentration(eos, clean, T, G_INF, 0.0))


def test_minimum_tension_must_be_below_the_clean_tension():
    from lamella.params import FilmParameters

    with pytest.raises(ValueError, match="minimum_tension"):
        FilmParameters(minimum_tension=0.05)
    assert math.isinf(FilmParameters(minimum_tension=0.0).collapse_concentration)


# --- air added mass -----------------------------------------------------------------------------


@pytest.mark.parametrize("degree", [1, 2, 3, 10])
def test_bubble_added_mass(degree):
    radius, rho_air = 0.03, 1.2
    expected = rho_air * radius * (1.0 / (degree + 1) + 1.0 / degree)
    assert bubble_added_mass(radius, degree, rho_air) == pytest.approx(expected, rel=1e-14)
    default = AIR_DENSITY * radius * (1.0 / (degree + 1) + 1.0 / degree)
    assert bubble_added_mass(radius, degree) == pytest.approx(default, rel=1e-14)


def test_flat_film_added_mass():
    for k in (10.0, 628.3, 1e4):
        assert flat_film_added_mass(k, 1.2) == pytest.approx(2.0 * 1.2 / k, rel=1e-14)
    assert flat_film_added_mass(100.0) == pytest.approx(2.0 * AIR_DENSITY / 100.0, rel=1e-14)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"radius": 0.0}, "radius"), ({"radius": -0.01}, "radius"), ({"radius": math.nan}, "radius"),
    ({"radius": 0.01, "degree": 0}, "degree"), ({"radius": 0.01, "degree": 1.5}, "degree"),
    ({"radius": 0.01, "degree": -2}, "degree"),
    ({"radius": 0.01, "air_density": 0.0}, "air_density"),
])
def test_bubble_added_mass_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name}:"):
        bubble_added_mass(**kwargs)


@pytest.mark.parametrize("k", [0.0, -1.0, math.inf, math.nan])
def test_flat_film_added_mass_bad_wavenumber(k):
    with pytest.raises(ValueError, match=r"^wavenumber:"):
        flat_film_added_mass(k)


# --- enclosed gas -------------------------------------------------------------------------------

P_OUT = 101_325.0  # Pa


def test_gas_volume_of_a_sampled_sphere():
    radius = 0.01
    state = sample.sphere(radius, 1e-3, center=(0.02, -0.01, 0.005))
    volume = gas_volume(state.positions, state.normals, state.volumes / state.thickness)
    # tolerance 1 %: the Fibonacci areas are equal shares of 4 pi R^2
    assert volume == pytest.approx(4.0 / 3.0 * math.pi * radius**3, rel=1e-2)
    # inward normals give the negative volume
    assert gas_volume(state.positions, -state.normals,
                      state.volumes / state.thickness) == pytest.approx(-volume, rel=1e-12)


@pytest.mark.parametrize("k", [1.0, 1.4])
def test_at_equilibrium(k):
    radius, spacing = 0.01, 2e-3
    state = sample.sphere(radius, spacing)
    areas = state.volumes / state.thickness
    idx = np.arange(state.count)
    curvature = np.full(state.count, 2.0 / radius)
    q = 12.0
    gas = EnclosedGas.at_equilibrium(idx, state.positions, state.normals, areas, curvature,
                                     3 * spacing, q, P_OUT, k)
    assert gas.triangles is not None and gas.volume_offset == 0.0
    volume = mesh_volume(state.positions, curvature, gas.triangles)
    assert gas.volume == pytest.approx(volume, rel=1e-14)
    assert volume == pytest.approx(4.0 / 3.0 * math.pi * radius**3, rel=1e-3)
    assert gas.pressure_excess == q
    assert gas.constant == pytest.approx((P_OUT + q) * volume**k, rel=1e-14)
    assert gas.adiabatic_index == k and gas.outside_pressure == P_OUT
    with pytest.raises(ValueError, match=r"^particles:"):  # inward normals: negative volume
        EnclosedGas.at_equilibrium(idx, state.positions, -state.normals, areas, -curvature,
                                   3 * spacing, q, P_OUT, k)


@pytest.mark.parametrize("ratio", [15, 25])
def test_mesh_volume_follows_the_geometry_not_the_arrangement(ratio):
    """The gas volume of a sphere from its mesh and caps: within 1e-5 of 4/3 pi R^3 and moving
    by less than 1e-4 between a lattice and a 0.2 dx jitter, where the SPH quadrature with the
    particles' areas moves by more than 1e-3 (issue #12, item 3)."""
    radius = 0.012
    exact = 4.0 / 3.0 * math.pi * radius**3
    mesh, sph = [], []
    for jitter in (0.0, 0.2):
        sim = Simulation(sample.sphere(radius, radius / ratio, seed=2, jitter=jitter))
        ws = sim.workspace
        gas = EnclosedGas(np.arange(sim.state.count)).measure(
            sim.state.positions, ws.normals, ws.areas, ws.mean_curvature, sim.support_radius,
            remesh=True)
        mesh.append(gas.volume / exact - 1.0)
        sph.append(gas_volume(sim.state.positions, ws.normals, ws.areas) / exact - 1.0)
    print(f"\nR/dx = {ratio}: V / (4/3 pi R^3) - 1, lattice and 0.2 dx jitter: mesh "
          f"{mesh[0]:+.2e}, {mesh[1]:+.2e}; SPH areas {sph[0]:+.2e}, {sph[1]:+.2e}")
    assert max(abs(m) for m in mesh) < 1e-5 * (1 if ratio == 25 else 5)
    assert abs(mesh[1] - mesh[0]) < 1e-4
    assert abs(sph[1] - sph[0]) > 1e-3


def test_mesh_area_is_the_sphere_s_at_fourth_order_and_follows_the_geometry():
    """The curved area of a sphere's mesh (flat triangles plus caps, issue #12 item 2's energy):
    with the exact curvature it converges to 4 pi R^2 at fourth order in dx (the flat mesh alone
    misses 1e-3); with the fitted curvature it moves by less than 1e-5 between a lattice and a
    0.2 dx jitter, where the SPH areas' sum moves by more than 1e-3."""
    radius = 0.012
    exact = 4.0 * math.pi * radius**2
    errors = {}
    for ratio in (10, 25):
        fitted = []
        for jitter in (0.0, 0.2):
            sim = Simulation(sample.sphere(radius, radius / ratio, seed=2, jitter=jitter))
            ws, x = sim.workspace, sim.state.positions
            gas = EnclosedGas(np.arange(sim.state.count)).measure(
                x, ws.normals, ws.areas, ws.mean_curvature, sim.support_radius, remesh=True)
            fitted.append((mesh_area(x, ws.mean_curvature, gas.triangles) / exact - 1.0,
                           ws.areas.sum() / exact - 1.0))
            if jitter == 0.0:
                errors[ratio] = mesh_area(x, np.full(x.shape[0], 2.0 / radius),
                                          gas.triangles) / exact - 1.0
                flat = mesh_area(x, np.zeros(x.shape[0]), gas.triangles) / exact - 1.0
        print(f"\nR/dx = {ratio}: A / (4 pi R^2) - 1 = {errors[ratio]:+.2e} (exact curvature), "
              f"{flat:+.2e} (flat), fitted curvature lattice {fitted[0][0]:+.2e} -> jitter "
              f"{fitted[1][0]:+.2e}; SPH areas {fitted[0][1]:+.2e} -> {fitted[1][1]:+.2e}")
        assert abs(flat) > 1e-4
        assert abs(fitted[1][0] - fitted[0][0]) < 1e-5
        assert abs(fitted[1][1] - fitted[0][1]) > 1e-3
    order = math.log(abs(errors[10] / errors[25])) / math.log(2.5)
    print(f"order {order:.2f} (band > 3.5)")
    assert abs(errors[10]) < 2e-5
    assert order > 3.5


def test_remeshing_keeps_the_volume_continuous():
    sim = Simulation(sample.sphere(0.01, 0.01 / 15, seed=1, jitter=0.1))
    ws = sim.workspace
    args = (ws.normals, ws.areas, ws.mean_curvature, sim.support_radius)
    gas = EnclosedGas(np.arange(sim.state.count)).measure(sim.state.positions, *args, True)
    moved = sim.state.positions.copy()
    rng = np.random.default_rng(0)
    tangent = rng.normal(scale=0.3 * sim.spacing, size=moved.shape)
    moved += tangent - np.einsum("ij,ij->i", tangent, ws.normals)[:, None] * ws.normals
    moved *= (0.01 / np.linalg.norm(moved, axis=1))[:, None]  # back onto the sphere
    kept = gas.measure(moved, *args, remesh=False)
    fresh = kept.measure(moved, *args, remesh=True)
    assert fresh.volume == pytest.approx(kept.volume, rel=1e-14)
    assert not np.array_equal(fresh.triangles, kept.triangles)
    assert fresh.volume_offset != 0.0


V0 = 4.0 / 3.0 * math.pi * 0.01**3  # m^3
Q0 = 4.0 * 0.03 / 0.01  # Pa, Laplace pressure of a 1 cm soap bubble


@pytest.mark.parametrize("k", [1.0, 1.4])
@pytest.mark.parametrize("predicted", [V0 * (1 + 1e-3), V0 * (1 - 1e-2)], ids=["grown", "shrunk"])
def test_solve_without_compliance_is_explicit(k, predicted):
    gas = EnclosedGas(np.arange(4), P_OUT, (P_OUT + Q0) * V0**k, k)
    assert gas.solve(predicted, 0.0) == pytest.approx(gas.constant / predicted**k - P_OUT,
                                                      rel=1e-14)


# K = dt^2 sum A / (rho h + m_air): ~1e-10 m^3/Pa for a 1 cm bubble at dt = 1e-5 s, down to
# ~1e-20 for a step of 1e-10 s (a short last step), up to ~1e-6 for dt = 1e-3 s (max_dt).
COMPLIANCES = [1e-20, 1e-16, 1e-13, 1e-10, 1e-8, 1e-6]


@pytest.mark.parametrize("k", [1.0, 1.4])
@pytest.mark.parametrize("compliance", COMPLIANCES)
@pytest.mark.parametrize("predicted", [V0 * (1 + 1e-3), V0 * (1 - 1e-2)], ids=["grown", "shrunk"])
def test_solve_satisfies_the_state_law(k, compliance, predicted):
    gas = EnclosedGas(np.arange(4), P_OUT, (P_OUT + Q0) * V0**k, k)
    q = gas.solve(predicted, compliance)
    assert isinstance(q, float), repr(q)
    volume = predicted + compliance * q
    assert volume > 0.0
    residual = (P_OUT + q) * volume**k - gas.constant
    assert abs(residual) <= 1e-10 * gas.constant, (q, residual / gas.constant)


@pytest.mark.parametrize("compliance", [1e-24, 1e-20, 1e-16, 1e-10])
def test_isothermal_solve_matches_the_stable_root(compliance):
    # K q^2 + (V* + K p) q + (p V* - C) = 0; the root near the explicit q, in the form
    # q = 2 (C - p V*) / (b + sqrt(b^2 - 4 K (p V* - C))) that has no cancellation.
    gas = EnclosedGas(np.arange(4), P_OUT, (P_OUT + Q0) * V0, 1.0)
    predicted = V0 * (1 + 1e-3)
    b = predicted + compliance * P_OUT
    c0 = P_OUT * predicted - gas.constant
    expected = -2.0 * c0 / (b + math.sqrt(b * b - 4.0 * compliance * c0))
    assert gas.solve(predicted, compliance) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("k", [1.0, 1.4])
def test_more_compliance_means_a_smaller_pressure_rise(k):
    # a compressed gas pushes the film out within the step, so it needs less excess pressure
    gas = EnclosedGas(np.arange(4), P_OUT, (P_OUT + Q0) * V0**k, k)
    predicted = V0 * (1 - 1e-3)
    pressures = [gas.solve(predicted, K) for K in (0.0, 1e-12, 1e-10, 1e-8)]
    assert pressures[0] > Q0
    assert all(a > b for a, b in itertools.pairwise(pressures))


@pytest.mark.parametrize("particles", [np.arange(3), np.arange(0), np.arange(8).reshape(2, 4)],
                         ids=["3", "0", "2-d"])
def test_gas_needs_four_particles(particles):
    with pytest.raises(ValueError, match=r"^particles:"):
        EnclosedGas(particles)


@pytest.mark.parametrize("k", [0.9, 0.0, 1.7, 2.0, math.nan])
def test_gas_adiabatic_index_range(k):
    with pytest.raises(ValueError, match=r"^adiabatic_index:"):
        EnclosedGas(np.arange(4), adiabatic_index=k)


@pytest.mark.parametrize("p", [0.0, -1.0, math.nan])
def test_gas_outside_pressure_positive(p):
    with pytest.raises(ValueError, match=r"^outside_pressure:"):
        EnclosedGas(np.arange(4), outside_pressure=p)


# --- advected thickness -------------------------------------------------------------------------


def _thickness_inputs(n=50, seed=3):
    rng = np.random.default_rng(seed)
    advected = 5e-7 * (1.0 + 0.2 * rng.random(n))
    measured = 5e-7 * (1.0 + 0.2 * rng.random(n))
    volumes = 1e-13 * (1.0 + rng.random(n))
    divergence = 50.0 * (rng.random(n) - 0.5)
    return advected, measured, volumes, divergence


def _volume_ratio(out, measured, volumes):
    return float(np.sum(volumes * out / measured) / np.sum(volumes))


def test_advect_without_divergence_or_blend_is_unchanged():
    advected, measured, _, _ = _thickness_inputs()
    out = advect_thickness(advected, measured, np.zeros(advected.size), 1e-4, 0.0)
    assert np.allclose(out, advected, rtol=1e-15, atol=0.0)
    assert out is not advected


@pytest.mark.parametrize(("dt", "rate"), [(1e-4, 0.0), (1e-4, 10.0), (1e-3, 300.0), (0.05, 10.0)])
def test_advect_formula(dt, rate):
    advected, measured, _, divergence = _thickness_inputs()
    before = advected.copy()
    out = advect_thickness(advected, measured, divergence, dt, rate)
    blend = min(1.0, dt * rate)
    strain = np.clip(dt * divergence, -MAX_STRAIN, MAX_STRAIN)  # capped: bounded by construction
    expected = (1.0 - blend) * advected * np.exp(-strain) + blend * measured
    assert np.allclose(out, expected, rtol=1e-13, atol=0.0)
    assert np.all(out > 0.0)
    if blend == 0.0:
        assert np.all(out <= advected * np.e * (1 + 1e-15))
        assert np.all(out >= advected / np.e * (1 - 1e-15))
    assert np.array_equal(advected, before)  # the input is not modified


def test_uniform_divergence_scales_uniformly():
    advected, measured, _, _ = _thickness_inputs()
    for d in (-200.0, 30.0, 1000.0):
        out = advect_thickness(advected, measured, np.full(advected.size, d), 1e-3, 0.0)
        ratio = out / advected
        assert np.allclose(ratio, math.exp(-1e-3 * d), rtol=1e-13, atol=0.0)


def test_full_blend_gives_the_measured_thickness():
    advected, measured, _, divergence = _thickness_inputs()
    out = advect_thickness(advected, measured, divergence, 0.2, 10.0)
    assert np.allclose(out, measured, rtol=1e-13, atol=0.0)


@pytest.mark.parametrize(("dt", "rate"), [(1e-4, 0.0), (1e-4, 10.0), (0.5, 10.0)])
def test_match_volume_after_advection_keeps_the_liquid_volume(dt, rate):
    advected, measured, volumes, divergence = _thickness_inputs()
    raw = advect_thickness(advected, measured, divergence, dt, rate)
    out = match_volume(raw, measured, volumes)
    assert _volume_ratio(out, measured, volumes) == pytest.approx(1.0, rel=1e-12)
    ratio = out / raw  # one uniform factor
    assert np.ptp(ratio) <= 1e-13 * ratio.mean()
    assert ratio.mean() == pytest.approx(volumes.sum() / np.sum(volumes * raw / measured),
                                         rel=1e-13)


def test_match_volume_removes_any_uniform_factor():
    advected, measured, volumes, _ = _thickness_inputs()
    once = match_volume(advected, measured, volumes)
    for factor in (1e-3, 0.7, 42.0):
        assert np.allclose(match_volume(factor * advected, measured, volumes), once,
                           rtol=1e-13, atol=0.0)
    # a thickness that already describes the volume is kept
    assert np.allclose(match_volume(measured, measured, volumes), measured, rtol=1e-14, atol=0.0)


# --- surfactant set-up --------------------------------------------------------------------------


@pytest.mark.parametrize("state", [sample.square(0.01, 5e-4, jitter=0.2, seed=2),
                                   sample.sphere(0.01, 1e-3)], ids=["square", "sphere"])
def test_with_concentration_is_uniform_over_the_measured_areas(state):
    concentration = 3e-6
    out = with_concentration(state, concentration)
    areas = PointSurface(state, 3.0 * state.nominal_spacing).areas
    assert np.allclose(out.surfactant_amount / areas, concentration, rtol=1e-12, atol=0.0)
    assert out is not state
    assert np.all(state.surfactant_amount == 0.0)  # the input is not changed
    assert np.array_equal(out.positions, state.positions)
    assert np.array_equal(out.volumes, state.volumes)
    assert np.all(with_concentration(state, 0.0).surfactant_amount == 0.0)


@pytest.mark.parametrize("value", [-1e-6, math.nan, math.inf])
def test_with_concentration_bad_value(value):
    with pytest.raises(ValueError, match=r"^concentration:"):
        with_concentration(sample.square(0.01, 1e-3), value)


# --- XSPH ---------------------------------------------------------------------------------------


def test_xsph_keeps_uniform_motion_and_momentum_on_a_flat_film():
    state = sample.square(0.01, 5e-4, jitter=0.2, seed=4)
    radius = 3.0 * state.spacing
    surface = PointSurface(state, radius)
    nb = surface.neighbors
    h = surface.thickness()
    uniform = np.tile([0.1, -0.2, 0.05], (state.count, 1))
    out = xsph_velocity(nb.offsets, nb.indices, state.positions, state.normals, state.volumes,
                        h, uniform, 0.5, radius, 0)
    assert np.allclose(out, uniform, rtol=1e-14, atol=0.0)
    velocities = np.random.default_rng(5).normal(size=(state.count, 3))
    out = xsph_velocity(nb.offsets, nb.indices, state.positions, state.normals, state.volumes,
                        h, velocities, 0.5, radius, 0)
    change = (state.volumes[:, None] * (out - velocities)).sum(axis=0)
    scale = (state.volumes[:, None] * np.abs(out - velocities)).sum(axis=0)
    assert np.all(np.abs(change) <= 1e-12 * scale)
    assert np.abs(out - velocities).max() > 1e-3  # it does smooth
