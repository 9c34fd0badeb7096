"""Particle shifting (``lamella.physics.shifting``, issue #12 item 7): the shifts vanish on a
lattice and reduce a disordered film's concentration spread; the remap conserves volume,
surfactant and momentum to round-off and leaves uniform fields (a translating film) exactly as
they were; a film that shifts, without the background pressure, keeps its particles and totals
over a run."""

import numpy as np

from lamella import Simulation, sample
from lamella.backends.numba.operators import shift_exchange
from lamella.params import FilmParameters
from lamella.physics.shifting import MAX_SHIFT, remap, shift_displacements
from lamella.physics.surfactant import with_concentration
from lamella.surface import PointSurface
from lamella.terms import Marangoni
from lamella.terms.registry import default_terms

SIDE, SPACING, THICKNESS, GAMMA0 = 0.01, 2.5e-4, 5e-7, 4.1e-6  # m, m, m, mol/m^2


def film(jitter):
    return with_concentration(sample.square(SIDE, SPACING, THICKNESS, seed=5, jitter=jitter),
                              GAMMA0)


def shifts_of(sim, coefficient=0.05):
    ws, p = sim.workspace, sim.params
    return shift_displacements(ws.surface, sim.state, ws.thickness, ws.edge_weight, ws.wire,
                               coefficient, sim.spacing, p.kernel.code)


def concentration_spread(state, support_radius):
    c = PointSurface(state, support_radius).thickness() / state.volumes  # sum_j W_ij, 1/m^2
    return float(np.std(c) / np.mean(c))


def test_shifts_vanish_on_a_lattice_and_order_a_disordered_film():
    lattice = Simulation(film(0.0))
    still = np.abs(shifts_of(lattice)).max() / SPACING
    sim = Simulation(film(0.2))
    s = shifts_of(sim)
    moved = sim.state.copy()
    moved.positions = moved.positions + s
    before = concentration_spread(sim.state, sim.support_radius)
    after = concentration_spread(moved, sim.support_radius)
    largest = np.linalg.norm(s, axis=1).max() / SPACING
    print(f"\nlargest shift on a lattice {still:.2e} dx; on a 0.2 dx jitter {largest:.3f} dx "
          f"(cap {MAX_SHIFT}); concentration spread {before:.4f} -> {after:.4f} after one shift")
    assert still < 1e-9
    assert largest <= MAX_SHIFT * (1 + 1e-12)
    assert after < 0.9 * before
    assert np.all(s[sim.workspace.wire] == 0.0)
    normal = np.einsum("ij,ij->i", s, sim.workspace.normals)
    assert np.abs(normal).max() < 1e-12 * SPACING  # tangential


def test_remap_conserves_and_keeps_uniform_fields():
    sim = Simulation(film(0.2))
    ws, state = sim.workspace, sim.state
    s = shifts_of(sim, 0.5)
    rng = np.random.default_rng(3)
    velocities = rng.normal(size=(state.count, 3))
    volumes, amounts, moved = remap(ws.surface, state.positions, s, ws.areas, ws.thickness,
                                    ws.concentration, state.volumes, state.surfactant_amount,
                                    velocities, sim.params.kernel.code)
    momentum0 = (state.volumes[:, None] * velocities).sum(axis=0)
    momentum = (volumes[:, None] * moved).sum(axis=0)
    dv = abs(volumes.sum() / state.volumes.sum() - 1)
    ds = abs(amounts.sum() / state.surfactant_amount.sum() - 1)
    dp = np.abs(momentum - momentum0).max() / np.abs(state.volumes[:, None] * velocities).sum()
    changed = np.abs(volumes / state.volumes - 1).max()
    print(f"\nremap: volumes change by up to {changed:.2%}; totals: volume {dv:.1e}, surfactant "
          f"{ds:.1e}, momentum {dp:.1e}")
    assert changed > 1e-3  # the remap moved liquid
    assert dv < 1e-14 and ds < 1e-14 and dp < 1e-14
    # a uniform velocity is carried exactly (the remap is Galilean invariant)
    uniform = np.tile([0.3, -0.1, 0.0], (state.count, 1))
    _, _, carried = remap(ws.surface, state.positions, s, ws.areas, ws.thickness,
                          ws.concentration, state.volumes, state.surfactant_amount, uniform,
                          sim.params.kernel.code)
    assert np.abs(carried - uniform).max() < 1e-14


