"""Simulation: argument checks, time stepping (advance lands exactly, dt within the stable bound),
diagnostics, the time-step bounds, instability errors that keep the last good state, relax."""

import math

import numpy as np
import pytest

from lamella import ParticleFlag, PointSurface, sample
from lamella.params import FilmParameters
from lamella.physics.gas import mesh_volume
from lamella.physics.surfactant import with_concentration
from lamella.solver import Boundaries, Simulation, SimulationError
from lamella.terms import Hyperviscosity, default_terms

R_GAS = 8.31446261815324  # J/(mol K), CODATA 2018
DT = 1e-5  # s, below the stable dt of the square film (~3e-5 s)

BOUND_NAMES = {"advection", "flexural", "marangoni", "viscous", "diffusion", "force",
               "thickness_capillarity"}


def _square(**kwargs):
    return sample.square(0.01, 5e-4, **kwargs)


def _centre(state):
    """A free particle far from the wire: the one nearest the film's centre."""
    i = int(np.argmin(np.linalg.norm(state.positions, axis=1)))
    assert not state.has_flag(ParticleFlag.RIM)[i]
    return i


# --- construction -------------------------------------------------------------------------------


@pytest.mark.parametrize("state", [None, "film", np.zeros((4, 3))], ids=["None", "str", "array"])
def test_state_must_be_a_film_state(state):
    with pytest.raises(ValueError, match=r"^state:"):
        Simulation(state)  # type: ignore[arg-type]


@pytest.mark.parametrize("params", [{"density": 1000.0}, "soap", 3.0])
def test_params_must_be_film_parameters(params):
    with pytest.raises(ValueError, match=r"^params:"):
        Simulation(_square(), params)  # type: ignore[arg-type]


def test_enclosed_string_must_be_all():
    with pytest.raises(ValueError, match=r"^enclosed: 'some'"):
        Simulation(sample.sphere(0.01, 2e-3), enclosed="some")


@pytest.mark.parametrize("make", [
    lambda n: [np.array([0, 1, 2, n])], lambda n: [np.array([-1, 0, 1, 2])],
    lambda n: [np.array([], dtype=int)], lambda n: [np.arange(n).reshape(-1, 2)],
], ids=["too-large", "negative", "empty", "2-d"])
def test_enclosed_indices_out_of_range(make):
    bubble = sample.sphere(0.01, 2e-3)
    with pytest.raises(ValueError, match=r"^enclosed:"):
        Simulation(bubble, enclosed=make(bubble.count))


def test_enclosed_all_holds_the_laplace_pressure():
    bubble = sample.sphere(0.01, 2e-3)
    sim = Simulation(bubble, enclosed="all", outside_pressure=9e4, adiabatic_index=1.4)
    (gas,) = sim.gas
    # the gas sees the volume of the film's mesh with its curved caps (physics.gas)
    surface = PointSurface(bubble, 3.0 * bubble.nominal_spacing)
    areas = surface.areas
    volume = mesh_volume(bubble.positions, surface.mean_curvature(), gas.triangles)
    assert volume == pytest.approx(4 / 3 * np.pi * 0.01**3, rel=2e-3)  # R/dx = 5 only
    laplace = np.sum(2.0 * 0.04 * surface.mean_curvature() * areas) / areas.sum()
    assert gas.volume == pytest.approx(volume, rel=1e-12)
    assert gas.pressure_excess == pytest.approx(laplace, rel=1e-12)
    assert gas.constant == pytest.approx((9e4 + laplace) * volume**1.4, rel=1e-12)
    assert np.array_equal(gas.particles, np.arange(bubble.count))
    # and these are close to the sphere's: 4 gamma / R and 4/3 pi R^3 (coarse: R / dx = 5)
    assert gas.pressure_excess == pytest.approx(4.0 * 0.04 / 0.01, rel=5e-2)
    assert gas.volume == pytest.approx(4.0 / 3.0 * math.pi * 0.01**3, rel=5e-2)


