"""The README's pictures: every paper preset run (``lamella.runner``), one frame rendered at
1280x720 by the preview and by Cycles, and a short video at 640x360 from the run folder with
``lamella render`` (``lamella.render`` only reads run folders; this module, which makes them,
lives beside the runner): ``python -m lamella.gallery docs/images [--engines preview,cycles]
[NAME ...]``, or ``make pictures``.

Each example runs at the paper's particle count and kind of initial conditions
(``--quality paper``) where that run takes minutes on 2 cores, with a coarser spacing where the
paper's count would take most of an hour (``COARSER``), else at its default preset (the
Rayleigh-Taylor films: their paper runs take 8-20 h, their headers say);
``docs/images/gallery.json`` records which, the overrides, the frame shown, the particle count
and the wall times of each."""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from lamella.render.frames import render_run
from lamella.runner import run
from lamella.scene import load_scene

PRESETS = ("oscillating_bubble", "irregular_bubble", "marangoni", "rayleigh_taylor_circular",
           "rayleigh_taylor_square", "catenoid", "wet_film_dripping", "half_bubble",
           "bubble_burst", "vertical_film_drainage")
PAPER = ("oscillating_bubble", "irregular_bubble", "catenoid", "wet_film_dripping",
         "bubble_burst", "marangoni", "half_bubble")  # paper quality (below: coarser)
COARSER = {  # paper-quality scenes run coarser than the paper to fit in minutes: the largest
    # that does (their full paper runs take 0.8-0.9 h here, their headers say)
    "marangoni": {"geometry.spacing": 1e-4},  # 31k particles, not 127k
    "half_bubble": {"geometry.spacing": 1.7e-4},  # 21k particles, not 86k
}
CAMERAS = {  # a camera per preset where the scene's or the fitted one does not show the film well
    "marangoni": "0.012,-0.018,0.02",
    "rayleigh_taylor_circular": "0.012,-0.03,0.004",
    "rayleigh_taylor_square": "0.014,-0.035,0.004",
}
FRAMES = {  # the frame that shows a preset's topology event, where it is not the 20th
    "bubble_burst": 8,  # 1.5 ms after the rupture: the open top, the rim, droplets
    "half_bubble": 20,  # paper quality: swirling, before its rupture at 40 ms
    "catenoid": 23,  # the pinch-off (paper quality: 4539 film particles, 127 droplets)
    "wet_film_dripping": 21,  # dripping from the bottom
    "vertical_film_drainage": 60,  # the hour's end: colour bands down to a third of the film
}
STILL = (1280, 720)
VIDEO = (640, 360)
CYCLES_SAMPLES = 16  # with the denoiser; about a minute per 1280x720 image on 2 cores


def make_gallery(out_dir: Path, frames: int = 20, size: tuple[int, int] = STILL,
                 names: tuple[str, ...] = PRESETS, video_size: tuple[int, int] | None = VIDEO,
                 engines: tuple[str, ...] = ("preview", "cycles")) -> list:
    """Run each preset of ``names`` (its paper variant if in ``PAPER``) to the frame it shows
    (``FRAMES``, else ``frames``) and write, with the "preview" engine, ``out_dir/NAME.png``
    and (with ``video_size``) ``out_dir/NAME.mp4`` of every frame up to it, with "cycles"
    ``out_dir/NAME_cycles.png``; returns the image paths."""
    from lamella.render.blender import render_cycles

    out_dir.mkdir(parents=True, exist_ok=True)
    written, record = [], {}
    with tempfile.TemporaryDirectory() as scratch:
        for name in names:
            quality = "paper" if name in PAPER else "default"
            shown = FRAMES.get(name, frames)
            folder = Path(scratch) / name
            start = time.perf_counter()
            result = run(load_scene(name, COARSER.get(name), quality), folder, shown)
            wall = time.perf_counter() - start
            camera = CAMERAS.get(name)
            record[name] = {"quality": quality, "overrides": COARSER.get(name, {}),
                            "frame": shown,
                            "time_s": result["frames"][-1]["time"],
                            "particles": result["frames"][0]["particle_count"],
                            "run_wall_s": round(wall, 1)}
            if "preview" in engines:
                images = render_run(folder, str(shown), size=size, camera=camera,
                                    out_dir=folder / "still")
                written.append(out_dir / f"{name}.png")
                shutil.copyfile(images[0], written[-1])
                if video_size is not None:
                    render_run(folder, None, size=video_size, camera=camera,
                               out_dir=folder / "video", video=out_dir / f"{name}.mp4",
                               fps=15)
            if "cycles" in engines:
                start = time.perf_counter()
                images = render_cycles(folder, [shown], size=size, samples=CYCLES_SAMPLES,
                                       out_dir=folder / "cycles", camera=camera)
                written.append(out_dir / f"{name}_cycles.png")
                shutil.copyfile(images[0], written[-1])
                record[name]["cycles_wall_s"] = round(time.perf_counter() - start, 1)
            print(f"{name}: {record[name]}", flush=True)
            _note(out_dir / "gallery.json", name, record[name])
    return written


def _note(path: Path, name: str, entry: dict) -> None:
    """Merge ``entry`` into the record of ``name`` in ``path`` (after each preset, so that a
    failure later keeps what was made)."""
    old = json.loads(path.read_text()) if path.exists() else {}
    old[name] = {**old.get(name, {}), **entry}
    path.write_text(json.dumps(old, indent=1) + "\n")


if __name__ == "__main__":
    arguments = sys.argv[1:]
    chosen = ("preview", "cycles")
    if "--engines" in arguments:
        at = arguments.index("--engines")
        chosen = tuple(arguments[at + 1].split(","))
        del arguments[at:at + 2]
    make_gallery(Path(arguments[0] if arguments else "docs/images"),
                 names=tuple(arguments[1:]) or PRESETS, engines=chosen)
