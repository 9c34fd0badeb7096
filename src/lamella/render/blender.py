"""Realistic renders of a run's film through Blender Cycles (thin-film Principled BSDF).

Lamella's own Python prepares the geometry: per frame the film mesh (``lamella.mesh.run_mesh``:
``film_mesh`` at the support radius ``mesh_support_radius``, 3 sqrt(median particle area), m,
without floaters) with the per-vertex thickness in nm and the normals, and the frame's
droplets where the run has them (``frames/droplets_NNNNN.vtp``: centres and radii, m; rendered
as water spheres), written as ``.npz`` files with a JSON job into a
temporary folder; then ONE Blender process (``find_blender``) runs ``blender_scene.py`` on the
job and renders every frame (see that file for the scene: material, studio light, colour
management). Blender is optional and lives
outside lamella's environment: ``make blender-env`` installs the ``bpy`` module into its own
virtual environment ``.venv-blender`` (bpy pins its own numpy).

Outputs (default RUN_DIR/render_cycles): ``frame_NNNNN.png`` per frame and ``scene.blend``
(the last frame's mesh, the material, light, camera and render settings). Images and the
.blend are moved into place only after Blender succeeded.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from lamella.render.frames import (
    RenderError,
    check_camera,
    frame_array,
    frame_droplets,
    read_frame,
    run_camera,
    run_frames,
)
from lamella.render.interference import DEFAULT_EXPOSURE
from lamella.render.preview import DEFAULT_FILM_EXPOSURE, Camera, studio

__all__ = ["BACKDROP", "find_blender", "render_cycles", "render_meshes"]

ENV_VAR = "LAMELLA_BLENDER_PYTHON"
SCENE_SCRIPT = Path(__file__).with_name("blender_scene.py")
WROTE = "blender_scene.py: wrote "  # the scene script's line after each image
ENVIRONMENTS = ("studio", "lights", "uniform")  # the worlds of blender_scene.py
BACKDROP = 0.002  # studio backdrop radiance relative to the white light: 0.02 after exposure 10
STDERR_TAIL = 3000  # characters of Blender's stderr quoted in a RenderError
INSTALL_HINT = ("install Blender's Python module with `make blender-env` (bpy==5.0.1 in "
                ".venv-blender), or set LAMELLA_BLENDER_PYTHON to a python that can import "
                "bpy, or put a `blender` (4.2 or later) on PATH")


def venv_python(root: Path) -> Path:
    """The Python of the Blender environment ``.venv-blender`` under ``root``."""
    return root / ".venv-blender" / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _package_root() -> Path:
    """The folder that holds lamella's ``src`` (the repository of an editable install): where
    ``make blender-env`` puts ``.venv-blender``."""
    return Path(__file__).resolve().parents[3]


def _on_path(forbidden: Sequence[Path]) -> str | None:
    """``blender`` on PATH, searching only absolute PATH entries that are neither the current
    folder nor inside a ``forbidden`` folder (an empty or relative entry would mean the
    current folder)."""
    here = Path.cwd().resolve()
    folders = []
    for entry in os.environ.get("PATH", "").split(os.pathsep):
        if not entry or not os.path.isabs(entry):
            continue
        folder = Path(entry).resolve()
        if folder == here or any(folder.is_relative_to(f) for f in forbidden):
            continue
        folders.append(str(folder))
    found = shutil.which("blender", path=os.pathsep.join(folders)) if folders else None
    if found is None:
        return None
    resolved = Path(found).resolve()  # a link on PATH into a forbidden folder is refused too
    if resolved.parent == here or any(resolved.is_relative_to(f) for f in forbidden):
        return None
    return found


def find_blender(run_dir: str | os.PathLike[str] | None = None) -> list[str] | None:
    """The command prefix that runs a Python script with bpy, or None if there is none.

    In order: ``$LAMELLA_BLENDER_PYTHON`` (a python that can import bpy), the python of
    ``.venv-blender`` beside the installed package (``make blender-env``), then a ``blender``
    binary on PATH (``blender -b --python-exit-code 1 --python``). Never a program found in the
    current working folder or in ``run_dir``: no ``.venv-blender`` is looked for there, and
    empty, relative or current-folder PATH entries are skipped (a downloaded folder cannot
    make lamella run what it ships). The script path and ``-- JOB.json`` are appended by the
    caller. Nothing is started: a python is only checked to exist.
    """
    given = os.environ.get(ENV_VAR)
    if given and os.access(given, os.X_OK) and Path(given).is_file():
        return [str(Path(given).absolute())]
    forbidden = [] if run_dir is None else [Path(run_dir).resolve()]
    python = venv_python(_package_root())
    if (python.is_file() and os.access(python, os.X_OK)
            and not any(python.resolve().is_relative_to(f) for f in forbidden)):
        return [str(python)]
    blender = _on_path(forbidden)
    if blender:
        return [blender, "-b", "--python-exit-code", "1", "--python"]
    return None


def _camera_entry(camera: Camera, distance_hint: float) -> dict:
    """The job's camera: camera-to-world matrix (Blender camera axes), fov (deg), clip (m)."""
    eye, right, up, forward = camera.basis()
    matrix = np.eye(4)
    matrix[:3, 0], matrix[:3, 1], matrix[:3, 2], matrix[:3, 3] = right, up, -forward, eye
    reach = max(distance_hint, float(np.linalg.norm(np.subtract(camera.target, eye))), 1e-6)
    return {"matrix": matrix.tolist(), "fov_deg": float(camera.fov_deg),
            "position": [float(v) for v in camera.position],
            "target": [float(v) for v in camera.target],
            "clip": [reach * 1e-4, reach * 1e3]}


