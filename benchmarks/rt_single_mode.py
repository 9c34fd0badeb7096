"""A single Rayleigh-Taylor mode on the vertical square film (issue #12, item 7): the thickness
step of ``rayleigh_taylor_square`` (1 um over 500 nm) displaced by a cos(k (x + L/2)),
k = n pi / L, against the linear theory of ``lamella.analytic.rayleigh_taylor_film_rate``
(docs/design/dynamics.md, Rayleigh-Taylor). Prints and writes (``--out``, JSON) the record.

The mode starts as a velocity, not a displacement: a lattice's step can only move by whole rows
(0.3 mm, k a = 0.2 at lambda = 1 cm, nonlinear within the run), while the velocity field of the
sharp step's mode, w = V cos(k x') exp(-k |z|), u = V sign(z) sin(k x') exp(-k |z|) with
x' = x + L/2 (divergence-free, no flow through the side wires), can be as small as linearity
asks. The film is not in hydrostatic balance at t = 0 (it settles under gravity and rings), and
that motion projects on the mode too, so a reference run at rest advances beside the perturbed
one, frame for frame, and the mode's signal is the difference of the two: the vertical
velocity projected on cos(k x') exp(-k |z|). From rest with a velocity, the linear mode is
w(t) = W cosh(s t) (plus decaying and oscillating parts that have died out), so s is the best
fit of log W + log cosh(s t) over the last two thirds of the run; the record also says how
well it fits (the RMS of the log-residual) and how often the signal changed sign (a growing
mode never does: with the regulariser before, the two runs part chaotically, the signal is
noise of +-1e-3 m/s with 7 sign changes, and its fit means nothing).

    python benchmarks/rt_single_mode.py --mode 4 --velocity 1e-4 --duration 0.06
    python benchmarks/rt_single_mode.py --set solver.background_pressure=0.01 \\
        --set solver.shifting=0   # the regulariser before issue #12 item 7: no growth
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
import scipy.optimize

from lamella import Simulation
from lamella.analytic import kernel_smoothed_step, rayleigh_taylor_film_rate
from lamella.model import wire_mask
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


def perturbed(scene, k: float, velocity: float) -> Simulation:
    """The film of ``scene`` (the preset: its step at z = 0) moving with the mode's velocity
    field of amplitude ``velocity`` (m/s; module docstring)."""
    state = build_state(scene)
    x, z = state.positions[:, 0] + SIDE / 2, state.positions[:, 2]
    decay = velocity * np.exp(-k * np.abs(z))
    state.velocities[:, 0] = np.sign(z) * np.sin(k * x) * decay
    state.velocities[:, 2] = np.cos(k * x) * decay
    state.velocities[wire_mask(state)] = 0.0
    return Simulation.from_model(build_model(scene, state), state)


def cosh_fit(t: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """(s 1/s, the RMS of its residual) of the least-squares fit log |w| = log W +
    log cosh(s t)."""
    log_w = np.log(np.maximum(np.abs(w), 1e-300))

    def residual(s):
        r = log_w - np.log(np.cosh(s * t))
        return float(np.sum((r - r.mean()) ** 2))
    s = float(scipy.optimize.minimize_scalar(residual, bounds=(0.0, 1e3), method="bounded").x)
    return s, float(np.sqrt(residual(s) / t.size))


def run(mode: int = 4, velocity: float = 1e-4, duration: float = 0.06,
        sample_time: float = 1e-3, overrides: dict | None = None) -> dict:
    """The measured and predicted growth rates (1/s) of mode ``mode`` (wavelength 2 L / mode)
    started with the velocity amplitude ``velocity`` (m/s) over ``duration`` (s), sampled every
    ``sample_time`` (s); ``overrides``: scene keys (``--set``) on top of the preset on a
    lattice (jitter 0) without its thickness noise (which seeds every mode)."""
    overrides = {"geometry.jitter": 0.0, "film.thickness_noise": None, **(overrides or {})}
    k = mode * math.pi / SIDE
    scene = load_scene(PRESET, overrides)
    sims = [perturbed(scene, k, velocity), perturbed(scene, k, 0.0)]
    times, signal = [], []
    start = time.perf_counter()
    while sims[0].time < duration - 1e-12:
        for sim in sims:
            sim.advance(sample_time)
        times.append(sims[0].time)
        signal.append(velocity_mode(sims[0], k) - velocity_mode(sims[1], k))
    t, w = np.array(times), np.array(signal)
    late = t > duration / 3
    rate, rms = cosh_fit(t[late], w[late])
    sign_changes = int(np.count_nonzero(np.diff(np.sign(w)) != 0))
    p = sims[0].params
    gravity = float(np.linalg.norm(p.gravity))
    nu = p.viscosity / p.density
    lower, upper = scene.film.thickness, scene.film.upper_thickness
    sharp = rayleigh_taylor_film_rate(lambda z: np.where(z > 0.0, upper, lower), k, gravity, nu)
    smoothed = rayleigh_taylor_film_rate(
        kernel_smoothed_step(lower, upper, sims[0].support_radius, p.kernel.value), k, gravity, nu)
    atwood = (upper - lower) / (upper + lower)
    return {"preset": PRESET, "overrides": overrides, "mode": mode, "wavelength_m": 2 * SIDE / mode,
            "velocity_m_s": velocity, "duration_s": duration, "particles": sims[0].state.count,
            "spacing_m": sims[0].spacing, "support_radius_m": sims[0].support_radius,
            "steps": sims[0].steps, "wall_s": time.perf_counter() - start,
            "growth_rate": rate, "fit_rms_log": rms, "sign_changes": sign_changes,
            "theory_inviscid_sharp": math.sqrt(atwood * gravity * k),
            "theory_viscous_sharp": sharp, "theory_viscous_kernel_width": smoothed,
            "ratio_to_viscous_sharp": rate / sharp,
            "mode_signal_m_s": [float(v) for v in signal]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mode", type=int, default=4)
    parser.add_argument("--velocity", type=float, default=1e-4, help="m/s")
    parser.add_argument("--duration", type=float, default=0.06, help="s")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a scene override, e.g. solver.background_pressure=0.01")
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    overrides = {}
    for item in args.set:
        key, _, value = item.partition("=")
        overrides[key] = json.loads(value)
    record = run(args.mode, args.velocity, args.duration, overrides=overrides)
    print(json.dumps({k: v for k, v in record.items() if k != "mode_signal_m_s"}))
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(record, handle, indent=1)


if __name__ == "__main__":
    main()
