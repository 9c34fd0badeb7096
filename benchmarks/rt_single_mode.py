"""A single Rayleigh-Taylor mode on the vertical square film (issue #12, item 7): the thickness
step of ``rayleigh_taylor_square`` (1 um over 500 nm) displaced by a cos(k (x + L/2)),
k = n pi / L, against the linear theory of ``lamella.analytic.rayleigh_taylor_film_rate``
(docs/design/dynamics.md, Rayleigh-Taylor). Prints and writes (``--out``, JSON) the record.

The film is not in hydrostatic balance at t = 0 (it settles under gravity and rings), and that
motion projects on the mode too, so a reference run with a flat step (amplitude 0) advances
beside the perturbed one, frame for frame, and the mode's signal is the difference of the two:
the vertical velocity projected on cos(k (x + L/2)) exp(-k |z|). Its log-slope over the last
two thirds of the run is the growth rate.

    python benchmarks/rt_single_mode.py --mode 4 --amplitude 3e-4 --duration 0.06
    python benchmarks/rt_single_mode.py --set solver.background_pressure=0.01 \\
        --set solver.shifting=0   # the regulariser before issue #12 item 7: no growth
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from lamella import Simulation
from lamella.analytic import kernel_smoothed_step, rayleigh_taylor_film_rate
from lamella.scene import load_scene
from lamella.scene.builders import build_model, build_state

PRESET = "rayleigh_taylor_square"
SIDE = 0.02  # m, the preset's frame


def velocity_mode(sim: Simulation, k: float) -> float:
    """The vertical velocity projected on cos(k (x + L/2)) exp(-k |z|), m/s (area-weighted
    mean)."""
    x, z = sim.state.positions[:, 0], sim.state.positions[:, 2]
    weight = np.cos(k * (x + SIDE / 2)) * np.exp(-k * np.abs(z)) * sim.workspace.areas
    return float(np.sum(weight * sim.state.velocities[:, 2]) / np.sum(np.abs(weight)))


def perturbed(overrides: dict, k: float, amplitude: float) -> Simulation:
    """The preset's film with its step at z = amplitude cos(k (x + L/2)) (m)."""
    scene = load_scene(PRESET, overrides)
    state = build_state(scene)
    x, z = state.positions[:, 0], state.positions[:, 2]
    thin_volume, thin, thick = state.volumes.min(), scene.film.thickness, \
        scene.film.upper_thickness
    upper = z > amplitude * np.cos(k * (x + SIDE / 2))
    state.volumes = np.where(upper, thin_volume * thick / thin, thin_volume)
    state.thickness = np.where(upper, thick, thin)
    return Simulation.from_model(build_model(scene, state), state)


def run(mode: int = 4, amplitude: float = 3e-4, duration: float = 0.06,
        sample_time: float = 1e-3, overrides: dict | None = None) -> dict:
    """The measured and predicted growth rates (1/s) of mode ``mode`` (wavelength 2 L / mode)
    displaced by ``amplitude`` (m) over ``duration`` (s), sampled every ``sample_time`` (s);
    ``overrides``: scene keys (``--set``) on top of the preset and a lattice (jitter 0)."""
    overrides = {"geometry.jitter": 0.0, **(overrides or {})}
    k = mode * math.pi / SIDE
    sims = [perturbed(overrides, k, amplitude), perturbed(overrides, k, 0.0)]
    times, signal = [], []
    start = time.perf_counter()
    while sims[0].time < duration - 1e-12:
        for sim in sims:
            sim.advance(sample_time)
        times.append(sims[0].time)
        signal.append(velocity_mode(sims[0], k) - velocity_mode(sims[1], k))
    t, w = np.array(times), np.abs(np.array(signal))
    late = t > duration / 3
    rate = float(np.polyfit(t[late], np.log(np.maximum(w[late], 1e-30)), 1)[0])
    scene = load_scene(PRESET, overrides)
    p = sims[0].params
    gravity = float(np.linalg.norm(p.gravity))
    nu = p.viscosity / p.density
    lower, upper = scene.film.thickness, scene.film.upper_thickness
    sharp = rayleigh_taylor_film_rate(lambda z: np.where(z > 0.0, upper, lower), k, gravity, nu)
    smoothed = rayleigh_taylor_film_rate(
        kernel_smoothed_step(lower, upper, sims[0].support_radius, p.kernel.value), k, gravity, nu)
    atwood = (upper - lower) / (upper + lower)
    return {"preset": PRESET, "overrides": overrides, "mode": mode, "wavelength_m": 2 * SIDE / mode,
            "amplitude_m": amplitude, "duration_s": duration, "particles": sims[0].state.count,
            "spacing_m": sims[0].spacing, "support_radius_m": sims[0].support_radius,
            "steps": sims[0].steps, "wall_s": time.perf_counter() - start,
            "growth_rate": rate, "theory_inviscid_sharp": math.sqrt(atwood * gravity * k),
            "theory_viscous_sharp": sharp, "theory_viscous_kernel_width": smoothed,
            "ratio_to_viscous_sharp": rate / sharp,
            "mode_signal_m_s": [float(v) for v in signal]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", type=int, default=4)
    parser.add_argument("--amplitude", type=float, default=3e-4, help="m")
    parser.add_argument("--duration", type=float, default=0.06, help="s")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a scene override, e.g. solver.background_pressure=0.01")
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    overrides = {}
    for item in args.set:
        key, _, value = item.partition("=")
        overrides[key] = json.loads(value)
    record = run(args.mode, args.amplitude, args.duration, overrides=overrides)
    print(json.dumps({k: v for k, v in record.items() if k != "mode_signal_m_s"}))
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(record, handle, indent=1)


if __name__ == "__main__":
    main()
