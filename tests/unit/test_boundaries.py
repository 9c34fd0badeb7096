"""Wire motions (analytic kinematics), analytic obstacles (distance, contact rule) and both in a
running Simulation."""

import math

import numpy as np
import pytest

from lamella import ParticleFlag, PolygonRim, sample
from lamella.boundary import (
    BoxObstacle,
    Fixed,
    PlaneObstacle,
    Rotation,
    ScriptedPath,
    SphereObstacle,
    Translation,
)
from lamella.params import FilmParameters
from lamella.solver import Boundaries, Simulation

REST = np.random.default_rng(7).uniform(-0.01, 0.01, size=(25, 3))


# --- motions ------------------------------------------------------------------------------------


def test_fixed():
    x, v = Fixed().at(REST, 3.7)
    assert np.array_equal(x, REST) and x is not REST
    assert np.array_equal(v, np.zeros_like(REST))


@pytest.mark.parametrize("time", [0.0, 1e-3, 2.5])
def test_translation(time):
    velocity = np.array([0.01, -0.02, 0.3])
    x, v = Translation(tuple(velocity)).at(REST, time)
    assert np.allclose(x, REST + time * velocity, rtol=1e-15, atol=1e-18)
    assert np.array_equal(v, np.tile(velocity, (REST.shape[0], 1)))
    v[0] = 99.0  # a writable copy, not a view of shared memory
    assert Translation(tuple(velocity)).at(REST, time)[1][0, 0] == velocity[0]


