"""The README's pictures: every paper preset run for a few frames and its last frame rendered
with ``lamella render`` (``python -m lamella.render.gallery docs/images``, or
``make pictures``)."""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from lamella.render.frames import render_run
from lamella.runner import run
from lamella.scene import load_scene

PRESETS = ("oscillating_bubble", "irregular_bubble", "marangoni", "rayleigh_taylor_circular",
           "rayleigh_taylor_square", "catenoid", "wet_film_dripping", "half_bubble",
           "bubble_burst")
CAMERAS = {  # a camera per preset where the fitted one does not show the film well, m
    "marangoni": "0.012,-0.018,0.02",
    "rayleigh_taylor_circular": "0.012,-0.03,0.004",
    "rayleigh_taylor_square": "0.014,-0.035,0.004",
}


def make_gallery(out_dir: Path, frames: int = 20, size: tuple[int, int] = (480, 270)) -> list:
    """Run each preset for ``frames`` frames and write ``out_dir/NAME.png``; returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with tempfile.TemporaryDirectory() as scratch:
        for name in PRESETS:
            folder = Path(scratch) / name
            run(load_scene(name), folder, frames)
            images = render_run(folder, str(frames), size=size, camera=CAMERAS.get(name),
                                out_dir=folder / "render")
            target = out_dir / f"{name}.png"
            shutil.copyfile(images[0], target)
            written.append(target)
            print(f"{target}", flush=True)
    return written


if __name__ == "__main__":
    make_gallery(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/images"))
