"""The README's pictures: every paper preset run for a few frames (``lamella.runner``) and one
frame rendered from the run folder with ``lamella render`` (``lamella.render`` only reads run
folders; this module, which makes them, lives beside the runner): ``python -m lamella.gallery
docs/images [NAME ...]``, or ``make pictures``."""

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
FRAMES = {  # the frame that shows a preset's topology event, where it is not the 20th
    "bubble_burst": 8,  # 1.5 ms after the rupture: the open top, the rim, droplets
    "half_bubble": 11,  # 0.75 ms after the rupture
    "catenoid": 25,  # after the pinch-off: the halves on the rings, droplets
    "wet_film_dripping": 21,  # dripping from the bottom
}


def make_gallery(out_dir: Path, frames: int = 20, size: tuple[int, int] = (1280, 720),
                 names: tuple[str, ...] = PRESETS) -> list:
    """Run each preset of ``names`` for ``frames`` frames (or its entry in ``FRAMES``) and write
    ``out_dir/NAME.png``; returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with tempfile.TemporaryDirectory() as scratch:
        for name in names:
            frames_here = FRAMES.get(name, frames)
            folder = Path(scratch) / name
            run(load_scene(name), folder, frames_here)
            images = render_run(folder, str(frames_here), size=size, camera=CAMERAS.get(name),
                                out_dir=folder / "render")
            target = out_dir / f"{name}.png"
            shutil.copyfile(images[0], target)
            written.append(target)
            print(f"{target}", flush=True)
    return written


if __name__ == "__main__":
    make_gallery(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/images"),
                 names=tuple(sys.argv[2:]) or PRESETS)
