"""``lamella render RUN_DIR``: preview images (and a video) of a run folder's frames, with the
droplets of each frame (``frames/droplets_NNNNN.vtp`` beside ``frame_NNNNN.vtp``) where the run
has them (older runs have none).

The renderers read only files inside the run folder: a ``film.pvd`` entry (or a link) that
leads outside it is refused. A frame file that cannot be read (truncated, damaged), a frame
whose positions are not finite, and a camera that is not finite (``--camera``, or the scene's
``[render]`` camera in ``run.json``) are ``RenderError``: one line, no traceback."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lamella.io.atomic import atomic_path
from lamella.io.vtk import read_droplets_vtp, read_pvd, read_vtp
from lamella.render.preview import (
    DEFAULT_FILM_EXPOSURE,
    Camera,
    colorize,
    render_film,
    render_splats,
)

__all__ = ["RenderError", "check_camera", "frame_array", "frame_droplets", "inside_run",
           "interference_colors", "preview", "read_frame", "render_run", "run_frames",
           "scene_render"]

LUT_ANGLES = 24  # view-angle samples of the interference colour table, 0 to 89 degrees
LUT_STEP = 2e-9  # thickness step of the table, m


class RenderError(ValueError):
    """A render that cannot be made: no frames, a bad range, an unknown attribute, an empty
    view."""


@dataclass
class _Lut:
    thickness_step: float
    angles: np.ndarray
    rgb: np.ndarray  # (S, A, 3)


_LUTS: dict[float, _Lut] = {}


def _lut(max_thickness: float) -> _Lut:
    from lamella.render.interference import film_color

    top = max(3e-6, math.ceil(max_thickness / 1e-6) * 1e-6)
    if top not in _LUTS:
        thickness = np.arange(0.0, top + LUT_STEP, LUT_STEP)
        angles = np.linspace(0.0, math.radians(89.0), LUT_ANGLES)
        rgb = np.stack([film_color(thickness, angle) for angle in angles], axis=1)
        _LUTS[top] = _Lut(LUT_STEP, angles, rgb)
    return _LUTS[top]


def interference_colors(thickness: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """sRGB (N, 3) of films of ``thickness`` (m) seen at ``angles`` (rad) from their normals,
    bilinear in a table of ``film_color`` (2 nm x 3.9 degree steps)."""
    lut = _lut(float(np.max(thickness)) if thickness.size else 0.0)
    x = np.clip(thickness / lut.thickness_step, 0, lut.rgb.shape[0] - 1.000001)
    y = np.clip(angles / lut.angles[-1] * (len(lut.angles) - 1), 0, len(lut.angles) - 1.000001)
    i, j = x.astype(int), y.astype(int)
    fx, fy = (x - i)[:, None], (y - j)[:, None]
    return ((1 - fx) * (1 - fy) * lut.rgb[i, j] + fx * (1 - fy) * lut.rgb[i + 1, j]
            + (1 - fx) * fy * lut.rgb[i, j + 1] + fx * fy * lut.rgb[i + 1, j + 1])


def inside_run(run_dir: Path, path: Path, what: str) -> Path:
    """``path`` resolved (links followed), if it lies inside the run folder ``run_dir``; else
    RenderError naming ``what`` (a renderer reads nothing outside the run folder)."""
    root = Path(run_dir).resolve()
    resolved = Path(path).resolve()
    if not resolved.is_relative_to(root):
        raise RenderError(f"{what}: {path} is outside the run folder {run_dir}; a run folder's "
                          "files must lie inside it")
    return resolved


def run_frames(run_dir: Path) -> list[tuple[float, Path]]:
    """The run folder's frames: (time in s, or NaN without ``film.pvd``; the frame file) from
    ``film.pvd``, else ``frames/frame_*.vtp``. RenderError for a missing folder, no frames, an
    unreadable ``film.pvd`` or an entry outside the run folder."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RenderError(f"{run_dir}: no such run folder")
    pvd = run_dir / "film.pvd"
    if pvd.exists():
        try:
            listed = read_pvd(inside_run(run_dir, pvd, "film.pvd"))
        except (OSError, ValueError) as exc:
            raise RenderError(f"{pvd}: cannot read the frame list: {exc}") from None
        entries = [(t, run_dir / f) for t, f in listed]
    else:
        entries = [(math.nan, p) for p in sorted((run_dir / "frames").glob("frame_*.vtp"))]
    if not entries:
        raise RenderError(f"{run_dir}: the run folder has no frames")
    for k, (_, path) in enumerate(entries):
        inside_run(run_dir, path, f"frame {k}")
    return entries


