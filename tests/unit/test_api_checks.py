"""The Python API checks its arguments (issue 11, class 12): each bad argument is a ValueError
that names it and what is allowed, raised on construction, never NumPy's broadcast message nor
a failure later inside a step."""

import math

import numpy as np
import pytest

from lamella import sample
from lamella.boundary import (
    BoxObstacle,
    PlaneObstacle,
    Rotation,
    ScriptedPath,
    SphereObstacle,
    Translation,
)
from lamella.physics.surfactant import with_concentration
from lamella.solver import Boundaries, Simulation, SimulationError
from lamella.state import FilmState

N = 5
POINTS = np.column_stack([np.arange(N) * 1e-3, np.zeros(N), np.zeros(N)])
UP = np.tile([0.0, 0.0, 1.0], (N, 1))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"volumes": np.ones(N + 1)}, r"^volumes: shape \(6,\); allowed: a number or shape \(5,\)"),
    ({"volumes": np.ones((N, 1))}, r"^volumes: shape \(5, 1\); allowed: a number or shape"),
    ({"thickness": np.ones((1, N))}, r"^thickness: shape \(1, 5\); allowed: a number or shape"),
    ({"thickness": np.ones(N - 1)}, r"^thickness: shape \(4,\)"),
    ({"volumes": "x"}, r"^volumes: cannot be read as numbers"),
    ({"positions": POINTS[:, :1]}, r"^positions: shape \(5, 1\); allowed: \(N, 3\)"),
    ({"normals": UP[:-1]}, r"^normals: shape \(4, 3\); allowed: \(5, 3\)"),
    ({"flags": np.zeros(N + 2, dtype=np.uint32)}, r"^flags: shape \(7,\), expected \(5,\)"),
], ids=["volumes N+1", "volumes (N,1)", "thickness (1,N)", "thickness N-1", "volumes string",
        "positions (N,1)", "normals N-1", "flags N+2"])
def test_from_points_names_the_argument_and_its_shape(kwargs, message):
    args = {"positions": POINTS, "normals": UP, "volumes": 1e-9, "thickness": 5e-7, **kwargs}
    with pytest.raises(ValueError, match=message):
        FilmState.from_points(**args)


def test_from_points_takes_scalars_and_arrays():
    a = FilmState.from_points(POINTS, UP, 1e-9, 5e-7)
    b = FilmState.from_points(POINTS, UP, np.full(N, 1e-9), [5e-7] * N)
    assert np.array_equal(a.volumes, b.volumes) and np.array_equal(a.thickness, b.thickness)


NAN, INF = math.nan, math.inf


