"""A single Rayleigh-Taylor mode on the vertical square film (issue #12, item 7): the thickness
step (1 um over 500 nm) displaced by a cos(k (x + L/2)), k = n pi / L, and the amplitude of the
displaced interface over time, against the inviscid growth rate sqrt(A g k), A = 1/3
(docs/design/dynamics.md, Rayleigh-Taylor). Prints and writes (``--out``, JSON) the record.

    python benchmarks/rt_single_mode.py --mode 4 --amplitude 1e-3 --duration 0.08 \\
        --background-pressure 1e-6
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from lamella import Simulation
from lamella.scene import load_scene
from lamella.scene.builders import build_model, build_state

SIDE, GRAVITY, ATWOOD = 0.02, 9.81, 1.0 / 3.0  # m, m/s^2, -


def interface_amplitude(sim: Simulation, thin_volume: float, k: float) -> float:
    """The interface's displacement projected on cos(k (x + L/2)), m: thick particles below
    z = 0 count down, thin ones above count up, within 6 mm of the step."""
    x, z = sim.state.positions[:, 0], sim.state.positions[:, 2]
    thick = sim.state.volumes > 1.5 * thin_volume
    band = np.abs(z) < 0.006
    mode = np.cos(k * (x + SIDE / 2))
    moved = (thick & band & (z < 0)).astype(float) - (~thick & band & (z > 0))
    row = np.sum(band & (np.abs(z) < 1e-3))
    return float(np.sum(moved * mode) / row * 2e-3)


def velocity_mode(sim: Simulation, k: float) -> float:
    """The vertical velocity projected on cos(k (x + L/2)) exp(-k |z|), m/s (area-weighted
    mean): the linear mode grows as exp(s t) in every field, so its log-slope is s."""
    x, z = sim.state.positions[:, 0], sim.state.positions[:, 2]
    weight = np.cos(k * (x + SIDE / 2)) * np.exp(-k * np.abs(z)) * sim.workspace.areas
    return float(np.sum(weight * sim.state.velocities[:, 2]) / np.sum(np.abs(weight)))


def run(mode: int, amplitude: float, duration: float, background_pressure: float) -> dict:
    scene = load_scene("rayleigh_taylor_square", {"geometry.jitter": 0.0,
                                                  "solver.background_pressure":
                                                  background_pressure})
    state = build_state(scene)
    x, z = state.positions[:, 0], state.positions[:, 2]
    k = mode * math.pi / SIDE
    thin = state.volumes.min()
    upper = z > amplitude * np.cos(k * (x + SIDE / 2))
    state.volumes = np.where(upper, 2.0 * thin, thin)
    state.thickness = np.where(upper, 1e-6, 5e-7)
    sim = Simulation.from_model(build_model(scene, state), state)
    times, amplitudes, modes = [], [], []
    start = time.perf_counter()
    while sim.time < duration:
        sim.step()
        if sim.steps % 20 == 0:
            times.append(sim.time)
            amplitudes.append(interface_amplitude(sim, thin, k))
            modes.append(velocity_mode(sim, k))
    t, a = np.array(times), np.abs(np.array(amplitudes))
    late = t > duration / 3
    rate = float(np.polyfit(t[late], np.log(np.maximum(a[late], 1e-12)), 1)[0])
    w = np.abs(np.array(modes))
    velocity_rate = float(np.polyfit(t[late], np.log(np.maximum(w[late], 1e-30)), 1)[0])
    return {"mode": mode, "wavelength_m": 2 * SIDE / mode, "amplitude_m": amplitude,
            "background_pressure": background_pressure, "duration_s": duration,
            "steps": sim.steps, "wall_s": time.perf_counter() - start,
            "amplitude_start_m": float(a[0]), "amplitude_end_m": float(a[-1]),
            "growth_rate": rate, "velocity_growth_rate": velocity_rate,
            "velocity_mode_m_s": [float(v) for v in np.array(modes)[::5]],
            "inviscid_rate": math.sqrt(ATWOOD * GRAVITY * k)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", type=int, default=4)
    parser.add_argument("--amplitude", type=float, default=1e-3, help="m")
    parser.add_argument("--duration", type=float, default=0.08, help="s")
    parser.add_argument("--background-pressure", type=float, default=0.01, help="N/m")
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    record = run(args.mode, args.amplitude, args.duration, args.background_pressure)
    print(json.dumps(record))
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(record, handle, indent=1)


if __name__ == "__main__":
    main()