def read_frame(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict]:
    """``read_vtp`` of a frame file, with finite positions; RenderError (one line naming the
    file) when it cannot be read (missing, truncated, damaged) or a position is not finite."""
    try:
        positions, point_data, field_data = read_vtp(path)
    except (OSError, ValueError) as exc:
        raise RenderError(f"{path}: cannot read the frame: {exc}") from None
    if not np.all(np.isfinite(positions)):
        row = int(np.flatnonzero(~np.isfinite(positions).all(axis=1))[0])
        raise RenderError(f"{path}: position {row} is not finite ({positions[row]})")
    for name, values in point_data.items():
        if values.shape[:1] != (len(positions),):
            raise RenderError(f"{path}: point data {name!r} has {values.shape[0]} rows for "
                              f"{len(positions)} points")
    return positions, point_data, field_data


def frame_array(path: Path, point_data: dict[str, np.ndarray], name: str,
                columns: int = 0) -> np.ndarray:
    """Point data ``name`` of the frame at ``path`` as float64 (N,) or (N, ``columns``), finite;
    RenderError if the frame lacks it or it is not so."""
    if name not in point_data:
        raise RenderError(f"{path}: the frame has no {name!r} attribute")
    values = np.asarray(point_data[name], dtype=np.float64)
    if columns:
        values = values.reshape(len(values), -1)
        if values.shape[1] != columns:
            raise RenderError(f"{path}: {name!r} has {values.shape[1]} components, not "
                              f"{columns}")
    elif values.ndim != 1:
        raise RenderError(f"{path}: {name!r} has {values.shape[1]} components, not 1")
    if not np.all(np.isfinite(values)):
        raise RenderError(f"{path}: {name!r} is not finite everywhere")
    return values


def check_camera(camera: Camera, where: str) -> Camera:
    """``camera`` if its position, target and up are finite 3-vectors, the position is not the
    target and the field of view is in (0, 180) degrees; else RenderError naming ``where``."""
    try:
        vectors = [np.asarray(v, dtype=np.float64)
                   for v in (camera.position, camera.target, camera.up)]
        fov = float(camera.fov_deg)
    except (TypeError, ValueError):
        raise RenderError(f"{where}: the camera is not made of numbers") from None
    for name, vector in zip(("position", "target", "up"), vectors, strict=True):
        if vector.shape != (3,) or not np.all(np.isfinite(vector)):
            raise RenderError(f"{where}: camera {name} {tuple(vector.ravel())} is not three "
                              "finite numbers (m)")
    if np.array_equal(vectors[0], vectors[1]):
        raise RenderError(f"{where}: the camera position is its target; allowed: distinct "
                          "points")
    if not np.any(vectors[2]):
        raise RenderError(f"{where}: the camera's up direction is zero")
    if not 0.0 < fov < 180.0:
        raise RenderError(f"{where}: field of view {fov} degrees; allowed: 0 to 180")
    return camera


def scene_render(run_dir: Path) -> dict:
    """The scene's ``[render]`` table from the run folder's ``run.json`` ({} without one);
    RenderError when ``run.json`` is there but damaged."""
    from lamella.io.runrecord import RunRecordError, read_run_record

    path = Path(run_dir) / "run.json"
    if not path.exists():
        return {}
    try:
        record = read_run_record(inside_run(Path(run_dir), path, "run.json"))
    except RunRecordError as exc:
        raise RenderError(f"cannot read the scene's camera: {exc}; pass --camera") from None
    render = record["scene"].get("render", {})
    return render if isinstance(render, dict) else {}


def frame_droplets(frame_path: Path, run_dir: Path | None = None
                   ) -> tuple[np.ndarray, np.ndarray] | None:
    """The droplets of the frame at ``frame_path`` (``.../frame_NNNNN.vtp``): centres (M, 3) and
    radii (M,) in m from ``droplets_NNNNN.vtp`` beside it, or None if there is no such file (a
    run written before droplets). RenderError if the file is not a droplets file, cannot be
    read, or (given ``run_dir``) lies outside the run folder."""
    path = Path(frame_path)
    drops = path.with_name(path.name.replace("frame_", "droplets_", 1))
    if drops == path or not drops.is_file():
        return None
    if run_dir is not None:
        inside_run(run_dir, drops, "droplets file")
    try:
        centres, radii = read_droplets_vtp(drops)
    except (OSError, ValueError) as exc:
        raise RenderError(f"{drops}: cannot read the droplets: {exc}") from None
    if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(radii))):
        raise RenderError(f"{drops}: droplet centres or radii are not finite")
    return centres, radii


