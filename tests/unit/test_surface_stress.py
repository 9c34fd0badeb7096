"""The central pair form of the surface stress (``physics.viscosity``): rigid motions of a
curved film feel nothing, no linear or angular momentum moves, its continuum limit is
LB(u) + 2 grad(div u), and the limiter bounds the viscous step and the regulariser on any
neighbourhood, the worst ones included (clumps, voids, 3-neighbour particles)."""

import math

import numpy as np
import pytest
import scipy.sparse.linalg as sla
from scipy.spatial import cKDTree

from lamella import FilmState, Simulation, sample
from lamella.physics import viscosity
from lamella.physics.surfactant import with_concentration
from lamella.terms import Hyperviscosity, Viscosity

THICKNESS = 4e-7  # m
CONCENTRATION = 3.3e-6  # mol/m^2


def bubble(radius=0.013, spacing=0.013 / 14):
    return Simulation(with_concentration(sample.sphere(radius, spacing, THICKNESS, seed=3,
                                                       jitter=0.15), CONCENTRATION))


def ragged_film(seed: int) -> Simulation:
    """A sphere sampled with a density that varies 30-fold, near-coincident pairs and voids:
    particles with 3-10 neighbours and areas from a tenth of dx^2 to several dx^2."""
    rng = np.random.default_rng(seed)
    radius, count = 0.01, 2500
    points = rng.normal(size=(6 * count, 3))
    points /= np.linalg.norm(points, axis=1)[:, None]
    keep = rng.random(len(points)) < 0.03 + 0.97 * (0.5 + 0.5 * np.sin(9 * points[:, 0])) ** 4
    points = points[keep][:count]
    twins = points[: count // 20] + 1e-3 * rng.normal(size=(count // 20, 3))
    points = np.vstack([points, twins])
    points /= np.linalg.norm(points, axis=1)[:, None]
    spacing = math.sqrt(4 * math.pi * radius**2 / len(points))
    for _ in range(3):  # drop particles too lonely to be a film (fewer than 3 neighbours)
        near = cKDTree(points).query_ball_point(points, 2.8 * spacing / radius,
                                                return_length=True)
        points = points[near >= 4]
    state = FilmState.from_points(points * radius, points, spacing**2 * THICKNESS, THICKNESS,
                                  spacing=spacing)
    state.surfactant_amount[:] = 0.25 * CONCENTRATION * spacing**2  # tension > 0 in clumps
    return Simulation(state)


def operator_radius(sim: Simulation, limit: np.ndarray) -> float:
    """The spectral radius of C with the limiter ``limit``, 1/m^2, in the mass-weighted norm
    (where C is symmetric)."""
    ws = sim.workspace
    n = ws.thickness.shape[0]
    root = np.sqrt(np.repeat(ws.thickness * ws.areas, 3))

    def apply(x):
        v = (x / root).reshape(n, 3)
        return root * viscosity.stress_divergence(ws.surface, ws.thickness, ws.areas, v,
                                                  limit).reshape(-1)

    op = sla.LinearOperator((3 * n, 3 * n), matvec=apply, dtype=float)
    return float(abs(sla.eigsh(op, k=1, which="LM", return_eigenvectors=False, tol=1e-6)[0]))


def kinetic(sim, v):
    return float(0.5 * (sim.state.volumes[:, None] * v * v).sum())


def test_rigid_motion_of_a_curved_film_feels_no_viscosity_and_no_regulariser():
    sim = bubble()
    x = sim.state.positions
    omega, drift = np.array([3.0, -1.0, 2.0]), np.array([0.2, 0.1, -0.3])  # 1/s, m/s
    rigid = drift + np.cross(omega, x)
    ws, model = sim.workspace, sim.model
    sim_state = sim.sim_state
    sim_state.film.velocities = rigid
    acc = model.term(Viscosity).acceleration(model, sim_state, ws)
    change = model.term(Hyperviscosity).velocity_change(model, sim_state, ws, rigid)
    nu = 1e-6  # m^2/s
    scale_a = nu * np.abs(rigid).max() / sim.spacing**2  # a viscous acceleration of this flow
    print(f"\nrigid motion, N = {sim.state.count}: viscous |a| max {np.abs(acc).max():.2e} "
          f"m/s^2 against nu |v| / dx^2 = {scale_a:.2e}; regulariser |dv| max "
          f"{np.abs(change).max():.2e} m/s (expected 0 to round-off)")
    assert np.abs(acc).max() < 1e-11 * scale_a
    assert np.abs(change).max() < 1e-13 * np.abs(rigid).max()


def test_no_linear_or_angular_momentum_moves():
    sim = bubble()
    rng = np.random.default_rng(1)
    v = rng.normal(scale=0.05, size=(sim.state.count, 3))
    ws = sim.workspace
    limit = np.ones(sim.state.count)
    a = viscosity.stress_divergence(ws.surface, ws.thickness, ws.areas, v, limit)
    m = sim.state.volumes[:, None]
    scale = np.abs(m * a).sum()
    momentum = np.abs((m * a).sum(axis=0)).max() / scale
    angular = np.abs(np.cross(sim.state.positions, m * a).sum(axis=0)).max() / (scale * 0.013)
    print(f"\nrandom velocities: |sum m C(v)| / sum |m C(v)| = {momentum:.1e}, angular "
          f"{angular:.1e} (expected round-off)")
    assert momentum < 1e-13 and angular < 1e-13


@pytest.mark.parametrize(("sampling", "polarisation"), [
    ("disk", "compressional"), ("disk", "shear"),
    ("jittered square", "compressional"), ("jittered square", "shear")])
def test_continuum_limit_is_the_sheet_stress(sampling, polarisation):
    """u = U sin(k x) along x (compressional: C -> -3 U k^2 sin(k x)) or along y (shear:
    -U k^2 sin(k x)) on a flat film, 20 spacings per wavelength, away from the wire: the rate
    at which C damps the mode (its projection on the mode) within 3 % (disk sampled in rings)
    and 10 % (square lattice jittered by 0.2 dx; an exact square lattice gives 0.878 in shear:
    the central form needs an isotropic neighbourhood's fourth moments). Pointwise the sum is
    noisy on jittered samplings, as the scalar pair Laplacian is (rms 36-63 % against 29 %)."""
    side, spacing = 0.01, 1.25e-4
    k, speed = 2 * math.pi / 2.5e-3, 1e-2
    if sampling == "disk":
        state, band = sample.disk(0.5 * side, spacing, THICKNESS), 0.03
    else:
        state, band = sample.square(side, spacing, THICKNESS, seed=2, jitter=0.2), 0.10
    state = with_concentration(state, CONCENTRATION)
    column = 0 if polarisation == "compressional" else 1
    state.velocities[:, column] = speed * np.sin(k * state.positions[:, 0])
    sim = Simulation(state)
    ws = sim.workspace
    c = viscosity.stress_divergence(ws.surface, ws.thickness, ws.areas, state.velocities,
                                    np.ones(state.count))
    inside = np.all(np.abs(state.positions[:, :2]) < 0.35 * side, axis=1)
    factor = 3.0 if polarisation == "compressional" else 1.0
    expected = -factor * speed * k**2 * np.sin(k * state.positions[inside, 0])
    ratio = float(c[inside, column] @ expected / (expected @ expected))
    print(f"\n{sampling}, {polarisation} wave: C(u) projected on -{factor:g} U k^2 sin(k x): "
          f"{ratio:.3f} (expected 1, band {band:.0%})")
    assert abs(ratio - 1.0) < band


@pytest.mark.parametrize("seed", [0, 1])
def test_limiter_bounds_every_step_on_ragged_neighbourhoods(seed):
    sim = ragged_film(seed)
    ws, dx = sim.workspace, sim.spacing
    counts = np.diff(ws.surface.neighbors.offsets) - 1
    areas = ws.areas / dx**2
    eps = Hyperviscosity().factor
    alpha = eps * viscosity.HYPERVISCOUS_SCALE * (dx / math.pi) ** 4
    free = viscosity.limits(ws.central_rate, math.inf)
    raw = operator_radius(sim, free)
    limited = operator_radius(sim, viscosity.limits(ws.central_rate,
                                                    1 / (2 * math.sqrt(alpha))))
    ceiling = viscosity.VISCOUS_CEILING / dx**2
    viscous = operator_radius(sim, viscosity.limits(ws.central_rate,
                                                    ceiling))
    dt_nu = viscosity.viscous_time_step(1.0, dx)  # the viscous bound times nu, m^2
    print(f"\nragged film {seed}: N = {sim.state.count}, neighbours {counts.min()}-"
          f"{counts.max()}, areas {areas.min():.2f}-{areas.max():.1f} dx^2; regulariser "
          f"alpha rho^2 = {alpha * raw**2:.2f} unlimited, {alpha * limited**2:.3f} limited "
          f"(band <= 1); viscous step dt nu rho = {dt_nu * viscous:.3f} (band <= 1)")
    assert alpha * raw**2 > 1.0  # the neighbourhoods are bad enough to need the limiter
    assert alpha * limited**2 <= 1.0 + 1e-9
    assert dt_nu * viscous <= 1.0 + 1e-9
    # the regulariser never adds kinetic energy: random velocities, wires included
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=0.1, size=(sim.state.count, 3))
    wire = rng.random(sim.state.count) < 0.05
    v[wire] = 0.0
    after = v - viscosity.hyperviscous_change(ws.surface, ws.thickness, ws.areas, v, eps, dx,
                                              wire, ws.central_rate)
    assert kinetic(sim, after) <= kinetic(sim, v)
