"""Drainage (issue #16, item 4; ``lamella.physics.drainage``): the liquid between a film's two
immobile faces flows down a vertical film as the Poiseuille flux h^3 / (12 mu) rho g.

The thinning law (Mysels, Shinoda and Frankel 1959, ch. 4): a vertical film of uniform
thickness h0 held at its top, gravity only, thins below the top as

    h(z, t) = sqrt(4 mu z / (rho g t))   for z < rho g h0^2 t / (4 mu),   h0 below,

z the depth below the top (the characteristics of dh/dt + dq/dz = 0, q = rho g h^3 / (12 mu)).
Here on a 1 cm square film at h0 = 3 um and mu = 2 mPa s (no preset uses either), its particles
held in place (the faces immobile), for 600 s: the front is 6.6 mm down. The capillary flux is
on at the default tension; it changes the law by less than the discretisation does at these
scales, (gamma / 2) h / L^2 ~ 1e-4 Pa against rho g L ~ 10 Pa."""

from __future__ import annotations

import numpy as np
import pytest

from lamella import sample
from lamella.params import FilmParameters
from lamella.physics.drainage import drainage_bounds, drainage_rate
from lamella.solver import Simulation
from lamella.surface import PointSurface

SIDE, H0, MU, RHO, G = 0.01, 3e-6, 2e-3, 1000.0, 9.81
DURATION = 600.0  # s


