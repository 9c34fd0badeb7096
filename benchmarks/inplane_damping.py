"""The damping of a bubble's coupled l = 2 modes by each dissipative mechanism (issue #12, item
6): a closed film has no frame and no shear layer, so the modes are clean.

A soap bubble (R = 1 cm, 500 nm, gamma = 0.03 N/m, E = 0.02 N/m, the enclosed gas; no air, or
with ``--air`` the air's added mass on normal motion as in the ``oscillating_bubble`` preset) is
displaced along one eigenmode of the coupled normal-tangential l = 2 oscillation
(``lamella.analytic.coupled_shape_modes``: the low mode moves as much along the film as across
it) and left to ring. The P2 amplitude is fitted by a e^(-lambda t) cos(omega t + phi) + c; the
case without viscosity and regulariser gives the scheme's own damping, each other case adds one
mechanism; ``energy_rate`` is the same rate from the l = 2 energy of all five m
(``lamella.analytic.l2_energy``); ``total_energy_change`` is the change of the whole film's
energy (``Simulation.diagnostics``) from the run's first tenth to its last, over the mode's
energy. The viscous rate expected is that of the model's continuum
stress (``lamella.analytic.viscous_shape_mode_rate``). Each case runs in its own process with
one thread; JSON to stdout and ``--out``.

    python benchmarks/inplane_damping.py --ratio 10 --periods 8 --out F
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

CASES = ("none", "viscosity", "regulariser", "both")
RADIUS, THICKNESS, GAMMA0 = 0.01, 5e-7, 4.1e-6  # m, m, mol/m^2


def run_case(case: str, ratio: float, periods: float, mode: int, amplitude: float,
             courant: float, overrides: dict | None = None, air: bool = False,
             freeze_dt: bool = False) -> dict:
    from scipy.optimize import curve_fit

    from lamella import sample
    from lamella.analytic import (
        coupled_shape_modes,
        l2_energy,
        shape_amplitude,
        shape_mode_displacement,
        viscous_shape_mode_rate,
    )
    from lamella.params import FilmParameters
    from lamella.physics.air import bubble_added_mass
    from lamella.physics.surfactant import GAS_CONSTANT, with_concentration
    from lamella.solver import Simulation
    from lamella.terms import Hyperviscosity
    from lamella.terms.registry import default_terms

    air_mass = bubble_added_mass(RADIUS, 2) if air else 0.0  # kg/m^2, on normal motion
    params = FilmParameters(courant=courant, air_added_mass=air_mass, **(overrides or {}))
    if case in ("none", "regulariser"):
        params = params.replace(viscosity=0.0)
    hyper = Hyperviscosity() if case in ("regulariser", "both") else Hyperviscosity(factor=0.0)
    tension = params.tension_clean - GAS_CONSTANT * params.temperature * GAMMA0
    elasticity = 2 * GAS_CONSTANT * params.temperature * GAMMA0
    omegas, vectors = coupled_shape_modes(RADIUS, tension, elasticity,
                                          params.density * THICKNESS, air_mass, 2)
    w, v = vectors[:, mode] / vectors[0, mode]
    state = with_concentration(sample.sphere(RADIUS, RADIUS / ratio, THICKNESS), GAMMA0)
    state.positions = state.positions + shape_mode_displacement(state.positions, w, v,
                                                                amplitude)
    sim = Simulation(state, params, terms=default_terms(hyper), enclosed="all")
    omega = float(omegas[mode])
    # --freeze-dt: every step at 0.95 x the first stable dt (a varying dt's share of a drift)
    fixed_dt = 0.95 * sim.stable_dt()[0] if freeze_dt else None
    times, signal, energy, total = [], [], [], []
    while sim.time < periods * 2 * math.pi / omega:
        times.append(sim.time)
        signal.append(shape_amplitude(sim.state.positions)[1])
        energy.append(l2_energy(sim.state.positions, sim.state.velocities, omega))
        if sim.steps % 10 == 0:
            total.append(sim.diagnostics()["energy"])
        sim.step(fixed_dt)
    t, y = np.array(times), np.array(signal)
    # the l = 2 energy (all five m) decays as exp(-2 lambda t)
    energy_rate = float(-0.5 * np.polyfit(t, np.log(energy), 1)[0])

    def model(t, a, rate, om, phase, c):
        return a * np.exp(-rate * t) * np.cos(om * t + phase) + c

    (_, rate, om, _, _), cov = curve_fit(model, t, y,
                                         p0=(y[0] - y.mean(), 1.0, omega, 0.0, y.mean()))
    return {"case": case, "ratio": ratio, "courant": courant, "air_added_mass": air_mass,
            "particles": state.count,
            "mode": mode, "amplitude_m": amplitude,
            "omega_expected": omega, "omega_fit": float(om), "rate_fit": float(rate),
            "energy_rate": energy_rate, "energy_kept": float(energy[-1] / energy[0]),
            # the whole film's energy (kinetic + surface + gas, sampled every 10 steps), its
            # change from the first tenth of the run to the last, over the mode's energy
            "total_energy_change": float(
                (np.mean(total[-len(total) // 10:]) - np.mean(total[:len(total) // 10]))
                / energy[0]),
            "rate_sigma": float(math.sqrt(cov[1, 1])), "steps": sim.steps,
            "duration_s": float(t[-1]), "dt_bound": sim.dt_bound,
            "overrides": overrides or {}, "freeze_dt": freeze_dt,
            "events": {k: n for k, n in sim.events.items() if n},
            "viscous_rate_expected": viscous_shape_mode_rate(
                params.viscosity / params.density, RADIUS, w, v, params.density * THICKNESS,
                air_mass)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratio", type=float, default=10.0, help="R / dx")
    parser.add_argument("--periods", type=float, default=8.0)
    parser.add_argument("--mode", type=int, default=0, help="0 low, 1 high")
    parser.add_argument("--amplitude", type=float, default=1e-4, help="m")
    parser.add_argument("--courant", type=float, default=0.8)
    parser.add_argument("--air", action="store_true", help="the air's added mass on normal "
                        "motion (as the oscillating_bubble preset)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a FilmParameters field (float) for --case runs")
    parser.add_argument("--freeze-dt", action="store_true", help="every step at 0.95 x the "
                        "first stable dt")
    parser.add_argument("--case", choices=CASES, help="run one case here (else all, each in "
                        "its own process, two at a time)")
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    if args.case:
        print(json.dumps(run_case(args.case, args.ratio, args.periods, args.mode,
                                  args.amplitude, args.courant,
                                  {k: float(v) for k, v in (a.split("=") for a in args.param)},
                                  args.air, args.freeze_dt)))
        return
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    records = []
    for pair in (CASES[:2], CASES[2:]):
        children = [subprocess.Popen(
            [sys.executable, __file__, "--case", case, "--ratio", str(args.ratio), "--periods",
             str(args.periods), "--mode", str(args.mode), "--amplitude", str(args.amplitude),
             "--courant", str(args.courant), *(["--air"] if args.air else []),
             *(["--freeze-dt"] if args.freeze_dt else [])],
            stdout=subprocess.PIPE, text=True, env=env) for case in pair]
        for child in children:
            out, _ = child.communicate()
            record = json.loads(out.splitlines()[-1])
            print(json.dumps(record), flush=True)
            records.append(record)
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(records, handle, indent=1)


if __name__ == "__main__":
    main()
