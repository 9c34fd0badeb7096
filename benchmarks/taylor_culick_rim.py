"""Where a Taylor-Culick rim's momentum and liquid go (issue #12, item 4).

The scene of ``tests/validation/test_taylor_culick.py``: a 1 cm disk, dx = 0.3 mm, the working
surfactant (gamma = 0.03 N/m), a hole of 4 dx opened at t = 0, run until the hole reaches 20 dx.
Per case (thickness, jitter, Courant factor) it reports over v_TC = sqrt(2 gamma / (rho h)) the
rim's speed (the mass-weighted mean radius of the film and droplet liquid moving outward faster
than v_TC / 2, as the test measures it), the hole's (the innermost film particle) and the rim
band's (the edge-weighted mean radius), each fitted while the hole is between 8 and 18 dx; the
outward momentum of film and droplets over the impulse of the physical tension, the integral
of 2 gamma 2 pi r dt at the rim's radius and at the band's; the droplets' share of the swept
liquid pi r_hole^2 h and their mean outward speed over v_TC; and the film particles the
topology stage turned into droplets by cause (slack: tension <= 0, which the minimum tension
rules out now; lonely: no neighbours; other). JSON to stdout and ``--out``.

    python benchmarks/taylor_culick_rim.py --courant 0.8 0.2 --out F
"""

from __future__ import annotations

import argparse
import json

import numpy as np

RADIUS, SPACING, CONCENTRATION = 0.01, 3e-4, 4.1e-6  # m, m, mol/m^2
CASES = ((5e-7, 0.0), (5e-7, 0.2), (1e-6, 0.2))  # thickness m, jitter in dx


def radial(positions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """The in-plane outward component of ``vectors`` at ``positions`` (about the z axis)."""
    r = np.hypot(positions[:, 0], positions[:, 1])
    return (vectors[:, 0] * positions[:, 0] + vectors[:, 1] * positions[:, 1]) / r


def rim_radius(sim, v_tc: float) -> float:
    """Mass-weighted mean radius of the film and droplet liquid moving outward faster than
    v_TC / 2, m (nan before anything moves)."""
    r, v = [], []
    for x, u, vol in ((sim.state.positions, sim.state.velocities, sim.state.volumes),
                      (sim.droplets.positions, sim.droplets.velocities, sim.droplets.volumes)):
        if len(vol):
            moving = radial(x, u) > 0.5 * v_tc
            r.append(np.hypot(x[moving, 0], x[moving, 1]))
            v.append(vol[moving])
    r, v = np.concatenate(r), np.concatenate(v)
    return float(np.sum(v * r) / v.sum()) if v.sum() > 0.0 else float("nan")


def run_case(thickness: float, jitter: float, courant: float) -> dict:
    import lamella.solver as solver
    from lamella import Simulation, sample, with_concentration
    from lamella.params import FilmParameters
    from lamella.topology.params import Rupture

    causes = {"slack": 0, "lonely": 0, "other": 0}
    change_topology = solver.change_topology

    def counted(model, film, ws, *args, **kwargs):  # the defects the stage will convert
        slack = ws.defects & ~(ws.surface_tension > 0.0)
        lonely = ws.defects & ~slack & (ws.surface.neighbor_counts <= 1)
        causes["slack"] += int(slack.sum())
        causes["lonely"] += int(lonely.sum())
        causes["other"] += int((ws.defects & ~slack & ~lonely).sum())
        return change_topology(model, film, ws, *args, **kwargs)

    counted.__name__ = change_topology.__name__  # the solver times its stages by name
    solver.change_topology = counted
    try:
        params = FilmParameters(courant=courant)
        state = with_concentration(sample.disk(RADIUS, SPACING, thickness, seed=1,
                                               jitter=jitter), CONCENTRATION)
        sim = Simulation(state, params, ruptures=[Rupture(0.0, (0.0, 0.0, 0.0), 4 * SPACING)])
        gamma = float(sim.workspace.surface_tension.mean())
        v_tc = float(np.sqrt(2.0 * gamma / (params.density * thickness)))
        impulse, impulse_rim, times, hole, band, rim = 0.0, 0.0, [], [], [], []
        while not hole or hole[-1] < 20 * SPACING:
            w = sim.workspace.edge_weight
            r = np.hypot(sim.state.positions[:, 0], sim.state.positions[:, 1])
            r_band = float(np.sum(w * r) / w.sum()) if w.sum() > 0.0 else 4 * SPACING
            r_rim = rim_radius(sim, v_tc) if sim.steps else 4 * SPACING
            dt = sim.step()
            impulse += 2.0 * gamma * 2.0 * np.pi * r_band * dt
            impulse_rim += 2.0 * gamma * 2.0 * np.pi * (
                r_rim if np.isfinite(r_rim) else float(r.min())) * dt
            r = np.hypot(sim.state.positions[:, 0], sim.state.positions[:, 1])
            w = sim.workspace.edge_weight
            times.append(sim.time)
            hole.append(float(r.min()))
            band.append(float(np.sum(w * r) / w.sum()))
            rim.append(rim_radius(sim, v_tc))
            if sim.steps >= 2000:
                raise RuntimeError("the hole stopped growing")
    finally:
        solver.change_topology = change_topology
    times, hole, band, rim = map(np.array, (times, hole, band, rim))
    fit = (hole > 8 * SPACING) & (hole < 18 * SPACING)
    film, drops = sim.state, sim.droplets
    momentum = float(params.density * np.sum(film.volumes * radial(film.positions,
                                                                   film.velocities)))
    drop_speed = 0.0
    if drops.count:
        outward = radial(drops.positions, drops.velocities)
        momentum += float(params.density * np.sum(drops.volumes * outward))
        drop_speed = float(np.sum(drops.volumes * outward) / drops.volumes.sum() / v_tc)
    swept = np.pi * hole[-1] ** 2 * thickness
    return {"thickness_m": thickness, "jitter_dx": jitter, "courant": courant,
            "steps": sim.steps, "v_tc": v_tc,
            "rim_speed_over_v_tc": float(np.polyfit(times[fit], rim[fit], 1)[0] / v_tc),
            "hole_speed_over_v_tc": float(np.polyfit(times[fit], hole[fit], 1)[0] / v_tc),
            "band_speed_over_v_tc": float(np.polyfit(times[fit], band[fit], 1)[0] / v_tc),
            "momentum_over_impulse_at_rim": momentum / impulse_rim,
            "momentum_over_impulse_at_band": momentum / impulse,
            "droplet_share_of_swept_liquid": float(drops.volumes.sum() / swept),
            "droplet_mean_outward_speed_over_v_tc": drop_speed,
            "conversions_by_cause": causes,
            "events": {k: n for k, n in sim.events.items() if n}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--courant", type=float, nargs="+", default=[0.8])
    parser.add_argument("--out", help="JSON file")
    args = parser.parse_args()
    records = []
    for courant in args.courant:
        for thickness, jitter in CASES:
            record = run_case(thickness, jitter, courant)
            print(json.dumps(record), flush=True)
            records.append(record)
    if args.out:
        with open(args.out, "w") as handle:
            json.dump(records, handle, indent=1)


if __name__ == "__main__":
    main()