@pytest.mark.parametrize("fraction", [1.0, 1.2])
def test_langmuir_film_at_or_above_saturation_is_rejected(fraction):
    params = FilmParameters(equation_of_state="langmuir", tension_clean=0.072)
    state = with_concentration(_square(), fraction * params.saturation_concentration)
    with pytest.raises(ValueError, match="saturation") as info:
        Simulation(state, params)
    assert str(info.value).startswith("surfactant_amount:")
    below = with_concentration(_square(), 0.5 * params.saturation_concentration)
    Simulation(below, params)  # fine


# --- step and advance ---------------------------------------------------------------------------


@pytest.mark.parametrize("dt", [0.0, -1.0, math.nan, math.inf])
def test_bad_dt(dt):
    sim = Simulation(_square())
    before = sim.state.positions.copy()
    with pytest.raises(ValueError, match=r"^dt:"):
        sim.step(dt)
    assert sim.steps == 0 and sim.time == 0.0
    assert np.array_equal(sim.state.positions, before)


@pytest.mark.parametrize("duration", [0.0, -1.0, math.nan, math.inf])
def test_bad_duration(duration):
    sim = Simulation(_square())
    with pytest.raises(ValueError, match=r"^duration:"):
        sim.advance(duration)
    assert sim.steps == 0 and sim.time == 0.0


class _StepRecorder:
    """A scene force of zero that records, at the start of every step (the step ``step`` and
    ``advance`` both take), the stable dt of that moment and the dt the previous step took."""

    def __init__(self):
        self.sim, self.stable, self.taken = None, [], []

    def __call__(self, time, state):
        if self.stable:
            self.taken.append(self.sim.dt)
        self.stable.append(self.sim.stable_dt()[0])
        return np.zeros((state.count, 3))

    def records(self):
        """(dt taken, stable dt) of every step so far."""
        return list(zip([*self.taken, self.sim.dt], self.stable, strict=True))


def test_advance_lands_exactly_in_stable_steps():
    recorder = _StepRecorder()
    sim = recorder.sim = Simulation(_square(), boundaries=Boundaries(forces=(recorder,)))
    n1 = sim.advance(1e-3)
    assert sim.time == 1e-3  # exactly: the target is 0.0 + 1e-3
    n2 = sim.advance(7.3e-4)
    records = recorder.records()
    # exactly the float sum 1e-3 + 7.3e-4 (here also the literal 1.73e-3, within 1 ulp)
    assert sim.time == 1e-3 + 7.3e-4
    assert abs(sim.time - 1.73e-3) <= math.ulp(1.73e-3)
    assert n1 + n2 == len(records) == sim.steps
    assert all(dt is not None and 0.0 < dt <= stable * (1.0 + 1e-9) for dt, stable in records)
    largest = max(stable for _, stable in records)
    assert n1 >= 1e-3 / largest and n2 >= 7.3e-4 / largest
    assert n1 + n2 <= 1.73e-3 / min(stable for _, stable in records) + 4
    diag = sim.diagnostics()
    assert diag["dt"] > 0.0 and diag["time"] == sim.time and diag["steps"] == sim.steps


def test_advance_takes_equal_steps():
    """A frame of 5.5 stable steps is 6 equal steps, not 4 full ones and 2 cut ones: a
    leapfrog whose step alternates between full and cut is not stable up to its Courant bound
    (``validation_flexural_wave`` run frame by frame blew up that way)."""
    recorder = _StepRecorder()
    sim = recorder.sim = Simulation(_square(), boundaries=Boundaries(forces=(recorder,)))
    stable, _ = sim.stable_dt()
    assert sim.advance(5.5 * stable) == 6
    taken = [dt for dt, _ in recorder.records()]
    print(f"\nsteps / stable dt: {[round(dt / stable, 6) for dt in taken]} (expected 6 x "
          f"{5.5 / 6:.6f})")
    assert all(dt == pytest.approx(5.5 * stable / 6, rel=1e-9) for dt in taken)
    assert sim.time == 5.5 * stable


def test_advance_shorter_than_one_step():
    sim = Simulation(_square())
    stable, _ = sim.stable_dt()
    assert sim.advance(0.25 * stable) == 1
    assert sim.time == 0.25 * stable
    assert sim.dt == pytest.approx(0.25 * stable, rel=1e-15)