def test_pair_fluxes_are_antisymmetric_to_the_bit():
    sim = Simulation(film(0.2))
    ws, state = sim.workspace, sim.state
    s = shifts_of(sim, 0.5)
    nb = ws.surface.neighbors
    out = shift_exchange(nb.offsets, nb.indices, state.positions, s, ws.areas,
                         np.ones((state.count, 1)), sim.support_radius, sim.params.kernel.code)
    assert abs(out.sum()) < 1e-14 * np.abs(out).sum()


def test_a_shifting_film_without_background_pressure_keeps_its_totals():
    # 0.15 dx: on a 0.2 dx jitter a few interior particles are read as free edges (weights of a
    # few per cent), whose pull, without p_b's resistance, tears the film within 10 steps
    # (docs/design/dynamics.md, Rayleigh-Taylor)
    state = film(0.15)
    sim = Simulation(state, FilmParameters(shifting=0.05),
                     terms=default_terms(Marangoni(background_pressure=0.0)))
    volume, amount = state.volumes.sum(), state.surfactant_amount.sum()
    for _ in range(50):
        sim.step()
    momentum = np.abs((sim.state.volumes[:, None] * sim.state.velocities).sum(axis=0)).max()
    scale = (sim.state.volumes * np.linalg.norm(sim.state.velocities, axis=1)).sum()
    print(f"\n50 steps: volume {sim.state.volumes.sum() / volume - 1:.1e}, surfactant "
          f"{sim.state.surfactant_amount.sum() / amount - 1:.1e}, momentum / sum |p| "
          f"{momentum / scale:.1e}, max speed {sim.diagnostics()['max_speed']:.3g} m/s")
    assert abs(sim.state.volumes.sum() / volume - 1) < 1e-13
    assert abs(sim.state.surfactant_amount.sum() / amount - 1) < 1e-13
    assert sim.state.count == state.count


def test_mean_pressure_reference_changes_only_the_constant():
    """``pressure_reference = 'mean'``: the pair pressure's area-weighted mean is p_b, and on a
    lattice (where the pair form of a constant pushes nothing inside) the Marangoni force is
    that of the largest-tension reference."""
    from lamella.terms.marangoni import PressureReference

    state = film(0.0)
    x = state.positions[:, 0] / SIDE
    state.surfactant_amount = state.surfactant_amount * (1.0 + 0.05 * x)  # a tension gradient
    forces, levels = {}, {}
    for reference in PressureReference:
        term = Marangoni(background_pressure=0.0, pressure_reference=reference)
        sim = Simulation(state, terms=default_terms(term))
        ws = sim.workspace
        forces[reference] = term.acceleration(sim.model, sim.sim_state, ws)
        gamma = ws.surface_tension
        ref = (np.sum(ws.areas * gamma) / ws.areas.sum() if reference is PressureReference.MEAN
               else gamma.max())
        levels[reference] = float(np.sum(ws.areas * 2.0 * (ref - gamma)) / ws.areas.sum())
    inside = np.abs(state.positions).max(axis=1) < 0.3 * SIDE  # far from the frame
    a, b = forces[PressureReference.LARGEST][inside], forces[PressureReference.MEAN][inside]
    difference = np.abs(a - b).max() / np.abs(a).max()
    print(f"\nmean pressure: largest reference {levels[PressureReference.LARGEST]:.3g} N/m, "
          f"mean reference {levels[PressureReference.MEAN]:.2g} N/m; force difference inside "
          f"{difference:.1e} of the force")
    assert abs(levels[PressureReference.MEAN]) < 1e-15
    assert levels[PressureReference.LARGEST] > 1e-4
    assert difference < 1e-3
