"""The ``lamella`` command line (also ``python -m lamella``).

Exit codes: 0 success, 2 bad input (scene, options, output folder, checkpoint), 1 a failure
during the run (the run went unstable, a file could not be written), 130 Ctrl-C (after writing a
checkpoint). Errors are one message without a traceback unless ``--debug`` is given.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class BadInput(Exception):
    """A usage error of the command line (exit 2)."""


def _overrides(pairs: list[str]) -> dict:
    from lamella.scene.load import parse_override

    return dict(parse_override(p) for p in pairs or ())


PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")
"""A scene name that can be a folder name: 1 to 100 letters, digits, '.', '_', '-', starting
with a letter or digit (no separator, no '..', no absolute path)."""


def _default_out(name: str) -> Path:
    """The default run folder ``runs/<scene name>``; BadInput unless the name is plain
    (``PLAIN_NAME``), so that it cannot point outside ``runs/``."""
    if not PLAIN_NAME.fullmatch(name):
        raise BadInput(f"scene.name {name!r}: the default run folder is runs/<scene.name>, so "
                       "the name must be plain: 1 to 100 letters, digits, '.', '_' or '-', "
                       "starting with a letter or digit (no '/', no '..'); rename the scene or "
                       "pass --out")
    return Path("runs") / name


def _run(args: argparse.Namespace) -> int:
    from lamella.runner import run
    from lamella.scene import load_scene

    if args.threads is not None:
        from lamella.backends.numba.threads import max_threads, set_threads

        if not 1 <= args.threads <= max_threads():
            raise BadInput(f"--threads {args.threads}: allowed 1 to {max_threads()}")
        set_threads(args.threads)
    if args.frames is not None and args.frames < 1:
        raise BadInput(f"--frames {args.frames}: allowed >= 1")
    scene = load_scene(args.scene, _overrides(args.set), args.quality)
    out = Path(args.out) if args.out else _default_out(scene.scene.name)
    again = f"{args.scene}" + (f" --quality {args.quality}" if args.quality != "default" else "")
    if not args.quiet:
        print(f"lamella: {scene.scene.name} -> {out}", file=sys.stderr)
    from lamella.runner import RunInterrupted, RunWriteError

    try:
        record = run(scene, out, args.frames, resume=args.resume, overwrite=args.overwrite,
                     quiet=args.quiet, diagnostics=args.diagnostics, scene_source=args.scene)
    except RunInterrupted as exc:
        if exc.checkpoint is None:
            print("\nlamella: interrupted before the first frame was complete; nothing new was "
                  "written", file=sys.stderr)
        else:
            print(f"\nlamella: interrupted; frames 0-{exc.frame} are complete and "
                  f"{exc.checkpoint} holds frame {exc.frame}; continue with: lamella run "
                  f"{again} --out {out} --resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    except RunWriteError as exc:
        if exc.frame is None:
            kept = "no frame of this run is complete"
        else:
            kept = (f"run.json lists frames 0-{exc.frame} and the last checkpoint holds frame "
                    f"{exc.checkpoint}; continue with --resume once there is room")
        print(f"lamella: cannot write: {exc}; {kept}", file=sys.stderr)
        return EXIT_FAILURE
    if not args.quiet:
        last = record["frames"][-1]
        print(f"lamella: {len(record['frames']) - 1} frames, t = {last['time']:.6g} s, "
              f"{last['steps']} steps; files in {out}: film.pvd (ParaView), film.usdc "
              "(Blender, Houdini), frames/, checkpoints/, run.json", file=sys.stderr)
    return EXIT_OK


def _scenes(args: argparse.Namespace) -> int:
    from lamella.io.atomic import atomic_write_text
    from lamella.scene import load_scene, preset_names
    from lamella.scene.load import preset_path

    if args.export:
        name, target = args.export
        source = preset_path(name, args.quality)  # SceneError (exit 2) naming the presets
        path = Path(target)
        if path.exists():
            raise BadInput(f"{path}: exists; --export writes a new file (remove it or choose "
                           "another name)")
        if not path.parent.is_dir():
            raise BadInput(f"{path}: the folder {path.parent} does not exist")
        atomic_write_text(path, source.read_text(encoding="utf-8"))
        print(f"lamella: preset {name!r} copied to {path}; run it with 'lamella run {path}'")
        return EXIT_OK
    rows = []
    for name in preset_names(args.quality):
        info = load_scene(name, quality=args.quality).scene
        rows.append({"name": name, "description": info.description, "status": info.status,
                     "paper_figure": info.paper_figure})
    if args.json:
        print(json.dumps(rows, indent=1))
        return EXIT_OK
    for row in rows:
        status = "" if row["status"] == "complete" else f" [{row['status']}]"
        print(f"{row['name']:32s} {row['description']}{status}")
    return EXIT_OK


def _schema(_: argparse.Namespace) -> int:
    from lamella.scene.schema import scene_model

    print(json.dumps(scene_model().model_json_schema(), indent=2))
    return EXIT_OK


def _validate(args: argparse.Namespace) -> int:
    from lamella.scene import load_scene
    from lamella.scene.builders import prepare_simulation

    # the checks of 'lamella run' before it starts: the particles are built, not stepped
    scene = load_scene(args.file, _overrides(args.set), args.quality)
    sim = prepare_simulation(scene)
    dt, bound = sim.stable_dt()
    print(f"{args.file}: valid scene {scene.scene.name!r} ({scene.geometry.kind}, "
          f"{sim.state.count} particles at spacing {scene.geometry.spacing} m, "
          f"{scene.output.frames} frames of {scene.output.frame_time} s; stable dt at t = 0 "
          f"{dt:.3g} s, the {bound} bound)")
    return EXIT_OK


def _info(args: argparse.Namespace) -> int:
    from lamella.io.runrecord import RunRecordError, read_run_record

    folder = Path(args.run_dir)
    if not folder.is_dir():
        raise BadInput(f"{folder}: no such run folder")
    try:
        record = read_run_record(folder / "run.json")
    except RunRecordError as exc:
        raise BadInput(f"{folder}: not a readable run folder: {exc}") from None
    frames = record["frames"]
    last = frames[-1] if frames else {}
    count = len(list((folder / "frames").glob("*.vtp")))
    layers = len(list((folder / "frames").glob("film_[0-9]*.usdc")))
    if args.json:
        print(json.dumps({
            "run_folder": str(folder), "scene": record["scene"]["scene"]["name"],
            "scene_source": record.get("scene_source", ""), "status": record["status"],
            "lamella_version": record["lamella_version"], "frames": len(frames),
            "last_frame": last.get("frame"), "time_s": last.get("time"),
            "steps": last.get("steps"), "particles": last.get("particle_count"),
            "checkpoints": record["checkpoints"], "vtp_files": count, "usd_layers": layers,
        }, indent=1))
        return EXIT_OK
    print(f"run folder {folder}")
    print(f"  scene        {record['scene']['scene']['name']} ({record.get('scene_source', '')})")
    print(f"  status       {record['status']}, lamella {record['lamella_version']}")
    print(f"  frames       {len(frames)} (0 to {last.get('frame')}), t = {last.get('time')} s, "
          f"{last.get('steps')} steps")
    print(f"  particles    {last.get('particle_count')}")
    print(f"  checkpoints  {record['checkpoints']}")
    print(f"  files        film.pvd, film.usdc, frames/*.vtp ({count}), frames/film_*.usdc "
          f"({layers}), run.json")
    return EXIT_OK


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise BadInput(f"--size {text!r}: allowed: WIDTHxHEIGHT in pixels, e.g. 960x540"
                       ) from None
    return width, height


def _image_progress(args: argparse.Namespace, what: str):
    """A ``progress(done, total)`` that prints images done, time spent and left to stderr
    (nothing with --quiet)."""
    start = time.perf_counter()

    def progress(done: int, total: int) -> None:
        if args.quiet:
            return
        elapsed = time.perf_counter() - start
        print(f"lamella render: {done}/{total} {what}, {elapsed:.0f} s, about "
              f"{elapsed / done * (total - done):.0f} s left", file=sys.stderr, flush=True)

    return progress


def _render(args: argparse.Namespace) -> int:
    if args.engine == "cycles":
        from lamella.render.blender import render_cycles
        from lamella.render.frames import RenderError, run_frames, select_frames

        if args.color_by or args.video:
            raise RenderError("--engine cycles: --color-by and --video are preview options")
        frames = select_frames(run_frames(Path(args.run_dir)), args.frames)
        paths = render_cycles(args.run_dir, frames, size=_size(args.size), samples=args.samples,
                              out_dir=args.out, camera=args.camera, exposure=args.exposure,
                              progress=_image_progress(args, "Cycles images"))
        print(f"lamella: {len(paths)} Cycles images and scene.blend in {paths[0].parent}")
        return EXIT_OK
    from lamella.render.frames import render_run

    paths = render_run(args.run_dir, args.frames, camera=args.camera, size=_size(args.size),
                       color_by=args.color_by, video=args.video, out_dir=args.out,
                       exposure=args.exposure, supersample=args.supersample,
                       progress=_image_progress(args, "images"))
    print(f"lamella: {len(paths)} images in {paths[0].parent}"
          + (f"; video {args.video}" if args.video else ""))
    return EXIT_OK


def _view(args: argparse.Namespace) -> int:
    from lamella.render.viewer import screenshot_run, view_run

    if args.screenshot:
        path = screenshot_run(args.run_dir, args.frame, args.screenshot, color_by=args.color_by,
                              size=_size(args.size))
        print(f"lamella: screenshot {path}")
    else:
        view_run(args.run_dir, color_by=args.color_by)
    return EXIT_OK


def _accuracy(_: argparse.Namespace) -> int:
    from lamella.accuracy import report

    print(report())
    return EXIT_OK


def _demo(args: argparse.Namespace) -> int:
    from lamella.accuracy import report
    from lamella.demo import run

    print(report())
    print()
    return run(out_dir=Path(args.out))


def _sweep(args: argparse.Namespace) -> int:
    if args.file == "plot":
        return _sweep_plot(args)
    from lamella.sweeps import sweep

    if args.folder is not None:
        raise BadInput(f"lamella sweep {args.file} {args.folder}: one sweep file; the run "
                       "folder goes in --out (or: lamella sweep plot DIR --x KEY --y SUMMARY)")
    if args.out is None:
        raise BadInput("lamella sweep FILE: --out DIR is required (the sweep's folder)")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers {args.workers}: allowed >= 1")
    if args.threads < 1:
        raise BadInput(f"--threads {args.threads}: allowed >= 1")
    try:
        result = sweep(args.file, args.out, cluster=args.cluster, workers=args.workers,
                       threads=args.threads, yes=args.yes, retry_failed=args.retry_failed,
                       quiet=args.quiet)
    except ValueError as exc:  # SweepError and --cluster errors
        raise BadInput(str(exc)) from None
    total = len(result.rows)
    if result.convergence is not None and not args.quiet:
        c = result.convergence
        print(f"lamella sweep: observed order of {c['summary']} against {c['key']}: "
              f"{c['observed_order']:.3g}", file=sys.stderr)
    if result.interrupted:
        print(f"lamella sweep: interrupted; {result.complete}/{total} cases complete; run the "
              "same command again to continue", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(f"lamella sweep: {result.complete}/{total} cases complete, {result.failed} "
              f"failed; table {Path(args.out) / 'results.csv'} and results.parquet",
              file=sys.stderr)
    return EXIT_FAILURE if result.failed else EXIT_OK


def _sweep_plot(args: argparse.Namespace) -> int:
    from lamella.sweeps.plot import plot_sweep

    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise BadInput("lamella sweep plot needs matplotlib: pip install 'lamella[sweep]'"
                       ) from None
    if args.folder is None or args.x is None or args.y is None:
        raise BadInput("lamella sweep plot DIR --x KEY --y SUMMARY: DIR, --x and --y are "
                       "required")
    try:
        paths = plot_sweep(args.folder, args.x, args.y, args.out)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    print(f"lamella: plot {paths[0]} and {paths[1]}")
    return EXIT_OK


QUALITIES = ("default", "paper")  # lamella.scene.load.QUALITIES, without importing the schema


def _add_quality(command: argparse.ArgumentParser) -> None:
    command.add_argument("--quality", choices=QUALITIES, default="default",
                         help="a preset's variant: 'paper' at the paper's particle count and "
                         "kind of initial conditions (hours; lamella scenes --quality paper "
                         "lists them)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with its subcommands."""
    from lamella import __version__

    parser = argparse.ArgumentParser(
        prog="lamella", description="Thin liquid films with codimensional SPH, in SI units.")
    parser.add_argument("--version", action="version", version=f"lamella {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = commands.add_parser("run", help="run a preset or a scene file into a run folder")
    run.add_argument("scene", help="a preset name (see 'lamella scenes') or a .toml file")
    run.add_argument("--frames", type=int, help="frames to write (default: the scene's)")
    run.add_argument("--out", help="run folder (default: runs/<scene name>)")
    run.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                     help="override a scene value, e.g. --set solver.courant=0.5")
    run.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    run.add_argument("--overwrite", action="store_true", help="replace a run in --out")
    run.add_argument("--threads", type=int, help="Numba threads")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--diagnostics", action="store_true", help="a diagnostics line per frame")
    _add_quality(run)
    run.set_defaults(handler=_run)

    scenes = commands.add_parser("scenes", help="list the presets, or copy one to a file")
    scenes.add_argument("--json", action="store_true", help="the list as JSON")
    scenes.add_argument("--export", nargs=2, metavar=("NAME", "FILE"),
                        help="copy preset NAME to a new scene file FILE to edit")
    _add_quality(scenes)
    scenes.set_defaults(handler=_scenes)
    commands.add_parser("schema", help="print the scene JSON Schema").set_defaults(
        handler=_schema)
    validate = commands.add_parser("validate", help="check a scene file")
    validate.add_argument("file")
    validate.add_argument("--set", action="append", metavar="KEY.PATH=VALUE")
    _add_quality(validate)
    validate.add_argument("--quiet", action="store_true", help="print nothing but errors")
    validate.set_defaults(handler=_validate, silenced=True)
    info = commands.add_parser("info", help="what a run folder holds")
    info.add_argument("run_dir")
    info.add_argument("--json", action="store_true", help="the summary as JSON")
    info.set_defaults(handler=_info)
    render = commands.add_parser("render", help="preview images and a video of a run folder")
    render.add_argument("run_dir")
    render.add_argument("--frames", help="N or A:B (default: all)")
    render.add_argument("--camera", help="'orbit' (turntable) or x,y,z in m (default: the "
                        "scene's camera, else one that fits the film)")
    render.add_argument("--size", default="960x540", help="WIDTHxHEIGHT (default 960x540)")
    render.add_argument("--color-by", help="an attribute of the frames (default: interference)")
    render.add_argument("--video", help="also write this .mp4 or .gif")
    render.add_argument("--out", help="image folder (default: RUN_DIR/render, or "
                        "RUN_DIR/render_cycles)")
    render.add_argument("--engine", choices=("preview", "cycles"), default="preview",
                        help="preview (headless splats) or cycles (Blender, make blender-env)")
    render.add_argument("--samples", type=int, default=32, help="Cycles samples per pixel")
    render.add_argument("--exposure", type=float, default=1.0,
                        help="factor on the linear light (default 1: the film's physical "
                        "reflectance of the studio)")
    render.add_argument("--supersample", type=int, default=1,
                        help="preview: render at N x the size and average (anti-aliasing; "
                        "1-4, default 1)")
    render.add_argument("--quiet", action="store_true", help="no progress output")
    render.set_defaults(handler=_render)
    view = commands.add_parser("view", help="an interactive viewer of a run folder (Polyscope)")
    view.add_argument("run_dir")
    view.add_argument("--color-by", help="an attribute of the frames (default: interference)")
    view.add_argument("--screenshot", help="write a PNG of --frame headlessly instead")
    view.add_argument("--frame", type=int, default=0, help="frame of the screenshot")
    view.add_argument("--size", default="800x600", help="screenshot WIDTHxHEIGHT")
    view.add_argument("--quiet", action="store_true", help="print nothing but errors")
    view.set_defaults(handler=_view, silenced=True)
    sweep = commands.add_parser(
        "sweep", help="run a sweep file's cases into a folder (or: sweep plot DIR)",
        description="lamella sweep FILE --out DIR runs every case of the sweep file; run it "
        "again to resume. lamella sweep plot DIR --x KEY --y SUMMARY plots a result.")
    sweep.add_argument("file", help="a sweep file (.toml), or 'plot'")
    sweep.add_argument("folder", nargs="?", help="plot: the sweep folder")
    sweep.add_argument("--out", help="the sweep folder (plot: the image path without suffix)")
    sweep.add_argument("--cluster", metavar="ADDRESS",
                       help="a Dask scheduler, e.g. tcp://host:8786 (default: this machine)")
    sweep.add_argument("--workers", type=int, help="cases at once (default: one per core)")
    sweep.add_argument("--threads", type=int, default=1, help="Numba threads per case "
                       "(default 1)")
    sweep.add_argument("--yes", action="store_true", help="allow more than "
                       "lamella.sweeps.MAX_CASES (100) cases")
    sweep.add_argument("--retry-failed", action="store_true",
                       help="start failed cases again (default: kept as failed)")
    sweep.add_argument("--quiet", action="store_true", help="no progress output")
    sweep.add_argument("--x", help="plot: the varied key on the x axis")
    sweep.add_argument("--y", help="plot: the summary on the y axis")
    sweep.set_defaults(handler=_sweep)
    commands.add_parser(
        "accuracy", help="measure every surface operator on a sphere and a plane"
    ).set_defaults(handler=_accuracy)
    demo = commands.add_parser(
        "demo", help="the accuracy report, then the oscillating bubble into a run folder")
    demo.add_argument("--out", default="runs/demo", help="run folder (default: runs/demo)")
    demo.add_argument("--quiet", action="store_true", help="print nothing but errors")
    demo.set_defaults(handler=_demo, silenced=True)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from lamella.io.runrecord import RunRecordError
    from lamella.render.frames import RenderError
    from lamella.runner import CheckpointError, RunFolderError
    from lamella.scene.load import SceneError
    from lamella.solver import SimulationError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, "silenced", False) and args.quiet:  # the command's report unprinted
            with open(os.devnull, "w") as devnull, contextlib.redirect_stdout(devnull):
                return int(args.handler(args))
        return int(args.handler(args))
    except (BadInput, SceneError, RunFolderError, RunRecordError, CheckpointError,
            RenderError) as exc:
        if args.debug:
            raise
        print(f"lamella: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationError as exc:
        if args.debug:
            raise
        print(f"lamella: the run failed: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except BrokenPipeError:  # the reader of our output went away (``lamella schema | head``)
        sys.stdout = open(os.devnull, "w")  # Python's advice: no error at exit
        return EXIT_FAILURE
    except OSError as exc:
        if args.debug:
            raise
        print(f"lamella: cannot write: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("\nlamella: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