@pytest.mark.parametrize(("build", "message"), [
    (lambda: Translation((NAN, 0.0, 0.0)), r"^velocity: .*; allowed: three finite numbers"),
    (lambda: Translation((1.0, 2.0)), r"^velocity: \(1\.0, 2\.0\); allowed: three finite"),
    (lambda: Translation("abc"), r"^velocity: 'abc'"),
    (lambda: Translation((INF, 0.0, 0.0)), r"^velocity: "),
    (lambda: Rotation((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0),
     r"^axis: \(0\.0, 0\.0, 0\.0\); allowed: a non-zero vector"),
    (lambda: Rotation((0.0, 0.0, 0.0), (NAN, 0.0, 1.0), 1.0), r"^axis: "),
    (lambda: Rotation((NAN, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0), r"^center: "),
    (lambda: Rotation((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), NAN),
     r"^angular_velocity: nan; allowed: a finite number, rad/s"),
    (lambda: Rotation((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "fast"), r"^angular_velocity: 'fast'"),
    (lambda: Rotation((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), True), r"^angular_velocity: True"),
    (lambda: ScriptedPath((0.0, 0.0, 0.0)), r"^displacement: .*allowed: a function of the time"),
    (lambda: ScriptedPath(lambda t: (t, 0.0, 0.0), step=0.0), r"^step: 0\.0; allowed: a finite"),
    (lambda: ScriptedPath(lambda t: (t, 0.0, 0.0), step=NAN), r"^step: "),
    (lambda: ScriptedPath(lambda: (0.0, 0.0, 0.0)),
     r"^displacement: calling it with t = 0\.0 s failed \(TypeError"),
    (lambda: ScriptedPath(lambda t: (1e-3, 0.0, 0.0)),
     r"^displacement\(0\.0\): \[0\.001, 0\.0, 0\.0\]; allowed: \(0, 0, 0\) m"),
    (lambda: ScriptedPath(lambda t: (t, 0.0)), r"^displacement\(0\.0\)"),
    (lambda: PlaneObstacle((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
     r"^normal: \(0\.0, 0\.0, 0\.0\); allowed: a non-zero vector"),
    (lambda: PlaneObstacle((NAN, 0.0, 0.0), (0.0, 0.0, 1.0)), r"^point: "),
    (lambda: SphereObstacle((0.0, 0.0, 0.0), -1.0), r"^radius: -1\.0; allowed: a finite value > 0"),
    (lambda: SphereObstacle((0.0, 0.0, 0.0), 0.0), r"^radius: 0\.0"),
    (lambda: SphereObstacle((0.0, 0.0, 0.0), INF), r"^radius: inf"),
    (lambda: SphereObstacle((0.0, INF, 0.0), 1.0), r"^center: "),
    (lambda: BoxObstacle((1.0, 0.0, 0.0), (0.0, 1.0, 1.0)),
     r"^upper: \(0\.0, 1\.0, 1\.0\) is not above lower \(1\.0, 0\.0, 0\.0\) in x; allowed: "
     r"upper > lower in every component"),
    (lambda: BoxObstacle((0.0, 0.0, 1.0), (1.0, 2.0, 1.0)), r"^upper: .* in z"),
    (lambda: BoxObstacle((0.0, 0.0, NAN), (1.0, 1.0, 1.0)), r"^lower: "),
], ids=["translation nan", "translation 2", "translation string", "translation inf",
        "rotation zero axis", "rotation nan axis", "rotation nan centre", "rotation nan rate",
        "rotation string rate", "rotation bool rate", "path not callable", "path zero step",
        "path nan step", "path no time argument", "path not at rest at 0", "path 2 values",
        "plane zero normal", "plane nan point", "sphere negative radius", "sphere zero radius",
        "sphere inf radius", "sphere inf centre", "box lower > upper", "flat box",
        "box nan corner"])
def test_motions_and_obstacles_are_checked_on_construction(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_good_motions_and_obstacles_keep_their_values():
    rotation = Rotation(np.array([0.0, 1.0, 0.0]), [0, 0, 2], 3)
    assert rotation.center == (0.0, 1.0, 0.0) and rotation.axis == (0.0, 0.0, 2.0)
    assert rotation.angular_velocity == 3.0
    assert Translation([0.0, 0.0, 0.01]).velocity == (0.0, 0.0, 0.01)
    assert BoxObstacle((0, 0, 0), (1, 1, 1)).upper == (1.0, 1.0, 1.0)
    assert ScriptedPath(lambda t: (t, 0.0, 0.0)).step == 1e-6


@pytest.mark.parametrize("seed", [-1, "x", 1.5, True, None])
def test_seeds_are_integers_at_least_zero(seed):
    state = sample.disk(0.005, 1e-3)
    with pytest.raises(ValueError, match=rf"^seed: {seed!r}; allowed: an integer >= 0".replace(
            ".", r"\.")):
        Simulation(state, seed=seed)
    for make in (lambda: sample.sphere(0.005, 1e-3, seed=seed),
                 lambda: sample.disk(0.005, 1e-3, seed=seed, jitter=0.1),
                 lambda: sample.square(0.01, 1e-3, seed=seed),
                 lambda: sample.hemisphere(0.005, 1e-3, seed=seed),
                 lambda: sample.catenoid(0.005, 0.004, 1e-3, seed=seed),
                 lambda: sample.ellipsoid((0.005, 0.004, 0.003), 1e-3, seed=seed)):
        with pytest.raises(ValueError, match=r"^seed: "):
            make()


def test_numpy_integer_seeds_are_taken():
    state = sample.disk(0.005, 1e-3, seed=np.int64(3), jitter=0.1)
    Simulation(state, seed=np.uint32(7))


def test_a_failed_step_keeps_the_gas_as_it_was():
    # a NaN force on one particle from the second step on: the step fails in the integrate
    # stage, after the gas stage computed a new pressure and volume; the gas must be the one
    # of the last good step
    bubble = with_concentration(sample.sphere(0.005, 1e-3), 4.1e-6)

    def force(time, state):
        out = np.zeros((state.count, 3))
        if time > 0.0:
            out[0, 2] = math.nan
        return out

    sim = Simulation(bubble, boundaries=Boundaries(forces=(force,)), enclosed="all")
    sim.step(1e-5)
    (gas,) = sim.gas
    before = (gas.pressure_excess, gas.volume, gas.constant)
    gas_time = sim.timings["gas_pressure"]
    with pytest.raises(SimulationError, match="velocity of particle 0"):
        sim.step(1e-5)
    assert sim.timings["gas_pressure"] > gas_time  # the gas stage ran in the failed step
    (after,) = sim.gas
    assert (after.pressure_excess, after.volume, after.constant) == before
    assert sim.steps == 1
