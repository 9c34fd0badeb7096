"""#5: flexural waves on a flat soap film held by a square frame, no air:
c = sqrt(2 gamma / (rho h)). The fundamental mode of a square membrane of side L has
omega = c pi sqrt(2) / L."""

import numpy as np
import pytest
from conftest import GAMMA0, PARAMS, TENSION, THICKNESS

from lamella import sample
from lamella.measure import zero_crossings
from lamella.physics.surfactant import with_concentration
from lamella.solver import Simulation
from lamella.state import ParticleFlag

pytestmark = pytest.mark.slow


def test_flexural_wave_speed_on_a_square_film():
    side, spacing, amplitude = 0.01, 2.5e-4, 2e-5  # m
    state = with_concentration(sample.square(side, spacing, THICKNESS), GAMMA0)
    x, y = state.positions[:, 0], state.positions[:, 1]
    shape = np.cos(np.pi * x / side) * np.cos(np.pi * y / side)  # zero on the frame
    free = ~state.has_flag(ParticleFlag.RIM)
    state.positions[free, 2] = amplitude * shape[free]
    sim = Simulation(state, PARAMS)
    times, signal = [], []
    while sim.time < 4e-3:  # about three periods
        times.append(sim.time)
        z = sim.state.positions[:, 2]
        signal.append(float(np.sum(z * shape) / np.sum(shape * shape)))
        sim.step()
    crossings = zero_crossings(times, signal)
    period = 2.0 * float(np.mean(np.diff(crossings)))
    speed = 2.0 * np.pi / period * side / (np.pi * np.sqrt(2.0))
    expected = np.sqrt(2.0 * TENSION / (PARAMS.density * THICKNESS))
    amplitude_kept = max(abs(np.asarray(signal[len(signal) // 2:]))) / amplitude
    print(f"\nsquare film {side} m, N = {state.count}, {sim.steps} steps: period "
          f"{period * 1e3:.4f} ms, wave speed {speed:.4f} m/s, expected sqrt(2 gamma/(rho h)) = "
          f"{expected:.4f} m/s ({speed / expected - 1:+.2%}; band 5%); amplitude kept over the "
          f"last half {amplitude_kept:.1%}")
    assert len(crossings) >= 4
    assert abs(speed / expected - 1) < 0.05
    assert amplitude_kept > 0.8


def test_flexural_preset_run_frame_by_frame_for_five_times_its_length():
    """``validation_flexural_wave`` as ``lamella run`` runs it, frame by frame (0.1 ms frames,
    about 5.5 stable steps each), for 5 x its 40 frames: the mode keeps its amplitude and no
    particle outruns the mode's peak speed omega A. A frame's last step cut short to land on
    the frame's time made the leapfrog unstable: 4 m/s at 16 ms (issue #12)."""
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation

    scene = load_scene("validation_flexural_wave")
    sim = build_simulation(scene)
    side = scene.geometry.side
    x, y = sim.state.positions[:, 0], sim.state.positions[:, 1]
    shape = np.cos(np.pi * x / side) * np.cos(np.pi * y / side)
    amplitude0 = float(np.sum(sim.state.positions[:, 2] * shape) / np.sum(shape * shape))
    tension = float(np.mean(sim.workspace.surface_tension))  # N/m
    thickness = float(np.median(sim.state.thickness))  # m
    omega = np.sqrt(2.0 * tension / (sim.params.density * thickness)) * np.pi * np.sqrt(2.0) / side
    peak, top_speed, frames = 0.0, 0.0, 5 * scene.output.frames
    for _ in range(frames):
        sim.advance(scene.output.frame_time)
        assert sim.state.count == shape.size, f"the film tore at {sim.time * 1e3:.2f} ms"
        z = sim.state.positions[:, 2]
        peak = max(peak, abs(float(np.sum(z * shape) / np.sum(shape * shape))))
        top_speed = max(top_speed, float(np.sqrt((sim.state.velocities**2).sum(axis=1)).max()))
    print(f"\n{frames} frames to {sim.time * 1e3:.1f} ms ({sim.steps} steps): largest mode "
          f"amplitude / initial {peak / amplitude0:.4f} (band 1.05), largest speed / omega A "
          f"{top_speed / (omega * amplitude0):.3f} (band 1.5)")
    assert sim.time == pytest.approx(frames * scene.output.frame_time, rel=1e-12)
    assert peak <= 1.05 * amplitude0
    assert top_speed <= 1.5 * omega * amplitude0
