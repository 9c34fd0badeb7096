"""Initial thickness patterns and motion (``lamella.initial``, the [film] keys that use it) and
turning gravity: each property the design note states, measured."""

import math

import numpy as np
import pytest

from lamella import initial, sample
from lamella.droplets import DropletState
from lamella.params import FilmParameters
from lamella.scene import SceneError, load_scene
from lamella.scene.builders import build_simulation, build_state, prepare_simulation
from lamella.stages.topology import move_droplets
from lamella.state import ParticleFlag
from lamella.surface import PointSurface
from lamella.terms.external import External


def test_noise_field_has_unit_variance_its_covariance_and_its_exact_gradient():
    rng = np.random.default_rng(0)
    ell = 1e-3
    x = rng.uniform(-0.05, 0.05, (40000, 3))  # 100 l across: spatial means are ensemble means
    f, grad = initial.noise_field(x, ell, seed=7)
    direction = rng.standard_normal((len(x), 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    g, _ = initial.noise_field(x + ell * direction, ell, seed=7)
    print(f"mean {f.mean():+.3f} (0), variance {f.var():.3f} (1), covariance at l "
          f"{np.mean(f * g):.3f} (exp(-1/2) = {math.exp(-0.5):.3f})")
    assert abs(f.mean()) < 0.05
    assert abs(f.var() - 1.0) < 0.1
    assert abs(np.mean(f * g) - math.exp(-0.5)) < 0.06
    step = 1e-9
    for axis in range(3):
        shifted = x[:100].copy()
        shifted[:, axis] += step
        f1, _ = initial.noise_field(shifted, ell, seed=7)
        np.testing.assert_allclose((f1 - f[:100]) / step, grad[:100, axis], rtol=0,
                                   atol=1e-5 / ell)
    # a function of the position: other points, the same seed, the same values
    again, _ = initial.noise_field(x[::7], ell, seed=7)
    np.testing.assert_array_equal(again, f[::7])
    other, _ = initial.noise_field(x[:100], ell, seed=8)
    assert not np.allclose(other, f[:100])


def test_thickness_factor_has_weighted_mean_one_and_the_relative_rms_asked_for():
    rng = np.random.default_rng(1)
    field = rng.standard_normal(20000)
    areas = rng.uniform(0.5, 1.5, field.size)
    for amplitude in (0.05, 0.3, 1.0):
        factor = initial.thickness_factor(field, areas, amplitude)
        mean = float(areas @ factor) / areas.sum()
        rms = initial.weighted_rms(factor - 1.0, areas)
        print(f"amplitude {amplitude}: weighted mean {mean:.15f}, relative rms {rms:.4f}")
        assert abs(mean - 1.0) < 1e-12
        assert factor.min() > 0.0
        assert abs(rms / amplitude - 1.0) < 0.1


def test_a_vortex_on_a_flat_film_turns_about_the_normal_at_the_lamb_oseen_speed():
    film = sample.disk(0.01, 2.5e-4, 5e-7)
    x, n = film.positions, film.normals  # the disk lies in z = 0 with n = +z
    radius, circulation = 2e-3, 1e-4
    v = initial.surface_curl(n, initial.vortex_stream_gradient(x, (0, 0, 0), radius, circulation))
    r = np.hypot(x[:, 0], x[:, 1])
    azimuth = np.stack([-x[:, 1], x[:, 0], np.zeros(len(x))], axis=1)
    azimuth /= np.maximum(r, 1e-30)[:, None]
    expected = circulation / (2 * math.pi * np.maximum(r, 1e-30)) * -np.expm1(-(r / radius) ** 2)
    away = r > 1e-6
    np.testing.assert_allclose(np.einsum("ij,ij->i", v, azimuth)[away], expected[away],
                               rtol=1e-12, atol=1e-15)
    assert np.abs(v[:, 2]).max() == 0.0
    assert np.abs(np.einsum("ij,ij->i", v, x)).max() < 1e-18  # no radial part
    # the circulation round a circle well outside the core, from the particles' speeds
    ring = (r > 7.5e-3) & (r < 8.5e-3)
    measured = float(np.mean(np.einsum("ij,ij->i", v, azimuth)[ring] * 2 * math.pi * r[ring]))
    print(f"circulation at 4 core radii: {measured:.6e} (Gamma = {circulation:.6e})")
    assert abs(measured / circulation - 1.0) < 1e-6


def test_the_sampled_fields_are_tangent_and_divergence_free():
    film = sample.sphere(0.01, 0.01 / 15, 5e-7, jitter=0.1, seed=1)
    surface = PointSurface(film)
    n = film.normals
    _, stream = initial.noise_field(film.positions, 4e-3, seed=5)
    curl = initial.surface_curl(n, stream)
    gradient = stream - n * np.einsum("ij,ij->i", stream, n)[:, None]  # a compressible twin
    ratio = math.sqrt(np.mean(surface.divergence(curl) ** 2) /
                      np.mean(surface.divergence(gradient) ** 2))
    vortex = initial.surface_curl(n, initial.vortex_stream_gradient(
        film.positions, (0, 0, 0.01), 3e-3, 1e-4))
    vortex_div = math.sqrt(np.mean(surface.divergence(vortex) ** 2))
    scale = np.abs(vortex).max() / 3e-3
    print(f"rms divergence: curl noise / gradient noise {ratio:.4f}; vortex / (v_max / r_c) "
          f"{vortex_div / scale:.5f}")
    assert ratio < 0.02
    assert vortex_div / scale < 0.005
    assert np.abs(np.einsum("ij,ij->i", curl, n)).max() < 1e-14 * np.abs(curl).max()


def _scene(**overrides):
    base = {"geometry.jitter": 0.0}
    base.update(overrides)
    return load_scene("rayleigh_taylor_circular", base)


def test_scene_thickness_noise_keeps_liquid_surfactant_and_the_upper_film():
    plain = build_state(_scene())
    noisy = build_state(_scene(**{"film.thickness_noise": {
        "amplitude": 0.2, "correlation_length": 2e-3, "seed": 4}}))
    ratio = noisy.thickness / plain.thickness
    upper = plain.positions[:, 2] > 0
    rel = float(noisy.volumes.sum() / plain.volumes.sum() - 1.0)
    layers = noisy.thickness[upper].mean() / noisy.thickness[~upper].mean()
    print(f"liquid {rel:+.2e}; thickness ratio {ratio.min():.3f}-{ratio.max():.3f}, rms "
          f"{np.std(ratio):.3f}; upper / lower mean {layers:.3f}")
    assert abs(rel) < 1e-13
    assert 0.1 < np.std(ratio) < 0.3
    np.testing.assert_array_equal(noisy.surfactant_amount, plain.surfactant_amount)
    np.testing.assert_allclose(noisy.volumes / plain.volumes, ratio, rtol=1e-12)
    assert 1.6 < layers < 2.4


def test_scene_vortices_and_velocity_noise_move_only_the_free_film():
    scene = _scene(**{"film.vortices": [{"center": [0.0, 0.0, 0.0], "radius": 2e-3,
                                         "circulation": 1e-4}],
                      "film.random_vortices": {"count": 5, "radius": 1e-3,
                                               "circulation": 2e-5, "seed": 2},
                      "film.velocity_noise": {"speed": 3e-3, "correlation_length": 2e-3}})
    film = build_state(scene)
    wire = film.has_flag(ParticleFlag.RIM)
    speed = np.linalg.norm(film.velocities, axis=1)
    assert wire.any() and np.all(speed[wire] == 0.0)
    assert np.abs(np.einsum("ij,ij->i", film.velocities, film.normals)).max() < 1e-15
    vortex_only = build_state(_scene(**{"film.vortices": [
        {"center": [0.0, 0.0, 0.0], "radius": 2e-3, "circulation": 1e-4}]}))
    # the disk stands in the x-z plane with its normal along -y: about -y, anticlockwise
    x, v = vortex_only.positions, vortex_only.velocities
    spin = np.cross(x, v) @ vortex_only.normals[0]
    assert np.all(spin[~wire] >= 0.0) and spin.sum() > 0.0
    # sums of fields: the noise's share has the speed asked for
    without = build_state(_scene(**{"film.vortices": scene.film.vortices,
                                    "film.random_vortices": scene.film.random_vortices}))
    areas = PointSurface(film).areas
    noise_rms = initial.weighted_rms((film.velocities - without.velocities)[~wire], areas[~wire])
    print(f"velocity noise rms {noise_rms:.4e} m/s (asked 3e-3)")
    assert abs(noise_rms / 3e-3 - 1.0) < 0.02  # the sampled areas against the weights used


def test_relaxed_scenes_start_their_motion_after_the_relaxation():
    scene = load_scene("validation_bubble_at_rest", {
        "solver.relax_time": 2e-4, "film.velocity_noise": {"speed": 1e-3,
                                                           "correlation_length": 4e-3}})
    sim = build_simulation(scene)
    speed = np.linalg.norm(sim.state.velocities, axis=1)
    print(f"after relaxing: rms speed {math.sqrt(np.mean(speed**2)):.3e} m/s, time {sim.time}")
    assert sim.time == 0.0
    assert 0.5e-3 < math.sqrt(np.mean(speed**2)) < 2e-3


@pytest.mark.parametrize("overrides, message", [
    ({"film.thickness_noise": {"amplitude": 0.2, "correlation_length": 5e-4}},
     "film.thickness_noise.correlation_length: 0.0005 m is not resolved"),
    ({"film.vortices": [{"center": [0.0, 0.0, 0.0], "radius": 1e-4, "circulation": 1.0}]},
     "film.vortices.0.radius: 0.0001 m is not resolved"),
    ({"film.velocity_noise": {"speed": 1e-3, "correlation_length": 1e-4}},
     "film.velocity_noise.correlation_length"),
    ({"film.thickness_noise": {"amplitude": 1.0, "correlation_length": 2e-3},
      "topology.critical_thickness": 3e-7}, "particles thinner than topology.critical_thickness"),
])
def test_unresolved_or_rupturing_patterns_are_refused(overrides, message):
    with pytest.raises(SceneError, match=message.replace(".", r"\.")):
        prepare_simulation(_scene(**overrides))


def test_bad_pattern_values_are_refused():
    for key, value in (("film.thickness_noise", {"amplitude": 1.5, "correlation_length": 1e-3}),
                       ("film.thickness_noise", {"amplitude": 0.1}),
                       ("film.random_vortices", {"count": 0, "radius": 1e-3,
                                                 "circulation": 1e-5}),
                       ("film.velocity_noise", {"speed": -1.0, "correlation_length": 1e-3})):
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            load_scene("rayleigh_taylor_circular", {key: value})


def test_gravity_turns_at_its_rate_for_film_and_droplets():
    p = FilmParameters(gravity=(0.0, -9.81, 0.0), gravity_rotation_rate=math.pi,
                       gravity_rotation_axis=(0.0, 0.0, 2.0))
    np.testing.assert_allclose(p.gravity_at(0.0), (0.0, -9.81, 0.0))
    np.testing.assert_allclose(p.gravity_at(0.5), (9.81, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(p.gravity_at(1.0), (0.0, 9.81, 0.0), atol=1e-12)
    assert np.linalg.norm(p.gravity_at(0.37)) == pytest.approx(9.81, rel=1e-15)
    with pytest.raises(ValueError, match="gravity_rotation_axis"):
        FilmParameters(gravity_rotation_axis=(0.0, 0.0, 0.0))
    # in a scene: the film's gravity term follows it (a film with no other force at rest)
    scene = load_scene("rayleigh_taylor_circular", {
        "forces.gravity": [0.0, 0.0, -9.81], "forces.gravity_rotation_rate": 100.0,
        "forces.gravity_rotation_axis": [0.0, 1.0, 0.0]})
    sim = build_simulation(scene)
    later = sim.snapshot()
    later.clock.time = 0.01  # 1 rad
    turned = (-9.81 * math.sin(1.0), 0.0, -9.81 * math.cos(1.0))
    np.testing.assert_allclose(External().acceleration(sim.model, sim.sim_state,
                                                       sim.workspace)[0], (0.0, 0.0, -9.81))
    np.testing.assert_allclose(External().acceleration(sim.model, later, sim.workspace)[0],
                               turned)
    drop = DropletState(positions=np.zeros((1, 3)), velocities=np.zeros((1, 3)),
                        volumes=np.array([1e-12]), surfactant_amount=np.zeros(1))
    moved = move_droplets(sim.model, drop, 0.01, 1e-5)
    direction = moved.velocities[0] / np.linalg.norm(moved.velocities[0])
    np.testing.assert_allclose(direction, np.asarray(turned) / 9.81, atol=1e-12)