def _rodrigues(axis, angle):
    """Rotation matrix about the unit ``axis`` by ``angle`` (right-handed)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (1.0, 2.0, -0.5)])
@pytest.mark.parametrize("time", [0.0, 0.013, 1.7])
def test_rotation(axis, time):
    centre = np.array([0.002, -0.001, 0.004])
    omega = 3.0
    x, v = Rotation(tuple(centre), axis, omega).at(REST, time)
    unit = np.asarray(axis) / np.linalg.norm(axis)
    expected = centre + (REST - centre) @ _rodrigues(unit, omega * time).T
    assert np.allclose(x, expected, rtol=0.0, atol=1e-15)
    assert np.allclose(v, np.cross(omega * unit, x - centre), rtol=0.0, atol=1e-15)
    # distances to the axis and positions along it are kept
    def along(p):
        return (p - centre) @ unit

    def off_axis(p):
        return np.linalg.norm(p - centre - np.outer(along(p), unit), axis=1)

    assert np.allclose(along(x), along(REST), rtol=0.0, atol=1e-15)
    assert np.allclose(off_axis(x), off_axis(REST), rtol=0.0, atol=1e-15)
    assert np.allclose(v @ unit, 0.0, atol=1e-15)  # no velocity along the axis


def test_rotation_velocity_is_the_time_derivative():
    motion = Rotation((0.0, 0.0, 0.0), (0.3, -0.2, 1.0), 5.0)
    t, h = 0.21, 1e-6
    x_plus, _ = motion.at(REST, t + h)
    x_minus, _ = motion.at(REST, t - h)
    _, v = motion.at(REST, t)
    assert np.allclose((x_plus - x_minus) / (2 * h), v, rtol=1e-6, atol=1e-12)


AMPLITUDE, OMEGA = 2e-3, 40.0


def _wave(t):
    return (AMPLITUDE * math.sin(OMEGA * t), 0.0, 0.0)


@pytest.mark.parametrize("time", [0.0, 3e-7, 0.01, 0.123])
def test_scripted_path(time):
    x, v = ScriptedPath(_wave).at(REST, time)
    assert np.allclose(x, REST + np.array(_wave(time)), rtol=0.0, atol=1e-18)
    speed = AMPLITUDE * OMEGA * math.cos(OMEGA * time)
    assert np.allclose(v[:, 0], speed, rtol=1e-6, atol=0.0)
    assert np.all(v[:, 1:] == 0.0)
    assert v.shape == REST.shape


@pytest.mark.parametrize("displacement", [
    lambda t: (t, 0.0), lambda t: np.zeros((1, 3)), lambda t: (0.0, 0.0, 0.0, 0.0),
    lambda t: (math.nan, 0.0, 0.0), lambda t: 0.0,
], ids=["2", "1x3", "4", "nan", "scalar"])
def test_scripted_path_bad_displacement(displacement):
    with pytest.raises(ValueError, match=r"^displacement"):
        ScriptedPath(displacement).at(REST, 0.01)


# --- obstacles ----------------------------------------------------------------------------------


def test_plane_distance():
    plane = PlaneObstacle(point=(0.0, 0.0, 0.001), normal=(0.0, 0.0, 2.0))
    points = np.array([[0.3, -0.2, 0.004], [0.0, 0.0, 0.001], [1.0, 1.0, -0.002]])
    d, n = plane.distance(points)
    assert np.allclose(d, [0.003, 0.0, -0.003], rtol=0.0, atol=1e-15)
    assert np.allclose(n, [[0.0, 0.0, 1.0]] * 3)
    tilted = PlaneObstacle((0.0, 0.0, 0.0), (1.0, 1.0, 0.0))
    d, n = tilted.distance(np.array([[1.0, 1.0, 5.0], [-1.0, 0.0, 0.0]]))
    assert np.allclose(d, [math.sqrt(2.0), -1.0 / math.sqrt(2.0)])
    assert np.allclose(n, [[1.0 / math.sqrt(2.0), 1.0 / math.sqrt(2.0), 0.0]] * 2)


def test_sphere_distance():
    centre, radius = np.array([0.01, 0.0, -0.02]), 0.005
    sphere = SphereObstacle(tuple(centre), radius)
    directions = np.array([[1.0, 0, 0], [0, -1.0, 0], [1.0, 1.0, 1.0]])
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    lengths = np.array([0.008, 0.005, 0.001])  # outside, on, inside
    d, n = sphere.distance(centre + lengths[:, None] * directions)
    assert np.allclose(d, lengths - radius, rtol=0.0, atol=1e-15)
    assert np.allclose(n, directions, rtol=0.0, atol=1e-12)


def test_box_distance():
    box = BoxObstacle(lower=(-1.0, -2.0, -3.0), upper=(1.0, 2.0, 3.0))
    points = np.array([
        [0.8, 0.0, 0.0],  # inside, nearest the +x face
        [0.0, -1.5, 0.1],  # inside, nearest the -y face
        [0.0, 0.0, 3.0],  # on the +z face
        [3.0, 0.5, 0.0],  # outside the +x face
        [2.0, 4.0, 0.0],  # outside the (+x, +y) edge
        [-2.0, -3.0, -5.0],  # outside the (-x, -y, -z) corner
    ])
    d, n = box.distance(points)
    # excess over the corner (-1, -2, -3) of the last point: (1, 1, 2)
    assert np.allclose(d, [-0.2, -0.5, 0.0, 2.0, math.sqrt(5.0), math.sqrt(6.0)])
    s5, s6 = 1 / math.sqrt(5.0), 1 / math.sqrt(6.0)
    assert np.allclose(n, [[1, 0, 0], [0, -1, 0], [0, 0, 1], [1, 0, 0], [s5, 2 * s5, 0],
                           [-s6, -s6, -2 * s6]])
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)


def _contact_case(obstacle, points, velocities, dt, margin):
    d, n = obstacle.distance(points)
    v = velocities.copy()
    count = obstacle.project(points, v, dt, margin)
    return d, n, v, count


OBSTACLES = [
    PlaneObstacle((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    SphereObstacle((0.0, 0.0, -0.01), 0.01),
    BoxObstacle((-0.02, -0.02, -0.02), (0.02, 0.02, 0.0)),
]


@pytest.mark.parametrize("obstacle", OBSTACLES, ids=["plane", "sphere", "box"])
def test_contact_rule(obstacle):
    dt, margin = 1e-4, 2e-4
    # points above the obstacle's top at z = 0, near the axis: the outward normal is ~ +z
    heights = np.array([1e-4, 1e-4, -5e-5, -5e-5, 1e-3, 1e-3, 0.0])
    points = np.column_stack([np.full(7, 1e-5), np.zeros(7), heights])
    tangential = np.array([0.3, -0.1, 0.0])
    velocities = np.array([
        [0.3, -0.1, -0.5],  # in the margin, moving in: the inward part goes
        [0.3, -0.1, 0.5],  # in the margin, moving out: kept
        [0.3, -0.1, 0.0],  # inside at rest: pushed out to the margin within the step
        [0.3, -0.1, 10.0],  # inside, already leaving faster than that: kept
        [0.3, -0.1, -0.5],  # far: untouched
        [0.0, 0.0, 0.0],  # far, at rest
        [0.0, 0.0, -1.0],  # on the surface, moving in: stopped
    ])
    d, n, v, count = _contact_case(obstacle, points, velocities, dt, margin)
    assert count == int(np.sum(d < margin)) == 5
    vn_before = np.einsum("ij,ij->i", velocities, n)
    vn = np.einsum("ij,ij->i", v, n)
    tang_before = velocities - vn_before[:, None] * n
    tang = v - vn[:, None] * n
    assert np.allclose(tang, tang_before, rtol=0.0, atol=1e-14)  # free slip everywhere
    assert vn[0] == pytest.approx(0.0, abs=1e-14)
    assert np.array_equal(v[1], velocities[1])
    assert vn[2] == pytest.approx((margin - d[2]) / dt, rel=1e-12)
    assert np.array_equal(v[3], velocities[3])
    assert np.array_equal(v[4:6], velocities[4:6])
    assert vn[6] == pytest.approx(0.0, abs=1e-14)
    assert np.allclose(tang[2], tangential - (tangential @ n[2]) * n[2], atol=1e-14)


def test_contact_without_near_points_changes_nothing():
    plane = OBSTACLES[0]
    points = np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 2.0]])
    v = -np.ones((2, 3))
    assert plane.project(points, v, 1e-4, 1e-3) == 0
    assert np.all(v == -1.0)


# --- in a simulation ----------------------------------------------------------------------------


def _square():
    return sample.square(0.01, 5e-4)


def test_translating_wire_carries_the_rim_exactly():
    state = _square()
    rim = state.has_flag(ParticleFlag.RIM)
    assert rim.sum() > 0 and (~rim).sum() > 0
    velocity = np.array([0.0, 0.0, 0.01])
    sim = Simulation(state, boundaries=Boundaries(motion=Translation(tuple(velocity))))
    for _ in range(8):
        sim.step()
    assert sim.time > 0.0
    expected = state.positions[rim] + sim.time * velocity
    assert np.array_equal(sim.state.positions[rim], expected)
    assert np.array_equal(sim.state.velocities[rim], np.tile(velocity, (rim.sum(), 1)))
    # the wire frame moves with its particles
    (moved,) = sim.state.rims
    assert isinstance(moved, PolygonRim)
    assert np.allclose(moved.vertices, state.rims[0].vertices + sim.time * velocity,
                       rtol=0.0, atol=1e-18)
    # and drags the film: the free particles have started to move up
    assert sim.state.velocities[~rim, 2].mean() > 0.0


def test_rotating_wire_carries_the_rim_exactly():
    state = _square()
    rim = state.has_flag(ParticleFlag.RIM)
    centre, axis, omega = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 2.0
    sim = Simulation(state, boundaries=Boundaries(motion=Rotation(centre, axis, omega)))
    for _ in range(8):
        sim.step()
    angle = omega * sim.time
    rest = state.positions[rim]
    expected = rest @ _rodrigues(np.array(axis), angle).T
    x = sim.state.positions[rim]
    assert np.allclose(x, expected, rtol=0.0, atol=1e-17)
    assert np.allclose(sim.state.velocities[rim], np.cross([0.0, 0.0, omega], x),
                       rtol=0.0, atol=1e-17)
    assert np.allclose(np.linalg.norm(x, axis=1), np.linalg.norm(rest, axis=1),
                       rtol=1e-14, atol=0.0)
    (moved,) = sim.state.rims
    assert np.allclose(moved.vertices, state.rims[0].vertices @ _rodrigues(np.array(axis),
                                                                            angle).T,
                       rtol=0.0, atol=1e-17)


def test_falling_bubble_does_not_enter_a_sphere_obstacle():
    # A small bubble (gas inside) that falls under gravity, launched downwards at 0.5 m/s to keep
    # the run short, onto a ball whose top is one margin below it.
    bubble = sample.sphere(0.01, 2e-3)
    bubble.velocities[:] = (0.0, 0.0, -0.5)
    margin = 0.5 * bubble.spacing  # the default contact margin
    ball = SphereObstacle((0.0, 0.0, -0.01 - margin - 0.005), 0.005)
    params = FilmParameters(gravity=(0.0, 0.0, -9.81))
    sim = Simulation(bubble, params, Boundaries(obstacles=(ball,)), enclosed="all")
    # free fall carries the bottom 0.5 m/s * 5 ms + g (5 ms)^2 / 2 = 2.6 mm down: 1.6 mm (1.6
    # margins) into the ball without the contact rule
    sim.advance(5e-3)
    distance, _ = ball.distance(sim.state.positions)
    assert distance.min() > -margin
    assert sim.diagnostics()["events"]["contacts"] > 0
    assert sim.state.positions[:, 2].mean() < -1e-3  # it did fall


# --- open polylines and several wires ---------------------------------------------------------


def test_open_polyline_compensates_only_along_its_edges():
    from lamella import PointSurface, PolygonRim
    from lamella.state import FilmState

    state = sample.square(0.01, 2.5e-4, 5e-7)
    half = 0.005
    bottom = PolygonRim(np.array([[-half, -half, 0.0], [half, -half, 0.0]]), closed=False)
    held = FilmState(**{**{k: getattr(state, k) for k in (
        "positions", "velocities", "normals", "tangent1", "volumes", "thickness",
        "surfactant_amount", "flags")}, "rims": (bottom,), "spacing": state.spacing})
    surface = PointSurface(held)
    h = surface.thickness() / 5e-7 - 1
    x, y = state.positions[:, 0], state.positions[:, 1]
    middle = np.abs(x) < half - surface.support_radius
    bottom_row = middle & np.isclose(y, -half)
    top_row = middle & np.isclose(y, half)
    assert np.abs(h[bottom_row]).max() < 0.01  # compensated along the polyline
    assert np.all(h[top_row] < -0.2)  # no wire there: the raw rim deficit stays
    with pytest.raises(ValueError, match="vertices"):
        PolygonRim(np.zeros((1, 3)), closed=False)


def test_two_wires_move_each_their_own_way():
    from lamella.solver import Wire

    state = sample.catenoid(0.01, 0.008, 5e-4, 5e-7)
    rim = state.has_flag(ParticleFlag.RIM)
    z = state.positions[:, 2]
    lower = np.flatnonzero(rim & (z < 0))
    upper = np.flatnonzero(rim & (z > 0))
    # rims are ordered as the sampler made them: find which ring is which by its centre
    lower_rim = int(np.argmin([r.center[2] for r in state.rims]))
    upper_rim = 1 - lower_rim
    speed = 0.02  # m/s
    wires = (Wire(lower, Translation((0.0, 0.0, -speed)), (lower_rim,)),
             Wire(upper, Translation((0.0, 0.0, speed)), (upper_rim,)))
    sim = Simulation(state, boundaries=Boundaries(wires=wires))
    for _ in range(5):
        sim.step()
    t = sim.time
    assert np.allclose(sim.state.positions[lower, 2], state.positions[lower, 2] - speed * t,
                       rtol=0, atol=1e-15)
    assert np.allclose(sim.state.positions[upper, 2], state.positions[upper, 2] + speed * t,
                       rtol=0, atol=1e-15)
    assert np.allclose(sim.state.velocities[upper], [0.0, 0.0, speed])
    moved = {k: r.center[2] for k, r in enumerate(sim.state.rims)}
    assert moved[upper_rim] == pytest.approx(state.rims[upper_rim].center[2] + speed * t)
    assert moved[lower_rim] == pytest.approx(state.rims[lower_rim].center[2] - speed * t)
    with pytest.raises(ValueError, match=r"wires\[0\]\.particles"):
        Simulation(state, boundaries=Boundaries(wires=(Wire(np.array([0, 1, 2]) + 10_000_000),)))
    free = np.flatnonzero(~rim)[:3]
    with pytest.raises(ValueError, match=r"wires\[0\]\.particles"):
        Simulation(state, boundaries=Boundaries(wires=(Wire(free),)))