def test_default_step_takes_the_stable_dt_and_names_its_bound():
    sim = Simulation(_square(jitter=0.2, seed=1))
    for _ in range(3):
        bounds = sim.time_step_bounds()
        expected, name = sim.stable_dt()
        dt = sim.step()
        assert dt == expected == sim.dt
        smallest = min(bounds, key=bounds.get)
        if name == "max_dt":
            assert dt == sim.params.max_dt < sim.params.courant * bounds[smallest]
        else:
            assert name == smallest and dt == sim.params.courant * bounds[name]
        assert sim.dt_bound == name
        assert sim.dt_bound in BOUND_NAMES | {"max_dt"}
    sim.step(DT)
    assert sim.dt_bound == "given" and sim.dt == DT


def test_max_dt_caps_the_step():
    sim = Simulation(_square(), FilmParameters(max_dt=1e-6))
    assert sim.stable_dt() == (1e-6, "max_dt")
    assert sim.step() == 1e-6
    assert sim.diagnostics()["dt_bound"] == "max_dt"


# --- diagnostics --------------------------------------------------------------------------------

KEYS = {"time", "steps", "dt", "dt_bound", "particle_count", "liquid_volume", "surfactant_amount",
        "kinetic_energy", "max_speed", "gas_pressure_excess", "gas_volume", "mean_thickness",
        "min_thickness", "max_thickness", "events"}


def test_diagnostics():
    state = with_concentration(_square(jitter=0.2, seed=3), 2e-6)
    state.velocities[:, 2] = np.where(state.has_flag(ParticleFlag.RIM), 0.0, 1e-3)
    sim = Simulation(state)
    for _ in range(3):
        sim.step()
    d = sim.diagnostics()
    assert KEYS <= set(d)
    assert d["time"] == sim.time and d["steps"] == 3 and d["dt"] == sim.dt > 0.0
    assert d["dt_bound"] in BOUND_NAMES | {"max_dt", "given"}
    assert d["particle_count"] == state.count
    assert d["liquid_volume"] == pytest.approx(float(sim.state.volumes.sum()), rel=1e-15)
    assert d["liquid_volume"] == pytest.approx(float(state.volumes.sum()), rel=1e-14)
    assert d["surfactant_amount"] == pytest.approx(float(sim.state.surfactant_amount.sum()),
                                                   rel=1e-14)
    v = sim.state.velocities
    speed = np.linalg.norm(v, axis=1)
    ke = 0.5 * np.sum(sim.params.density * sim.state.volumes * speed**2)
    assert d["kinetic_energy"] == pytest.approx(ke, rel=1e-12) and ke > 0.0
    assert d["max_speed"] == pytest.approx(speed.max(), rel=1e-14)
    assert d["gas_pressure_excess"] == [] and d["gas_volume"] == []
    surface = PointSurface(sim.state, sim.params.support_factor * state.nominal_spacing)
    h = surface.thickness()
    assert d["min_thickness"] == pytest.approx(h.min(), rel=1e-12)
    assert d["max_thickness"] == pytest.approx(h.max(), rel=1e-12)
    assert d["mean_thickness"] == pytest.approx(sim.state.volumes.sum() / surface.areas.sum(),
                                                rel=1e-12)
    assert d["min_thickness"] <= d["mean_thickness"] <= d["max_thickness"]
    assert set(d["events"]) >= {"contacts"} and d["events"]["contacts"] == 0
    d["events"]["contacts"] = 99  # a copy
    assert sim.diagnostics()["events"]["contacts"] == 0


def test_diagnostics_of_a_bubble_report_its_gas():
    sim = Simulation(sample.sphere(0.01, 2e-3), enclosed="all")
    sim.step()
    d = sim.diagnostics()
    assert len(d["gas_pressure_excess"]) == len(d["gas_volume"]) == 1
    assert d["gas_volume"] == [sim.gas[0].volume]
    assert d["gas_pressure_excess"] == [sim.gas[0].pressure_excess]
    assert d["gas_volume"][0] == pytest.approx(4.0 / 3.0 * math.pi * 0.01**3, rel=5e-2)
    assert d["gas_pressure_excess"][0] == pytest.approx(4.0 * 0.04 / 0.01, rel=5e-2)


