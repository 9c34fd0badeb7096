"""Cost of a headless preview frame: a 100k-particle bubble at 960x540.

    python benchmarks/bench_render.py --out benchmarks/results/bench_render.json

Times the opaque splats (``render_splats``: the interference colouring and the raster
separately) and the soap-film look (``render_film``, supersample 1), medians of the repeats
after a warm-up that also builds the colour and reflectance tables. Target: <= 0.5 s per
100k-particle frame. ``--particles 2827`` is a preset's bubble.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

from _harness import write_report


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--particles", type=int, default=100_000)
    parser.add_argument("--size", default="960x540")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    from lamella import sample
    from lamella.render.frames import interference_colors
    from lamella.render.preview import Camera, render_film, render_splats, view_angles

    width, height = (int(v) for v in args.size.split("x"))
    radius = 0.01 * math.sqrt(args.particles / 2827)
    state = sample.sphere(radius, math.sqrt(4 * math.pi * radius**2 / args.particles), 5e-7)
    thickness = 3e-7 + 4e-7 * (0.5 + 0.5 * state.positions[:, 2] / radius)
    camera = Camera.fit(state.positions)
    samples = {"colour": [], "raster": [], "film": []}
    for repeat in range(args.repeats + 1):
        start = time.perf_counter()
        rgb = interference_colors(thickness, view_angles(state.positions, state.normals, camera))
        middle = time.perf_counter()
        image, hits = render_splats(state.positions, state.normals, state.areas, rgb, camera,
                                    width, height)
        end = time.perf_counter()
        film_image, _ = render_film(state.positions, state.normals, state.areas, thickness,
                                    camera, width, height)
        if repeat:
            samples["colour"].append(middle - start)
            samples["raster"].append(end - middle)
            samples["film"].append(time.perf_counter() - end)
    result = {"particles": state.count, "width": width, "height": height,
              "covered_pixels": hits,
              "s_colour": statistics.median(samples["colour"]),
              "s_raster": statistics.median(samples["raster"]),
              "s_film_look": statistics.median(samples["film"])}
    result["s_per_frame"] = result["s_colour"] + result["s_raster"]
    print(f"{state.count} particles at {width}x{height}: {result['s_per_frame']:.3f} s per frame "
          f"(colour {result['s_colour']:.3f}, raster {result['s_raster']:.3f}); "
          f"{hits} pixels covered; image mean {image.mean():.3f}; the soap-film look "
          f"{result['s_film_look']:.3f} s per frame (image mean {film_image.mean():.3f})")
    write_report("bench_render", args.out, results=[result])
    return 0


if __name__ == "__main__":
    sys.exit(main())