def select_frames(entries: list, frames: str | None) -> list[int]:
    count = len(entries)
    if not frames:
        return list(range(count))
    try:
        if ":" in frames:
            a, b = frames.split(":", 1)
            first = int(a) if a else 0
            last = int(b) if b else count - 1
        else:
            first = last = int(frames)
    except ValueError:
        raise RenderError(f"--frames {frames!r}: allowed: N or A:B (frame numbers)") from None
    if not (0 <= first <= last < count):
        raise RenderError(f"--frames {frames!r}: outside the run's frames 0 to {count - 1}")
    return list(range(first, last + 1))


def run_camera(run_dir: Path, positions: np.ndarray, camera: str | None) -> tuple[Camera, bool]:
    """The camera and whether it orbits. ``camera``: None (the scene's, else fitted), "orbit",
    or "x,y,z" (a position, m, looking at the points' centre). RenderError for a camera that is
    not finite or a damaged ``run.json``."""
    centre = 0.5 * (positions.min(axis=0) + positions.max(axis=0))
    if camera and camera != "orbit":
        try:
            position = tuple(float(v) for v in camera.split(","))
            if len(position) != 3:
                raise ValueError
        except ValueError:
            raise RenderError(f"--camera {camera!r}: allowed: 'orbit' or x,y,z in m") from None
        return check_camera(Camera(position, tuple(centre)), f"--camera {camera!r}"), False
    render = scene_render(run_dir)
    fitted = Camera.fit(positions)
    if render.get("camera_position"):
        where = f"{run_dir / 'run.json'}: scene.render"
        target = render.get("camera_target") or fitted.target
        try:
            fitted = Camera(tuple(render["camera_position"]), tuple(target))
        except TypeError:
            raise RenderError(f"{where}: camera_position and camera_target must be lists of "
                              "three numbers") from None
        check_camera(fitted, where)
    return fitted, camera == "orbit" or render.get("camera_motion") == "orbit"


def _colorbar(image: np.ndarray, name: str, lo: float, hi: float) -> np.ndarray:
    from PIL import Image, ImageDraw

    height, width = image.shape[:2]
    bar = np.linspace(1.0, 0.0, int(0.6 * height))
    colors, _, _ = colorize(bar, 0.0, 1.0)
    top, left = int(0.2 * height), width - 40
    image = image.copy()
    image[top:top + bar.size, left:left + 14] = colors[:, None, :]
    pil = Image.fromarray((image * 255).astype(np.uint8))
    draw = ImageDraw.Draw(pil)
    draw.text((left - 80, top - 16), f"{name}", fill=(230, 230, 230))
    draw.text((left - 70, top), f"{hi:.4g}", fill=(230, 230, 230))
    draw.text((left - 70, top + bar.size - 10), f"{lo:.4g}", fill=(230, 230, 230))
    return np.asarray(pil, dtype=np.float64) / 255.0