def drain_fixed_film(spacing: float, tension: float, duration: float = DURATION
                     ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """(depth below the top (m), thickness (m)) of the centre column after ``duration`` (s),
    the relative change of the total volume and the steps taken; explicit steps at 0.8 of the
    drainage bounds."""
    state = sample.square(SIDE, spacing, H0)
    surface = PointSurface(state, 3 * spacing)
    n = state.count
    cell = SIDE / round(SIDE / spacing)
    areas = np.full(n, cell * cell)  # the lattice's own areas: h = V / A exactly at the start
    volumes = state.volumes.copy()
    gravity = np.array([0.0, -G, 0.0])
    gamma = np.full(n, tension)
    nb = surface.neighbors
    t, steps = 0.0, 0
    while t < duration:
        bounds = drainage_bounds(volumes / areas, gamma, gravity, RHO, MU, spacing)
        dt = min(1.0, 0.8 * min(bounds.values()), duration - t)
        volumes = volumes + dt * drainage_rate(nb.offsets, nb.indices, surface.pair_weights,
                                               areas, volumes / areas, gamma, state.positions,
                                               gravity, RHO, MU)
        t += dt
        steps += 1
        assert volumes.min() > 0.0, (steps, t)
    x, y = state.positions[:, 0], state.positions[:, 1]
    column = np.abs(x) < 1e-9
    top = y.max() + 0.5 * cell  # the top row's cell ends half a spacing above it
    order = np.argsort(top - y[column])
    depth = (top - y[column])[order]
    thickness = (volumes / areas)[column][order]
    drift = abs(volumes.sum() - state.volumes.sum()) / state.volumes.sum()
    return depth, thickness, drift, steps


def mysels(depth: np.ndarray, duration: float = DURATION) -> np.ndarray:
    return np.minimum(H0, np.sqrt(4 * MU * depth / (RHO * G * duration)))


@pytest.mark.slow
def test_a_vertical_film_thins_as_the_poiseuille_law_says():
    depth, thickness, drift, _ = drain_fixed_film(2.5e-4, 0.03)
    front = RHO * G * H0**2 * DURATION / (4 * MU)
    ratio = thickness / mysels(depth)
    band = (depth > 1.5e-3) & (depth < 0.75 * front)  # 6 spacings below the top to the front
    print(f"\nvolume drift {drift:.2e}; front {front * 1e3:.2f} mm; h / Mysels over "
          f"{depth[band].min() * 1e3:.2f}-{depth[band].max() * 1e3:.2f} mm: "
          f"{ratio[band].min():.3f}-{ratio[band].max():.3f} (expected 1, band 0.90-1.10)")
    for d, h, r in zip(depth[band], thickness[band], ratio[band], strict=True):
        print(f"  {d * 1e3:.3f} mm: h {h * 1e6:.3f} um, Mysels {h / r * 1e6:.3f} um, {r:.3f}")
    assert drift < 1e-13
    assert np.all(np.abs(ratio[band] - 1.0) < 0.10)
    print(f"bottom row: h / h0 = {thickness[-1] / H0:.2f}")
    assert thickness[-1] > 2 * H0  # the liquid gathers at the held bottom


@pytest.mark.slow
def test_the_thinning_law_converges_at_first_order():
    errors = []
    for spacing in (2.5e-4, 1.25e-4):
        depth, thickness, _, _ = drain_fixed_film(spacing, 0.0)
        band = (depth > 1.5e-3) & (depth < 4.5e-3)
        errors.append(float(np.max(np.abs(thickness[band] / mysels(depth[band]) - 1.0))))
    print(f"\nlargest |h / Mysels - 1| over 1.5-4.5 mm: {errors[0]:.4f} at dx = 0.25 mm, "
          f"{errors[1]:.4f} at 0.125 mm (ratio {errors[1] / errors[0]:.2f}; first order: 0.5; "
          f"band < 0.75)")
    assert errors[1] < 0.75 * errors[0]  # measured 0.62: still short of the asymptotic 0.5



@pytest.mark.slow
def test_a_long_drainage_keeps_its_volume_and_pinches_next_to_the_wet_bottom():
    """The same film for 1200 s, over 10^4 steps (the liquid gathering at the held bottom
    shortens the capillary bound): the volume is kept to round-off, no volume turns negative,
    the column's thickness rises monotonically from the thinned top down to 8 mm and follows
    the thinning law there, and next to the wet bottom the film pinches: the capillary suction
    of the thick bottom thins a neck beside it below the film above, the marginal pinching of
    Aradian, Raphael and de Gennes (2001)."""
    duration = 1200.0
    depth, thickness, drift, steps = drain_fixed_film(2.5e-4, 0.03, duration)
    ratio = thickness / mysels(depth, duration)
    upper = depth < 8e-3
    band = (depth > 2e-3) & upper
    rises = np.diff(thickness[upper]) / thickness[upper][1:]
    above = thickness[upper][-1]
    neck = thickness[(depth > 8e-3) & (depth < 9.5e-3)].min()
    print(f"\n{steps} steps to {duration:.0f} s: volume drift {drift:.2e} (band 1e-13); "
          f"h / Mysels {ratio[band].min():.3f}-{ratio[band].max():.3f} over 2-8 mm (band "
          f"0.90-1.10); smallest relative rise down to 8 mm {rises.min():.2e} (band >= 0); "
          f"neck {neck / above:.3f} of the film above it (band < 1); bottom h / h0 "
          f"{thickness[-1] / H0:.2f}")
    assert steps >= 10_000
    assert drift < 1e-13
    assert rises.min() >= 0.0
    assert np.all(np.abs(ratio[band] - 1.0) < 0.10)
    assert neck < above and thickness[-1] > 2 * H0

def test_drainage_in_the_step_moves_liquid_down_and_keeps_the_volume():
    """A vertical 20 um film on its square wire, 40 steps: the drained run's top third loses the
    flux q0 = rho g h0^3 / (12 mu) across its lower edge (the film there still uniform), within
    20 %; without drainage no particle's volume changes; the total is kept to 1e-13."""
    h0, mu = 2e-5, 1e-3
    start = sample.square(SIDE, 5e-4, h0)
    top = start.positions[:, 1] > SIDE / 6  # the top third, by the particles' start
    runs = {}
    for drainage in (False, True):
        params = FilmParameters(gravity=(0.0, -G, 0.0), viscosity=mu, drainage=drainage)
        sim = Simulation(start.copy(), params)
        for _ in range(40):
            sim.step()
        runs[drainage] = sim
    dry, wet = runs[False].state, runs[True].state
    assert np.array_equal(dry.volumes, start.volumes)
    total = start.volumes.sum()
    assert abs(wet.volumes.sum() - total) / total < 1e-13
    lost = start.volumes[top].sum() - wet.volumes[top].sum()
    width = np.ptp(start.positions[:, 0]) + 5e-4  # the lattice's cells span a spacing more
    expected = RHO * G * h0**3 / (12 * mu) * width * runs[True].time
    print(f"\ntop third lost {lost:.4e} m^3 in {runs[True].time * 1e3:.3f} ms; "
          f"q0 x width x t = {expected:.4e} m^3 (ratio {lost / expected:.3f})")
    assert lost == pytest.approx(expected, rel=0.2)
    assert "drainage" in runs[True].time_step_bounds()


def test_drainage_needs_a_viscosity():
    with pytest.raises(ValueError, match="drainage: true needs viscosity > 0"):
        FilmParameters(drainage=True, viscosity=0.0)


def test_held_particles_stay_put_and_step_at_transport_bounds():
    """``solver.hold_particles``: no particle moves, velocities are 0, and dt is set by the
    transport's bounds (drainage and diffusion here), not by the film's waves; volume kept."""
    start = sample.square(SIDE, 5e-4, 1e-6)
    params = FilmParameters(gravity=(0.0, -G, 0.0), drainage=True, hold_particles=True,
                            max_dt=100.0)
    sim = Simulation(start.copy(), params)
    bounds = sim.time_step_bounds()
    assert set(bounds) == {"diffusion", "drainage", "drainage_capillary"}
    dt, bound = sim.stable_dt()
    assert bound == min(bounds, key=bounds.get)
    assert dt == pytest.approx(params.courant * min(bounds.values())) and dt > 1.0
    for _ in range(20):
        sim.step()
    film = sim.state
    assert np.array_equal(film.positions, start.positions)
    assert not film.velocities.any()
    assert abs(film.volumes.sum() - start.volumes.sum()) / start.volumes.sum() < 1e-13
    top = start.positions[:, 1] > 0.4 * SIDE
    assert film.volumes[top].sum() < start.volumes[top].sum()  # drained from the top
    dry = Simulation(start.copy(), params.replace(drainage=False, surface_diffusivity=0.0))
    assert dry.stable_dt() == (100.0, "max_dt")  # nothing bounds a held film at rest


def test_held_particles_refuse_a_moving_wire():
    from lamella.boundary import Translation
    from lamella.model import Boundaries

    with pytest.raises(ValueError, match=r"solver.hold_particles: .* a wire moves \(Translation\)"):
        Simulation(sample.square(SIDE, 5e-4, 1e-6), FilmParameters(hold_particles=True),
                   Boundaries(motion=Translation((0.0, 0.0, 1e-3))))


def test_a_draining_run_resumes_to_the_same_bytes(tmp_path):
    """``vertical_film_drainage`` (held particles, volumes changing every step) resumed from a
    checkpoint writes the frames of an uninterrupted run, byte for byte."""
    from lamella.runner import run
    from lamella.scene import load_scene

    scene = load_scene("vertical_film_drainage", {"output.checkpoint_every": 1})
    run(scene, tmp_path / "full", 6)
    run(scene, tmp_path / "split", 3)
    run(scene, tmp_path / "split", 6, resume=True)
    for frame in range(4, 7):
        name = f"frames/frame_{frame:05d}.vtp"
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "split" / name).read_bytes()
