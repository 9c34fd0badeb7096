"""``lamella demo`` (``make demo``): the ``oscillating_bubble`` preset into a run folder. A 1 cm
soap bubble (500 nm, gamma 0.03 N/m, E 0.02 N/m, with the air's added mass) starts in its lowest
l = 2 shape mode; the demo prints the measured frequency against the coupled normal-tangential
theory, writes a preview video, then says where the files are and how to open them."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from lamella.analytic import coupled_shape_modes, shape_amplitude
from lamella.render.frames import render_run
from lamella.runner import run as run_scene
from lamella.scene import load_scene
from lamella.scene.builders import air_added_mass_of, working_point


def run(out_dir: str | Path = "runs/demo", periods: float = 2.5, spacing: float | None = None,
        frame_time: float = 5e-4) -> int:
    """Run the demo into ``out_dir`` (replacing an earlier demo there); returns 0."""
    overrides: dict = {"output.frame_time": frame_time}
    if spacing is not None:
        overrides["geometry.spacing"] = spacing
    scene = load_scene("oscillating_bubble", overrides)
    tension, modulus = working_point(scene)
    film_mass = scene.fluid.density * scene.film.thickness
    omegas, _ = coupled_shape_modes(scene.geometry.radius, tension, modulus, film_mass,
                                    air_added_mass_of(scene))
    frames = math.ceil(periods * 2 * math.pi / omegas[0] / frame_time)
    print(f"lamella demo: {scene.scene.description}; R = {scene.geometry.radius} m, "
          f"h = {scene.film.thickness * 1e9:.0f} nm, gamma = {tension:.3f} N/m, "
          f"E = {modulus:.3f} N/m; {frames} frames of {frame_time * 1e3:g} ms", flush=True)
    times, signal = [], []

    def sample(frame: int, sim) -> None:
        times.append(sim.time)
        signal.append(shape_amplitude(sim.state.positions)[1])
        if frame % 10 == 0:
            d = sim.diagnostics()
            print(f"  frame {frame:3d}  t = {sim.time * 1e3:6.2f} ms  l=2 shape "
                  f"{signal[-1] * 1e6:+7.1f} um  p_in - p_out "
                  f"{d['gas_pressure_excess'][0]:.3f} Pa  max speed {d['max_speed'] * 1e3:6.1f} "
                  f"mm/s  {d['particle_count']} particles", flush=True)

    start = time.perf_counter()
    out = Path(out_dir)
    run_scene(scene, out, frames, overwrite=True, on_frame=sample,
              scene_source="oscillating_bubble")
    s = np.asarray(signal) - np.mean(signal)
    k = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0)
    t = np.asarray(times)
    crossings = t[k] - s[k] * (t[k + 1] - t[k]) / (s[k + 1] - s[k])
    measured = math.pi / float(np.mean(np.diff(crossings)))
    print(f"measured omega {measured:.1f} rad/s, theory {omegas[0]:.1f} rad/s "
          f"({measured / omegas[0] - 1:+.2%}); Laplace pressure 4 gamma/R = "
          f"{4 * tension / scene.geometry.radius:.3f} Pa; {time.perf_counter() - start:.1f} s")
    video = out / "oscillating_bubble.mp4"
    render_run(out, size=(640, 360), video=video, fps=20)
    print(f"video: {video.resolve()} (interference colours, {len(signal) + 1} frames)")
    print(f"files in {out.resolve()}:\n"
          f"  film.pvd    ParaView: File > Open, then Apply (point data: thickness_nm, ...)\n"
          f"  film.usdc   Blender: File > Import > Universal Scene Description; Houdini: "
          f"File > Import or a USD Import LOP\n"
          f"  frames/     one .vtp per frame; render/ the preview images; checkpoints/ to "
          f"resume; run.json the record\n"
          f"  lamella info {out}")
    return 0