# --- time-step bounds ---------------------------------------------------------------------------


def _film_with_surfactant():
    state = _square(jitter=0.2, seed=5)
    surface = PointSurface(state, 3.0 * state.nominal_spacing)
    rng = np.random.default_rng(6)
    state.surfactant_amount = 2e-6 * (1.0 + 0.3 * rng.random(state.count)) * surface.areas
    return state


@pytest.mark.parametrize("air", [0.0, 0.03])
def test_flexural_bound(air):
    state = _film_with_surfactant()
    params = FilmParameters(air_added_mass=air)
    sim = Simulation(state, params)
    surface = PointSurface(state, params.support_factor * state.nominal_spacing,
                           kernel=params.kernel)
    h = surface.thickness()
    concentration = state.surfactant_amount * h / state.volumes
    gamma = params.tension_clean - R_GAS * params.temperature * concentration
    expected = state.nominal_spacing / math.sqrt(
        2.0 * gamma.max() / (params.density * h.min() + air))
    assert sim.time_step_bounds()["flexural"] == pytest.approx(expected, rel=1e-9)


def test_air_added_mass_raises_the_flexural_bound():
    state = _film_with_surfactant()
    plain = Simulation(state).time_step_bounds()["flexural"]
    loaded = Simulation(state, FilmParameters(air_added_mass=0.03)).time_step_bounds()
    h_min = PointSurface(state, 3.0 * state.nominal_spacing).thickness().min()
    rho_h = 1000.0 * h_min
    assert loaded["flexural"] > plain
    assert loaded["flexural"] / plain == pytest.approx(math.sqrt((rho_h + 0.03) / rho_h),
                                                       rel=1e-12)


# --- instability --------------------------------------------------------------------------------


def _poke(index, value, start):
    """A scene force that sets the acceleration of one particle along z from time ``start``."""
    def force(time, state):
        out = np.zeros((state.count, 3))
        if time >= start:
            out[index, 2] = value
        return out

    return force


def _run_until_failure(sim):
    """Steps of DT until one fails; returns the error and the state before the failing step."""
    for _ in range(5):
        before = sim.state.copy()
        steps, time = sim.steps, sim.time
        try:
            sim.step(DT)
        except SimulationError as error:
            return error, before, steps, time
    pytest.fail("no SimulationError was raised")


def _assert_state_kept(sim, before, steps, time):
    assert sim.steps == steps and sim.time == time
    for name in ("positions", "velocities", "thickness", "surfactant_amount"):
        assert np.array_equal(getattr(sim.state, name), getattr(before, name)), name


@pytest.mark.parametrize("hyperviscosity", [0.0, 0.3])
def test_non_finite_scene_force_is_a_simulation_error(hyperviscosity):
    # NaN acceleration of one free particle from step 3 on (the force is called with the time at
    # the start of the step: 2 DT for step 3). The error must name that particle, also when the
    # hyperviscous filter (default 0.3) would smear the NaN over its neighbours.
    state = _square()
    p = _centre(state)
    force = _poke(p, math.nan, 1.5 * DT)
    sim = Simulation(state, boundaries=Boundaries(forces=(force,)),
                     terms=default_terms(Hyperviscosity(factor=hyperviscosity)))
    error, before, steps, time = _run_until_failure(sim)
    assert (error.step, error.quantity, error.particle) == (3, "velocity", p)
    message = str(error)
    assert "step 3" in message and "velocity" in message and f"particle {p}" in message
    _assert_state_kept(sim, before, steps, time)


def test_overflowing_velocity_is_a_simulation_error():
    # A finite force whose velocity overflows to inf (1e308 m/s^2 over a given dt of 10 s):
    # the step's check must report it, not a lower-level argument check.
    state = _square()
    p = _centre(state)
    sim = Simulation(state, boundaries=Boundaries(forces=(_poke(p, 1e308, 0.0),)),
                     terms=default_terms(Hyperviscosity(factor=0.0)))
    before = sim.state.copy()
    with pytest.raises(SimulationError) as info, np.errstate(over="ignore"):
        sim.step(10.0)
    assert (info.value.step, info.value.quantity, info.value.particle) == (1, "velocity", p)
    _assert_state_kept(sim, before, 0, 0.0)


