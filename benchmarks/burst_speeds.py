"""Why ``bubble_burst`` outruns Taylor-Culick (issue #12, item 4; docs/design/dynamics.md, In-plane
waves and the rim): runs the preset at its defaults to ``--step``, then for the ``--steps`` steps
after it splits the velocity change of the ``--top`` fastest particles by force term (and the
free-edge part of the Marangoni term), with their edge weight, neighbour count, thickness over
the film's 500 nm and the normal part of their velocity, all speeds over v_TC. JSON lines.

    python benchmarks/burst_speeds.py --step 56 --steps 3

With ``--whole`` it runs the preset to its end instead and prints, per frame, the film's largest
speed over v_TC and the film and droplet counts, and the largest speed of the run (JSON lines).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np


def main() -> None:
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation
    from lamella.terms.marangoni import free_edge_acceleration

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=int, default=56)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--top", type=int, default=3)
    parser.add_argument("--whole", action="store_true",
                        help="run the preset to its end; the largest film speed per frame")
    args = parser.parse_args()
    scene = load_scene("bubble_burst")
    sim = build_simulation(scene)
    thickness0 = 5e-7  # m, the preset's film
    v_tc = math.sqrt(2 * 0.03 / (sim.params.density * thickness0))
    if args.whole:
        fastest = 0.0
        for frame in range(1, scene.output.frames + 1):
            frame_max = 0.0
            while sim.time < frame * scene.output.frame_time * (1.0 - 1e-9):
                sim.step()
                frame_max = max(frame_max, float(np.linalg.norm(sim.state.velocities,
                                                                axis=1).max()) / v_tc)
            fastest = max(fastest, frame_max)
            print(json.dumps({"frame": frame, "time_s": sim.time, "steps": sim.steps,
                              "largest_film_speed_over_v_tc": round(frame_max, 3),
                              "film_particles": sim.state.count,
                              "droplets": sim.droplets.count}), flush=True)
        print(json.dumps({"largest_film_speed_over_v_tc": round(fastest, 3),
                          "events": {k: n for k, n in sim.events.items() if n}}))
        return
    while sim.steps < args.step:
        sim.step()
    for _ in range(args.steps):
        state, ws, model = sim.sim_state, sim.workspace, sim.model
        speed = np.linalg.norm(state.film.velocities, axis=1)
        top = np.argsort(speed)[-args.top:]
        kicks = {}
        for term in model.terms:
            if term.kind not in ("force", "normal"):
                continue
            a = term.acceleration(model, state, ws)
            if a is None:
                continue
            size = np.abs(a[top]) if a.ndim == 1 else np.linalg.norm(a[top], axis=1)
            kicks[term.name] = (size * sim.dt / v_tc).round(3).tolist()
        marangoni = next(t for t in model.terms if t.name == "marangoni")
        tension = ws.surface_tension
        pressure = 2.0 * (tension.max() - tension) + marangoni.background_pressure
        edge = free_edge_acceleration(model, state, ws, pressure)[top]
        kicks["free edge (in marangoni)"] = (np.linalg.norm(edge, axis=1) * sim.dt
                                             / v_tc).round(3).tolist()
        print(json.dumps({
            "step": sim.steps, "time_s": sim.time, "speed_over_v_tc": (speed[top] / v_tc).round(2)
            .tolist(), "kick_per_step_over_v_tc": kicks,
            "edge_weight": ws.edge_weight[top].round(2).tolist(),
            "neighbours": np.diff(ws.surface.neighbors.offsets)[top].tolist(),
            "thickness_over_h0": (ws.thickness[top] / thickness0).round(2).tolist(),
            "normal_speed_over_v_tc": (np.abs(np.sum(state.film.velocities[top] * ws.normals[top],
                                                    axis=1)) / v_tc).round(2).tolist()}))
        sim.step()


if __name__ == "__main__":
    main()
