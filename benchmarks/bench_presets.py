"""Wall time per frame of every preset with its output on, and the share of it that is not the
step (writing frames, meshes, USD, checkpoints and run.json; issue #13, items 4 and 6).

    python benchmarks/bench_presets.py --frames 3 --out benchmarks/results/bench_presets.json

Each preset runs ``--frames`` + 1 frames into a temporary run folder with
``lamella.runner.run``; the frames after the first are timed whole (steps, files, checkpoints,
run.json), ``step_per_frame_s`` is the solver's stage time in them and ``output_share`` the
rest's share of the wall time. ``frame_bytes_per_particle`` is the size of the
last ``frames/frame_NNNNN.vtp`` over the particle count. ``--writers PRESET`` times each
writer (and the film mesh they share) on a few frames of one preset instead.

    python benchmarks/bench_presets.py --writers oscillating_bubble --frames 4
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


def writer_costs(name: str, frames: int) -> dict:
    """Per writer (and the film mesh they share), the median seconds per frame on ``frames``
    frames of preset ``name`` (5 steps apart), written into a temporary folder."""
    import statistics

    from lamella.io.recorder import Recorder
    from lamella.runner import frame_view
    from lamella.scene import load_scene
    from lamella.scene.builders import prepare_simulation

    scene = load_scene(name)
    sim = prepare_simulation(scene)
    times: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        (out / "frames").mkdir()
        recorder = Recorder(scene.output).open(out, False)
        for frame in range(frames):
            for _ in range(5):
                sim.step()
            view = frame_view(sim, scene.output.mesh)
            start = time.perf_counter()
            view.triangles  # noqa: B018 (the mesh, computed once and shared by the writers)
            times.setdefault("film_mesh", []).append(time.perf_counter() - start)
            for writer in recorder.writers:
                start = time.perf_counter()
                writer.write_frame(frame, view)
                times.setdefault(type(writer).__name__, []).append(time.perf_counter() - start)
        recorder.close()
    return {key: statistics.median(value) for key, value in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--presets", nargs="*", help="default: every preset")
    parser.add_argument("--writers", metavar="PRESET", help="instead: each writer's cost per "
                        "frame on this preset")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    from lamella.scene import preset_names

    if args.writers:
        costs = writer_costs(args.writers, max(args.frames, 3))
        for key, seconds in costs.items():
            print(f"{key:20s} {seconds * 1e3:6.1f} ms a frame")
        write_report("bench_presets", args.out, writers={args.writers: costs})
        return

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