def render_run(run_dir: str | Path, frames: str | None = None, *, camera: str | None = None,
               size: tuple[int, int] = (960, 540), color_by: str | None = None,
               video: str | Path | None = None, out_dir: str | Path | None = None,
               fps: float = 25.0, exposure: float = DEFAULT_FILM_EXPOSURE,
               supersample: int = 1, progress=None) -> list[Path]:
    """Render frames of a run folder to PNG files (``out_dir``, default RUN_DIR/render) and,
    with ``video`` (.mp4 or .gif), a video; returns the image paths.

    ``color_by``: None for the soap-film look (``preview.render_film``: transparent film,
    interference in reflection of a studio, ``exposure`` and ``supersample`` its settings), or
    the name of a per-particle attribute of the frames (opaque splats and a colour bar).
    ``progress(done, total)`` is called after each image. RenderError for a missing run, no
    frames, a range outside the run, an unknown attribute, a bad exposure or supersampling or a
    view that shows nothing; no partial video is left behind.
    """
    from PIL import Image

    folder = Path(run_dir)
    entries = run_frames(folder)
    chosen = select_frames(entries, frames)
    width, height = size
    if width < 16 or height < 16 or width * height > 64_000_000:
        raise RenderError(f"--size {width}x{height}: allowed: 16x16 to 8000x8000 pixels")
    if not (isinstance(exposure, (int, float)) and math.isfinite(exposure) and exposure > 0):
        raise RenderError(f"--exposure {exposure!r}: allowed: a finite value > 0")
    if not (isinstance(supersample, int) and 1 <= supersample <= 4):
        raise RenderError(f"--supersample {supersample!r}: allowed: 1, 2, 3 or 4")
    if video is not None and Path(video).suffix.lower() not in (".mp4", ".gif"):
        raise RenderError(f"--video {video}: allowed: a .mp4 or .gif file")
    data = [read_frame(entries[k][1]) for k in chosen]
    if color_by is not None:
        missing = [d for d in data if color_by not in d[1]]
        if missing:
            names = ", ".join(sorted(data[0][1]))
            raise RenderError(f"--color-by {color_by!r}: not an attribute of the frames; "
                              f"allowed: {names}")
        values = np.concatenate([d[1][color_by].reshape(len(d[0]), -1) for d in data])
        magnitude = np.linalg.norm(values, axis=1) if values.shape[1] > 1 else values[:, 0]
        lo, hi = float(magnitude.min()), float(magnitude.max())
    cam, orbit = run_camera(folder, data[0][0], camera)
    out = folder / "render" if out_dir is None else Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    images, paths = [], []
    for n, (k, (positions, point_data, _)) in enumerate(zip(chosen, data, strict=True)):
        view = cam.orbit(2 * math.pi * n / len(chosen)) if orbit else cam
        normals = frame_array(entries[k][1], point_data, "normal", 3)
        areas = frame_array(entries[k][1], point_data, "area")
        drops = frame_droplets(entries[k][1], folder)
        if color_by is None:
            image, hits = render_film(positions, normals, areas,
                                      frame_array(entries[k][1], point_data, "thickness"), view,
                                      width, height, exposure, droplets=drops,
                                      supersample=supersample)
        else:
            column = point_data[color_by].reshape(len(positions), -1)
            shown = np.linalg.norm(column, axis=1) if column.shape[1] > 1 else column[:, 0]
            rgb, _, _ = colorize(shown, lo, hi)
            image, hits = render_splats(positions, normals, areas, rgb, view, width, height,
                                        droplets=drops)
        if hits == 0:
            raise RenderError(f"frame {k}: the camera sees no particle (camera at "
                              f"{view.position} looking at {view.target})")
        if color_by is not None:
            image = _colorbar(image, color_by, lo, hi)
        pixels = (image * 255 + 0.5).astype(np.uint8)
        path = out / f"frame_{k:05d}.png"
        with atomic_path(path, suffix=".png") as tmp:
            Image.fromarray(pixels).save(tmp)
        paths.append(path)
        images.append(pixels)
        if progress is not None:
            progress(n + 1, len(chosen))
    if video is not None:
        write_video(Path(video), images, fps)
    return paths


def preview(source, frame: int | None = None, size: tuple[int, int] = (640, 360),
            camera: str | None = None, exposure: float = DEFAULT_FILM_EXPOSURE):
    """A preview image (a PIL image, shown inline by Jupyter) in the soap-film look of a
    ``Simulation``'s current state or of a run folder's ``frame`` (default: its last), with the
    droplets; ``camera`` as ``render_run``'s (a run folder's scene camera, else fitted)."""
    from PIL import Image

    from lamella.solver import Simulation

    width, height = size
    if isinstance(source, Simulation):
        film, ws, drops = source.state, source.workspace, source.droplets
        positions, normals, areas, thickness = film.positions, ws.normals, ws.areas, \
            ws.thickness
        droplets = (drops.positions, drops.radii) if drops.count else None
        view = Camera.fit(positions) if camera in (None, "orbit") else run_camera(
            Path("."), positions, camera)[0]
    else:
        folder = Path(source)
        entries = run_frames(folder)
        k = len(entries) - 1 if frame is None else select_frames(entries, str(frame))[0]
        positions, point_data, _ = read_frame(entries[k][1])
        normals = frame_array(entries[k][1], point_data, "normal", 3)
        areas = frame_array(entries[k][1], point_data, "area")
        thickness = frame_array(entries[k][1], point_data, "thickness")
        droplets = frame_droplets(entries[k][1], folder)
        view = run_camera(folder, positions, camera)[0]
    image, _ = render_film(positions, normals, areas, thickness, view, width, height, exposure,
                           droplets=droplets)
    return Image.fromarray((image * 255 + 0.5).astype(np.uint8))


def write_video(path: Path, images: list[np.ndarray], fps: float) -> None:
    """An .mp4 (H.264 through imageio-ffmpeg) or .gif of the images, written to a temporary
    name and renamed: a failure leaves no partial video."""
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, suffix=path.suffix) as tmp:
        if path.suffix.lower() == ".gif":
            imageio.mimsave(tmp, images, duration=1.0 / fps, loop=0)
        else:
            even = [im[: im.shape[0] // 2 * 2, : im.shape[1] // 2 * 2] for im in images]
            with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7,
                                    macro_block_size=2, format="FFMPEG") as writer:
                for im in even:
                    writer.append_data(im)
    os.utime(path)