def _studio_entry(camera: Camera) -> dict:
    """The preview's studio for ``camera`` (``preview.studio``) as the job's JSON."""
    setting = studio(camera)
    direction, level, width = setting["glow"]
    return {"room": float(setting["room"]),
            "glow": [[float(v) for v in direction], float(level), float(width)],
            "lights": [[[float(v) for v in d], float(r), float(L)]
                       for d, r, L in setting["lights"]]}


def _oriented(points: np.ndarray, triangles: np.ndarray, normals: np.ndarray | None
              ) -> np.ndarray:
    """Triangles wound so that their geometric normals agree with the mean vertex normal."""
    if normals is None or len(triangles) == 0:
        return triangles
    a, b, c = (points[triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    mean = normals[triangles].sum(axis=1)
    flip = np.einsum("ij,ij->i", face, mean) < 0
    out = triangles.copy()
    out[flip] = out[flip][:, [0, 2, 1]]
    return out


def _write_mesh(path: Path, points, triangles, thickness_nm, normals=None) -> float:
    """One frame's ``.npz``; returns the mesh's bounding radius (m)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(triangles) == 0:
        raise RenderError(f"{path.stem}: the film mesh has no triangles")
    if triangles.min() < 0 or triangles.max() >= len(points):
        raise RenderError(f"{path.stem}: triangle indices outside the {len(points)} points")
    thickness = np.broadcast_to(np.asarray(thickness_nm, dtype=np.float64), (len(points),))
    arrays = {"points": points, "triangles": _oriented(points, triangles, normals),
              "thickness_nm": np.ascontiguousarray(thickness)}
    if normals is not None:
        arrays["normals"] = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    np.savez(path, **arrays)
    return 0.5 * float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def _run_job(work: Path, frames: list[dict], size: tuple[int, int], samples: int,
             blend: Path | None, environment: str, backdrop: float, exposure: float,
             denoise: bool, timeout: float | None, run_dir: Path | None = None,
             progress: Callable[[int, int], None] | None = None) -> None:
    """Write the job JSON in ``work`` and run Blender on it; RenderError on failure.
    ``progress(done, total)`` is called as each frame's image is written."""
    prefix = find_blender(run_dir)
    if prefix is None:
        hint = ""
        if os.environ.get(ENV_VAR):
            hint = f" ({ENV_VAR}={os.environ[ENV_VAR]} is not an executable file)"
        raise RenderError(f"no Blender found{hint}: {INSTALL_HINT}")
    width, height = (int(v) for v in size)
    if width < 4 or height < 4 or width * height > 64_000_000:
        raise RenderError(f"size {width}x{height}: allowed: 4x4 to 8000x8000 pixels")
    if int(samples) < 1:
        raise RenderError(f"samples {samples}: allowed: an integer >= 1")
    if environment not in ENVIRONMENTS:
        raise RenderError(f"environment {environment!r}: allowed: "
                          f"{', '.join(repr(e) for e in ENVIRONMENTS)}")
    job = {"size": [width, height], "samples": int(samples), "denoise": bool(denoise),
           "exposure": float(exposure), "thin_film_ior": 1.33, "threads": 0,
           "environment": {"kind": environment, "backdrop": float(backdrop)},
           "frames": frames, "blend": None if blend is None else str(blend)}
    job_file = work / "job.json"
    job_file.write_text(json.dumps(job, indent=1), encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    command = [*prefix, str(SCENE_SCRIPT), "--", str(job_file)]
    stdout: list[str] = []
    with open(work / "blender_stderr.txt", "w+", encoding="utf-8") as stderr:
        try:
            process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=stderr, text=True,
                                       env=env, cwd=work)
        except OSError as exc:
            raise RenderError(f"cannot start Blender ({' '.join(prefix)}): {exc}; "
                              f"{INSTALL_HINT}") from None
        expired = threading.Event()

        def stop() -> None:
            expired.set()
            process.kill()

        timer = None if timeout is None else threading.Timer(timeout, stop)
        if timer is not None:
            timer.start()
        try:
            written = 0
            for line in process.stdout:  # the scene script reports each frame it wrote
                stdout.append(line)
                if line.startswith(WROTE) and progress is not None:
                    written += 1
                    progress(written, len(frames))
            returncode = process.wait()
        finally:
            if timer is not None:
                timer.cancel()
            if process.poll() is None:  # interrupted (Ctrl-C): do not leave Blender running
                process.kill()
                process.wait()
        if expired.is_set():
            raise RenderError(f"Blender did not finish within {timeout} s ({' '.join(command)})")
        stderr.seek(0)
        errors = stderr.read()
    if returncode != 0:
        tail = (errors.strip() or "".join(stdout).strip())[-STDERR_TAIL:]
        raise RenderError(f"Blender failed (exit status {returncode}, "
                          f"{' '.join(command)}):\n{tail}")
    missing = [f["output"] for f in frames if not Path(f["output"]).is_file()]
    if missing:
        raise RenderError(f"Blender exited normally but wrote no {missing[0]}")


def _publish(work: Path, pairs: list[tuple[Path, Path]]) -> None:
    """Move finished files from the work folder to their places (same file system)."""
    for made, final in pairs:
        final.parent.mkdir(parents=True, exist_ok=True)
        os.replace(made, final)


def render_meshes(meshes: Sequence[tuple[np.ndarray, np.ndarray]],
                  thickness_nm: Sequence[float | np.ndarray], camera: Camera,
                  size: tuple[int, int], samples: int, out_png: str | os.PathLike[str], *,
                  normals: Sequence[np.ndarray | None] | None = None,
                  blend: str | os.PathLike[str] | None = None, environment: str = "studio",
                  backdrop: float = BACKDROP, exposure: float = DEFAULT_EXPOSURE,
                  denoise: bool = True, timeout: float | None = None) -> Path:
    """Render given meshes together as one image (one Blender process); returns ``out_png``.

    Args:
        meshes: (points (N, 3) in m, triangles (T, 3) vertex indices) per mesh.
        thickness_nm: per mesh a film thickness in nm, a scalar or one value per point.
        camera: the view (m, deg).
        size: (width, height) in pixels; samples: Cycles samples per pixel.
        out_png: the image to write.
        normals: None, or per mesh (N, 3) vertex normals (custom normals: smooth shading;
            triangles are wound to agree with them); used only if every mesh has them.
        blend: also save the scene as this .blend file.
        environment: "studio" (white light around a dark backdrop of radiance ``backdrop``
            relative to the light, the default), "lights" (the preview's studio,
            ``preview.studio``) or "uniform" (white everywhere: a non-absorbing film then shows
            no colour, R + T = 1); see ``blender_scene.py``.
        exposure: factor on the light (dimensionless), as ``film_color``'s exposure.
        denoise: Cycles' OpenImageDenoise (on by default; without it a film needs ~256
            samples, see ``blender_scene.py``).
        timeout: seconds before the Blender process is killed (None: no limit).

    Raises:
        RenderError: no Blender, bad input, or Blender failed (with the tail of its stderr).
    """
    check_camera(camera, "camera")
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    blend_path = None if blend is None else Path(blend)
    points, triangles, thickness, vertex_normals = [], [], [], []
    offset = 0
    for k, (p, t) in enumerate(meshes):
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        points.append(p)
        triangles.append(np.asarray(t, dtype=np.int64).reshape(-1, 3) + offset)
        thickness.append(np.broadcast_to(np.asarray(thickness_nm[k], dtype=float), (len(p),)))
        if normals is not None and normals[k] is not None:
            vertex_normals.append(np.asarray(normals[k], dtype=np.float64).reshape(-1, 3))
        offset += len(p)
    if not points:
        raise RenderError("render_meshes: no meshes")
    has_normals = len(vertex_normals) == len(points)  # all meshes have normals (else none)
    # absolute: Blender runs in the work folder, where a relative path would not resolve
    work = Path(tempfile.mkdtemp(prefix=".cycles-", dir=out.parent)).resolve()
    try:
        all_points = np.concatenate(points)
        radius = _write_mesh(work / "frame.npz", all_points, np.concatenate(triangles),
                             np.concatenate(thickness),
                             np.concatenate(vertex_normals) if has_normals else None)
        distance = float(np.linalg.norm(np.subtract(camera.position, all_points.mean(axis=0))))
        frames = [{"mesh": str(work / "frame.npz"), "output": str(work / "frame.png"),
                   "camera": _camera_entry(camera, distance + radius),
                   "studio": _studio_entry(camera)}]
        made_blend = None if blend_path is None else work / "scene.blend"
        _run_job(work, frames, size, samples, made_blend, environment, backdrop, exposure,
                 denoise, timeout)
        pairs = [(work / "frame.png", out)]
        if blend_path is not None:
            pairs.append((made_blend, blend_path))
        _publish(work, pairs)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def render_cycles(run_dir: str | os.PathLike[str], frames: Sequence[int] | None = None,
                  size: tuple[int, int] = (960, 540), samples: int = 32,
                  out_dir: str | os.PathLike[str] | None = None,
                  camera: Camera | str | None = None, *, environment: str = "lights",
                  backdrop: float = BACKDROP, exposure: float = DEFAULT_FILM_EXPOSURE,
                  denoise: bool = True, timeout: float | None = None,
                  progress: Callable[[int, int], None] | None = None) -> list[Path]:
    """Render frames of a run folder with Blender Cycles; returns the PNG paths.

    Args:
        run_dir: a run folder (``film.pvd`` or ``frames/frame_*.vtp``).
        frames: frame indices (0-based, in the run's frame order; repeats dropped), None for
            all.
        size: (width, height) in pixels; samples: Cycles samples per pixel.
        out_dir: default RUN_DIR/render_cycles; gets ``frame_NNNNN.png`` (NNNNN the frame
            index) and ``scene.blend`` (every rendered frame, keyframed: it plays the run).
        camera: a Camera (m, deg); None for the scene's render camera (run.json) or one
            fitted to the first rendered frame; or the strings of ``lamella render --camera``
            ("orbit": a turntable over the rendered frames, or "x,y,z" in m).
        environment, backdrop, exposure, denoise, timeout: as in ``render_meshes``; here the
            default is the soap-film look of the preview: ``"lights"`` (its studio, lights
            hidden from the camera) at exposure 1 (the film's physical reflectance).
        progress: called with (frames written, frames to write) as Blender writes each image.

    The film mesh of each frame is ``lamella.mesh.run_mesh`` (``film_mesh`` at 3 sqrt(median
    area), without floaters), as in the run folder's surface files;
    the thickness is the frames' ``thickness_nm`` (else ``thickness`` in m times 1e9). A
    frame's droplets (``frames/droplets_NNNNN.vtp``, where present) are drawn as spheres of
    their radii in a clear water material.

    Raises:
        RenderError: no Blender (with how to install it), a missing run or frame, a frame
            without triangles, or a Blender failure (with the tail of its stderr).
    """
    from lamella.mesh import run_mesh

    folder = Path(run_dir)
    entries = run_frames(folder)
    chosen = (list(range(len(entries))) if frames is None
              else list(dict.fromkeys(int(k) for k in frames)))  # in order, each once
    if not chosen:
        raise RenderError("frames: an empty selection")
    bad = [k for k in chosen if not 0 <= k < len(entries)]
    if bad:
        raise RenderError(f"frames: {bad[0]} is outside the run's frames 0 to "
                          f"{len(entries) - 1}")
    out = folder / "render_cycles" if out_dir is None else Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if find_blender(folder) is None:  # fail before the meshing work
        raise RenderError(f"no Blender found: {INSTALL_HINT}")
    # absolute: Blender runs in the work folder, where a relative path would not resolve
    work = Path(tempfile.mkdtemp(prefix=".cycles-", dir=out)).resolve()
    try:
        jobs, pairs, view, orbit = [], [], None, False
        for n, k in enumerate(chosen):
            positions, point_data, _ = read_frame(entries[k][1])
            normals = frame_array(entries[k][1], point_data, "normal", 3)
            areas = frame_array(entries[k][1], point_data, "area")
            if "thickness_nm" in point_data:
                thickness = frame_array(entries[k][1], point_data, "thickness_nm")
            elif "thickness" in point_data:
                thickness = 1e9 * frame_array(entries[k][1], point_data, "thickness")
            else:
                raise RenderError(f"{entries[k][1]}: the frame has no thickness attribute")
            try:
                triangles = np.asarray(run_mesh(positions, normals, areas))
            except ValueError as exc:
                raise RenderError(f"frame {k}: cannot mesh the film: {exc}") from None
            if view is None:
                if isinstance(camera, Camera):
                    view = check_camera(camera, "camera")
                else:
                    view, orbit = run_camera(folder, positions, camera)
            shot = view.orbit(2 * math.pi * n / len(chosen)) if orbit else view
            mesh = work / f"frame_{k:05d}.npz"
            try:
                size_m = _write_mesh(mesh, positions, triangles, thickness, normals)
            except RenderError as exc:
                raise RenderError(f"frame {k}: {exc}") from None
            centre = positions.mean(axis=0)
            distance = float(np.linalg.norm(np.subtract(shot.position, centre))) + size_m
            png = work / f"frame_{k:05d}.png"
            job = {"mesh": str(mesh), "output": str(png), "camera": _camera_entry(shot, distance),
                   "studio": _studio_entry(shot)}
            droplets = frame_droplets(entries[k][1], folder)
            if droplets is not None and len(droplets[0]):
                job["droplets"] = str(work / f"droplets_{k:05d}.npz")
                np.savez(job["droplets"], centres=droplets[0], radii=droplets[1])
            jobs.append(job)
            pairs.append((png, out / png.name))
        _run_job(work, jobs, size, samples, work / "scene.blend", environment, backdrop,
                 exposure, denoise, timeout, folder, progress)
        pairs.append((work / "scene.blend", out / "scene.blend"))
        _publish(work, pairs)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return [final for _, final in pairs[:-1]]


if __name__ == "__main__":  # pragma: no cover - manual use: python -m lamella.render.blender
    paths = render_cycles(sys.argv[1])
    print("\n".join(str(p) for p in paths))