def test_speed_above_max_speed_is_a_simulation_error():
    state = _square()
    p = _centre(state)
    # 1e8 m/s^2 for DT = 1e-5 s: 1000 m/s, above max_speed = 100 m/s
    sim = Simulation(state, boundaries=Boundaries(forces=(_poke(p, 1e8, 1.5 * DT),)))
    error, before, steps, time = _run_until_failure(sim)
    assert (error.step, error.quantity, error.particle) == (3, "speed", p)
    message = str(error)
    assert "step 3" in message and f"particle {p}" in message and "max_speed" in message
    assert "state of step 2 is kept" in message
    _assert_state_kept(sim, before, steps, time)
    # the simulation can go on from the kept state (here with the force still on: same error)
    with pytest.raises(SimulationError):
        sim.step(DT)


@pytest.mark.parametrize("shape", [(2, 3), (441, 2), (441,), (3, 441)])
def test_scene_force_of_the_wrong_shape(shape):
    state = _square()
    assert state.count == 441

    def force(time, s):
        return np.zeros(shape)

    sim = Simulation(state, boundaries=Boundaries(forces=(force,)))
    with pytest.raises(ValueError, match="shape"):
        sim.step()
    assert sim.steps == 0 and sim.time == 0.0


# --- relax --------------------------------------------------------------------------------------


def _moving_square():
    state = _square()
    rng = np.random.default_rng(8)
    free = ~state.has_flag(ParticleFlag.RIM)
    state.velocities[free, 2] = 1e-3 * rng.standard_normal(free.sum())
    return state


def test_relax_resets_velocities_time_and_steps():
    state = _moving_square()
    sim = Simulation(state)
    stable, _ = sim.stable_dt()
    sim.relax(5.0 * stable, damping_time=2.0 * stable)
    assert sim.time == 0.0 and sim.steps == 0
    assert np.all(sim.state.velocities == 0.0)
    assert sim.diagnostics()["kinetic_energy"] == 0.0
    assert np.array_equal(sim.state.volumes, state.volumes)
    assert not np.array_equal(sim.state.positions, state.positions)  # it did run
    sim.step()  # and goes on
    assert sim.steps == 1


@pytest.mark.parametrize("damping", [0.0, -1e-3, math.nan, math.inf])
def test_relax_bad_damping_time(damping):
    sim = Simulation(_moving_square())
    before = sim.state.copy()
    with pytest.raises(ValueError, match=r"^damping_time:"):
        sim.relax(1e-4, damping)
    assert np.array_equal(sim.state.velocities, before.velocities)


@pytest.mark.parametrize("duration", [0.0, -1e-3, math.nan])
def test_relax_bad_duration(duration):
    sim = Simulation(_moving_square())
    sim.step(DT)
    with pytest.raises(ValueError, match=r"^duration:"):
        sim.relax(duration, 1e-3)
    assert sim.steps == 1 and sim.time == DT  # an invalid call changes nothing


def test_neighbor_cache_changes_no_bit_of_a_run():
    """A burst (ruptures and conversions every step) run with the neighbour cache and with a
    fresh search every step: the same positions and velocities, bit for bit."""
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation

    runs = []
    for skin in (0.2, 0.0):
        scene = load_scene("bubble_burst")
        sim = build_simulation(scene)
        sim.neighbor_cache.skin = skin
        for _ in range(6):
            sim.advance(scene.output.frame_time)
        runs.append(sim)
    cached, fresh = runs
    print(f"\n{cached.steps} steps: cache searches {cached.neighbor_cache.searches}, subsets "
          f"{cached.neighbor_cache.subsets}, reuses {cached.neighbor_cache.reuses}; fresh "
          f"searches {fresh.neighbor_cache.searches}; droplets {cached.droplets.count}")
    assert cached.droplets.count > 0 and cached.neighbor_cache.subsets > 0
    assert cached.neighbor_cache.searches < fresh.neighbor_cache.searches
    for a, b in ((cached.state, fresh.state), (cached.droplets, fresh.droplets)):
        assert np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.velocities, b.velocities)
