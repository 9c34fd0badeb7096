"""Wall time per frame of every preset with its output on, and the share of it that is not the
step (writing frames, meshes, USD, checkpoints and run.json; issue #13, items 4 and 6).

    python benchmarks/bench_presets.py --frames 3 --out benchmarks/results/bench_presets.json

Each preset runs ``--frames`` + 1 frames into a temporary run folder with
``lamella.runner.run``; the frames after the first are timed whole (steps, files, checkpoints,
run.json), ``step_per_frame_s`` is the solver's stage time in them and ``output_share`` the
rest's share of the wall time. ``frame_bytes_per_particle`` is the size of the
last ``frames/frame_NNNNN.vtp`` over the particle count.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from _harness import write_report


def measure(name: str, frames: int) -> dict:
    from lamella import runner
    from lamella.scene import load_scene

    scene = load_scene(name)
    marks: list[tuple[float, float]] = []  # (wall clock, the solver's stage time) per frame

    def mark(frame, sim) -> None:
        marks.append((time.perf_counter(), sum(sim.timings.values())))

    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        record = runner.run(scene, out, frames + 1, on_frame=mark)
        frame_files = sorted((out / "frames").glob("frame_*.vtp"))
        particles = record["frames"][-1]["particle_count"]
        size = frame_files[-1].stat().st_size
        total = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    # from the end of frame 1 to the end of the last: whole frame cycles (steps, files,
    # checkpoints, run.json), without the start-up
    wall = marks[-1][0] - marks[0][0]
    step = marks[-1][1] - marks[0][1]
    return {"preset": name, "frames_timed": frames, "wall_per_frame_s": wall / frames,
            "step_per_frame_s": step / frames, "output_share": 1.0 - step / wall,
            "particles": particles, "frame_bytes_per_particle": size / particles,
            "run_folder_bytes": total}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--presets", nargs="*", help="default: every preset")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    from lamella.scene import preset_names

    rows = []
    for name in args.presets or preset_names():
        row = measure(name, args.frames)
        print(f"{name:28s} {row['particles']!s:>6} particles  {row['wall_per_frame_s']:6.2f} s "
              f"a frame  output {row['output_share']:6.1%}  "
              f"{row['frame_bytes_per_particle']:5.1f} B/particle/frame", flush=True)
        rows.append(row)
    write_report("bench_presets", args.out, presets=rows)


if __name__ == "__main__":
    main()
