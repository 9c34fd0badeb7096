"""An interactive viewer of a run folder (Polyscope), and the same scene rendered headlessly.

``view_run(RUN_DIR)`` opens a window with the film as a point cloud (one sphere per particle,
radius ``0.6 sqrt(area)``), a frame slider and a choice of colouring: the interference colour
of the film (per particle, at the angle between its normal and its line of sight to the camera,
recomputed whenever the camera moves) or any per-particle attribute of the frames as a
Polyscope scalar quantity with a colour map (vectors by their magnitude, integer attributes
such as ``kind`` as categories). The frame's droplets (``droplets_NNNNN.vtp``), when there are
any, are a second point cloud of shaded spheres of their radii.

``screenshot_run(RUN_DIR, frame, PATH)`` draws the same scene offscreen (OpenGL through EGL:
no display, no GPU needed; Mesa's software rasteriser does) and writes a PNG, for tests and
docs. The camera is the scene's ``[render]`` camera when ``run.json`` has one, else the one
that ``lamella render`` fits to the first frame.

Frames are read lazily, when shown, and the most recent ones are kept in memory. Polyscope
holds one global scene per process: a process that took a headless screenshot cannot open a
window afterwards (start a new process for that).

Controls of the window (the "lamella" panel, bottom right, beside Polyscope's own panels):

- frame slider, ``<`` / ``>`` buttons, Left / Right arrow keys: scrub and step frames
  (Home / End: first / last frame);
- ``Play`` (Space key), ``fps``, ``Loop``: play the frames;
- ``colour by``: interference colour or an attribute of the frames;
- ``Range over all frames``: one colour-map range for every frame (reads all the frames once)
  instead of each frame's own range;
- ``Home view``: back to the scene's camera (a little farther back than in screenshots);
- the mouse (Polyscope's turntable navigation about +z): left drag turns, right drag pans, the
  wheel zooms; Polyscope's panels change the point radius, material, colour map and range,
  the background, take screenshots, etc.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from lamella.io.atomic import atomic_path
from lamella.render.frames import (
    RenderError,
    check_camera,
    frame_droplets,
    interference_colors,
    read_frame,
    run_frames,
    scene_render,
)
from lamella.render.preview import AMBIENT, BACKGROUND, DROPLET_COLOR, Camera

__all__ = ["INTERFERENCE", "screenshot_run", "view_run"]

INTERFERENCE = "interference colour"
"""The name of the interference colouring in the viewer's ``colour by`` choice."""

RADIUS_SCALE = 0.6  # sphere radius per sqrt(particle area): neighbouring spheres overlap
WINDOW_PULLBACK = 1.4  # the window's home camera, this much farther than the screenshots'
CACHED_FRAMES = 16  # frames kept in memory by the viewer
FILM = "film"  # the point cloud's name in Polyscope
DROPLETS = "droplets"  # the droplets' point cloud (spheres of their radius)
SYSTEM_PACKAGES = "libx11-6 libegl1 libegl-mesa0 libgl1-mesa-dri"
"""Debian / Ubuntu packages that give Polyscope an OpenGL 3.3 context without a GPU (Mesa)."""


# ----------------------------------------------------------------------------------------------
# the run folder


@dataclass(frozen=True)
class _Frame:
    """One frame: positions (N, 3) in m and per-particle arrays by name."""

    time: float
    positions: np.ndarray
    data: dict[str, np.ndarray]
    droplets: tuple[np.ndarray, np.ndarray] | None = None  # centres (M, 3), radii (M,), m


class _Run:
    """The frames of a run folder, read when first asked for; keeps the latest few."""

    def __init__(self, run_dir: str | os.PathLike[str]) -> None:
        self.folder = Path(run_dir)
        self.entries = [(float(t), p) for t, p in run_frames(self.folder)]  # inside the folder
        self._cache: OrderedDict[int, _Frame] = OrderedDict()
        self._ranges: dict[str, tuple[float, float]] = {}

    def __len__(self) -> int:
        return len(self.entries)

    def check_index(self, frame: int) -> int:
        """``frame`` as an int, else RenderError naming the run's frames."""
        if isinstance(frame, bool) or not isinstance(frame, int | np.integer):
            raise RenderError(f"frame {frame!r}: allowed: a frame number, 0 to {len(self) - 1}")
        if not 0 <= frame < len(self):
            raise RenderError(f"frame {frame}: outside the run's frames 0 to {len(self) - 1}")
        return int(frame)

    def frame(self, index: int) -> _Frame:
        """Frame ``index`` (read from its .vtp file unless cached)."""
        index = self.check_index(index)
        if index in self._cache:
            self._cache.move_to_end(index)
            return self._cache[index]
        time_s, path = self.entries[index]
        positions, point_data, field_data = read_frame(path)
        if math.isnan(time_s) and isinstance(field_data.get("time"), int | float):
            time_s = float(field_data["time"])
        count = len(positions)
        data = {name: np.asarray(values) for name, values in point_data.items()
                if np.asarray(values).shape[:1] == (count,)
                and np.asarray(values).dtype.kind in "fiub"}
        frame = _Frame(time_s, np.asarray(positions, dtype=np.float64), data,
                       frame_droplets(path, self.folder))
        self._cache[index] = frame
        while len(self._cache) > CACHED_FRAMES:
            self._cache.popitem(last=False)
        return frame

    def attributes(self) -> list[str]:
        """The per-particle attributes of the first frame, sorted."""
        return sorted(self.frame(0).data)

    def value_range(self, name: str) -> tuple[float, float]:
        """The range of attribute ``name`` (magnitude for vectors) over all the frames."""
        if name not in self._ranges:
            lo, hi = math.inf, -math.inf
            for k in range(len(self)):
                frame = self.frame(k)
                if name in frame.data and len(frame.positions):
                    values = _scalar(frame, name)[0]
                    lo, hi = min(lo, float(values.min())), max(hi, float(values.max()))
            self._ranges[name] = (lo, hi) if lo <= hi else (0.0, 1.0)
        return self._ranges[name]

    def home_camera(self) -> Camera:
        """The scene's ``[render]`` camera from run.json, else one fitted to frame 0."""
        positions = self.frame(0).positions
        fitted = Camera.fit(positions) if len(positions) else Camera((0.1, -0.16, 0.09),
                                                                     (0.0, 0.0, 0.0))
        render = scene_render(self.folder)
        if not render.get("camera_position"):
            return fitted
        where = f"{self.folder / 'run.json'}: scene.render"
        target = render.get("camera_target") or fitted.target
        try:
            camera = Camera(tuple(render["camera_position"]), tuple(target))
        except TypeError:
            raise RenderError(f"{where}: camera_position and camera_target must be lists of "
                              "three numbers") from None
        return check_camera(camera, where)


def _check_attribute(run: _Run, frame: _Frame, color_by: str | None, index: int) -> None:
    if color_by is None or color_by == INTERFERENCE:
        return
    if color_by not in frame.data:
        names = ", ".join(sorted(frame.data)) or "none"
        raise RenderError(f"color_by {color_by!r}: not an attribute of frame {index} of "
                          f"{run.folder}; allowed: None (interference colour), {names}")


def _scalar(frame: _Frame, name: str) -> tuple[np.ndarray, str, str]:
    """The values (N,) shown for attribute ``name``, the quantity's label and its Polyscope
    data type: vectors by their magnitude, integer attributes as categories."""
    values = frame.data[name]
    column = values.reshape(len(frame.positions), -1)
    if column.shape[1] > 1:
        return np.linalg.norm(column, axis=1), f"|{name}|", "magnitude"
    if values.dtype.kind in "iub":
        return column[:, 0].astype(np.float64), name, "categorical"
    return column[:, 0].astype(np.float64), name, "standard"


def _view_angles(positions: np.ndarray, normals: np.ndarray, eye: np.ndarray | None,
                 look_dir: np.ndarray | None) -> np.ndarray:
    """Angles (rad) between the normals and the lines of sight: from ``eye`` (perspective), or
    along ``look_dir`` (orthographic), or 0 (normal incidence) when neither is known."""
    if eye is None and look_dir is None:
        return np.zeros(len(positions))
    if eye is not None:
        sight = positions - eye
        sight /= np.maximum(np.linalg.norm(sight, axis=1), 1e-300)[:, None]
    else:
        sight = np.broadcast_to(look_dir / np.linalg.norm(look_dir), positions.shape)
    cosine = np.abs(np.einsum("ij,ij->i", sight, normals))
    return np.arccos(np.clip(cosine, 0.0, 1.0))


def _film_colors(frame: _Frame, eye: np.ndarray | None,
                 look_dir: np.ndarray | None = None) -> np.ndarray:
    """sRGB (N, 3) interference colours of the frame seen from the camera, as in
    ``lamella render`` (with its small ambient term, so that a black film still shows)."""
    if "thickness" not in frame.data:
        raise RenderError("the frame has no 'thickness' attribute: no interference colour; "
                          "colour by an attribute instead")
    thickness = np.asarray(frame.data["thickness"], dtype=np.float64).reshape(-1)
    normals = frame.data.get("normal")
    if normals is None or normals.shape != frame.positions.shape:
        angles = np.zeros(len(thickness))
    else:
        angles = _view_angles(frame.positions, normals, eye, look_dir)
    return np.clip(interference_colors(thickness, angles) + AMBIENT, 0.0, 1.0)


def _radius(frame: _Frame) -> float:
    """The spheres' radius, m: RADIUS_SCALE sqrt(median particle area), else from spacing."""
    area = frame.data.get("area")
    if area is not None and len(area) and np.median(area) > 0:
        return RADIUS_SCALE * math.sqrt(float(np.median(area)))
    positions = frame.positions
    if len(positions) > 1:
        extent = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0)))
        return 0.5 * extent / math.sqrt(len(positions))
    return 1e-3


# ----------------------------------------------------------------------------------------------
# Polyscope


def _has_display() -> bool:
    if sys.platform.startswith("linux") or "bsd" in sys.platform:
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _import_polyscope() -> ModuleType:
    try:
        import polyscope
    except ImportError as err:
        if "polyscope" in str(err) and ".so" not in str(err):
            raise RenderError("the viewer needs the Python package polyscope: "
                              "pip install polyscope") from None
        raise RenderError(f"polyscope cannot load ({err}); it needs the system libraries of "
                          f"OpenGL (Debian / Ubuntu: apt-get install {SYSTEM_PACKAGES})"
                          ) from None
    return polyscope


def _polyscope(headless: bool) -> ModuleType:
    """Polyscope, initialised once per process: offscreen through EGL when ``headless`` (or a
    window where EGL is missing and a display exists), else in a window."""
    ps = _import_polyscope()
    if ps.is_initialized():
        if not headless and ps.is_headless():
            raise RenderError("this process already started Polyscope without a window (a "
                              "headless screenshot); open the viewer from a new process")
        return ps
    ps.set_use_prefs_file(False)  # no .polyscope.ini or imgui.ini in the working folder
    ps.set_errors_throw_exceptions(True)
    ps.set_display_message_popups(False)
    ps.set_program_name("lamella")
    if headless:
        ps.set_allow_headless_backends(True)
        ps.set_verbosity(0)
        backends = ["openGL3_egl"] + (["openGL3_glfw"] if _has_display() else [])
    else:
        if not _has_display():
            raise RenderError("no display to open a window on (DISPLAY and WAYLAND_DISPLAY "
                              "are unset): use screenshot_run() or `lamella render` for "
                              "images, or run the viewer on a desktop (or under xvfb-run)")
        backends = ["openGL3_glfw"]
    errors = []
    for backend in backends:
        try:
            ps.init(backend)
            return ps
        except RuntimeError as err:
            errors.append(f"{backend}: {str(err).removeprefix('[polyscope] ').rstrip('.')}")
    what = "an offscreen OpenGL 3.3 context (EGL)" if headless else "an OpenGL 3.3 window"
    raise RenderError(f"Polyscope cannot create {what}: {'; '.join(errors)}. It needs OpenGL "
                      f"drivers: on Debian / Ubuntu, apt-get install {SYSTEM_PACKAGES} "
                      "(Mesa, which renders on the CPU where there is no GPU)")


def _setup_scene(ps: ModuleType) -> None:
    ps.set_up_dir("z_up")
    ps.set_ground_plane_mode("none")
    ps.set_background_color(BACKGROUND)
    ps.set_navigation_style("turntable")


def _look(ps: ModuleType, camera: Camera) -> None:
    ps.set_vertical_fov_degrees(camera.fov_deg)
    ps.look_at_dir(camera.position, camera.target, camera.up)


def _draw(ps: ModuleType, frame: _Frame, color_by: str | None, *,
          eye: np.ndarray | None = None, look_dir: np.ndarray | None = None,
          value_range: tuple[float, float] | None = None, colorbar: bool = True,
          restyle: bool = True) -> Any:
    """Show ``frame`` as the point cloud FILM, coloured by the interference colour (``color_by``
    None) or an attribute; returns the point cloud.

    The cloud is updated in place when the particle count is unchanged, which keeps what the
    user set in Polyscope's panels (radius, ...). ``restyle`` False: the same frame and
    colouring as last time, only seen from elsewhere; the colours alone are replaced and the
    material is left as the user chose it.
    """
    fresh = restyle
    if ps.has_point_cloud(FILM) and ps.get_point_cloud(FILM).n_points() == len(frame.positions):
        cloud = ps.get_point_cloud(FILM)
        if restyle:
            cloud.update_point_positions(frame.positions)
            cloud.remove_all_quantities()
    else:
        if ps.has_point_cloud(FILM):
            ps.remove_point_cloud(FILM)
        cloud = ps.register_point_cloud(FILM, frame.positions)
        cloud.set_radius(_radius(frame), relative=False)
        fresh = True
    if color_by is None or color_by == INTERFERENCE:
        if fresh:
            cloud.set_material("flat")  # the colour is the light the film reflects: no shading
        cloud.add_color_quantity(INTERFERENCE, _film_colors(frame, eye, look_dir),
                                 enabled=True)
    else:
        if fresh:
            cloud.set_material("clay")
        values, label, datatype = _scalar(frame, color_by)
        options: dict[str, Any] = {"enabled": True}
        if datatype != "categorical":  # (a colour bar of categories shows a meaningless range)
            options["cmap"] = "viridis"
            options["onscreen_colorbar_enabled"] = colorbar
        if value_range is not None:
            lo, hi = value_range
            options["vminmax"] = (lo, hi if hi > lo else lo + max(abs(lo), 1.0) * 1e-9)
        cloud.add_scalar_quantity(label, values, datatype=datatype, **options)
    _draw_droplets(ps, frame)
    return cloud


def _draw_droplets(ps: ModuleType, frame: _Frame) -> None:
    """The frame's droplets as the point cloud DROPLETS, one shaded sphere of its radius each
    (none: the cloud is removed)."""
    if ps.has_point_cloud(DROPLETS):
        ps.remove_point_cloud(DROPLETS)
    if frame.droplets is None or len(frame.droplets[0]) == 0:
        return
    centres, radii = frame.droplets
    drops = ps.register_point_cloud(DROPLETS, centres)
    drops.add_scalar_quantity("radius", radii)
    drops.set_point_radius_quantity("radius", autoscale=False)
    drops.set_color(DROPLET_COLOR)
    drops.set_material("clay")


# ----------------------------------------------------------------------------------------------
# headless screenshots


def screenshot_run(run_dir: str | os.PathLike[str], frame: int, path: str | os.PathLike[str],
                   color_by: str | None = None, size: tuple[int, int] = (800, 600)) -> Path:
    """Render frame ``frame`` of a run folder as the viewer shows it, offscreen, to the PNG file
    ``path`` (``size`` = (width, height) in pixels); returns the path.

    ``color_by``: None for the interference colour (at each particle's view angle from the
    camera), else the name of a per-particle attribute of the frame (viridis, with a colour
    bar; vectors by their magnitude). The camera is the scene's ``[render]`` camera, else one
    fitted to frame 0 (as ``lamella render``).

    Raises RenderError for a missing run folder, a run without frames, a frame outside the
    run, an unknown attribute, a bad size or file name, or no OpenGL (the message names the
    system packages to install).
    """
    run = _Run(run_dir)
    index = run.check_index(frame)
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise RenderError(f"size {size!r}: allowed: (width, height) in pixels") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise RenderError(f"size {width}x{height}: allowed: 16x16 to 8192x8192 pixels")
    out = Path(path)
    if out.suffix.lower() != ".png":
        raise RenderError(f"{out}: allowed: a .png file")
    shown = run.frame(index)
    _check_attribute(run, shown, color_by, index)
    if not len(shown.positions):
        raise RenderError(f"frame {index} of {run.folder} has no particles")
    camera = run.home_camera()

    ps = _polyscope(headless=True)
    ps.clear_user_callback()
    ps.remove_all_structures()
    ps.set_build_default_gui_panels(False)  # the colour bar only, no panels
    ps.set_window_size(width, height)
    ps.set_ui_scale(min(1.0, height / 600))  # the colour bar's size
    _setup_scene(ps)
    _draw(ps, shown, color_by, eye=np.asarray(camera.position, dtype=np.float64))
    _look(ps, camera)
    pixels = ps.screenshot_to_buffer(transparent_bg=False, include_UI=color_by is not None)
    ps.remove_all_structures()

    from PIL import Image

    image = Image.fromarray(np.ascontiguousarray(pixels[..., :3]))
    if image.size != (width, height):  # a window on a high-DPI screen
        image = image.resize((width, height), Image.LANCZOS)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out, suffix=".png") as tmp:
        image.save(tmp, format="PNG")
    return out


# ----------------------------------------------------------------------------------------------
# the interactive viewer


class _Viewer:
    """The viewer's state and its panel (a Polyscope user callback, run every frame drawn)."""

    def __init__(self, ps: ModuleType, run: _Run, color_by: str | None) -> None:
        self.ps = ps
        self.run = run
        self.choices = [INTERFERENCE, *run.attributes()]
        self.choice = self.choices.index(color_by) if color_by else 0
        self.frame = 0
        self.playing = False
        self.loop = True
        self.fps = 10
        self.global_range = False
        home = run.home_camera()  # moved back: the panels cover the window's sides
        eye, target = np.asarray(home.position), np.asarray(home.target)
        self.home = Camera(tuple(target + WINDOW_PULLBACK * (eye - target)), home.target,
                           home.up, home.fov_deg)
        self.message = ""
        self.drawn: tuple | None = None  # (frame, choice, global range) on screen
        self.drawn_view: tuple | None = None  # the camera the interference colours were made for
        self.last_step_time = time.perf_counter()

    @property
    def color_by(self) -> str | None:
        """The attribute shown, or None for the interference colour."""
        return None if self.choice == 0 else self.choices[self.choice]

    def _camera(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        params = self.ps.get_view_camera_parameters()
        look = np.asarray(params.get_look_dir(), dtype=np.float64)
        if self.ps.get_view_projection_mode() == "orthographic":
            return None, look
        return np.asarray(params.get_position(), dtype=np.float64), None

    def update(self) -> None:
        """Draw the current frame if the frame or colouring changed, and the interference
        colours again if the camera moved."""
        state = (self.frame, self.choice, self.global_range)
        eye, look = self._camera()
        view = tuple(np.round(eye if eye is not None else look, 9))
        interference = self.color_by is None
        if state == self.drawn and (not interference or view == self.drawn_view):
            return
        frame = self.run.frame(self.frame)
        color_by = self.color_by
        self.message = ""
        if color_by is not None and color_by not in frame.data:
            self.message = f"frame {self.frame} has no {color_by!r}: interference colour"
            color_by = None
        if color_by is None and "thickness" not in frame.data:
            self.message = f"frame {self.frame} has no 'thickness': no interference colour"
            color_by = "kind" if "kind" in frame.data else next(iter(frame.data), None)
            if color_by is None:
                return
        value_range = (self.run.value_range(color_by)
                       if color_by is not None and self.global_range else None)
        _draw(self.ps, frame, color_by, eye=eye, look_dir=look, value_range=value_range,
              restyle=state != self.drawn)
        self.drawn, self.drawn_view = state, view

    def step(self, delta: int) -> None:
        """Go ``delta`` frames on (wrapping round when playing with Loop on)."""
        count = len(self.run)
        target = self.frame + delta
        if self.playing and self.loop:
            target %= count
        elif target >= count - 1 and self.playing:
            self.playing = False
        self.frame = min(max(target, 0), count - 1)

    def callback(self) -> None:
        """Run once per frame drawn: the "lamella" panel, the keys, playback, the scene."""
        psim = self.ps.imgui
        width, height = self.ps.get_window_size()  # the panel's corner: bottom right, away
        psim.SetNextWindowPos((width - 10, height - 10), psim.ImGuiCond_FirstUseEver,
                              (1.0, 1.0))  # from the colour bar (top right)
        psim.SetNextWindowSize((340, 0), psim.ImGuiCond_FirstUseEver)
        if psim.Begin("lamella"):
            self._panel(psim)
        psim.End()
        if not psim.GetIO().WantCaptureKeyboard:
            self._keys(psim)
        now = time.perf_counter()
        if self.playing and now - self.last_step_time >= 1.0 / self.fps:
            self.step(1)
            self.last_step_time = now
        elif not self.playing:
            self.last_step_time = now
        self.update()

    def _panel(self, psim: Any) -> None:
        """Frame slider and buttons, playback, colouring, range, home view, frame facts."""
        count = len(self.run)
        psim.TextUnformatted(f"{self.run.folder.name}: {count} frames")
        psim.PushItemWidth(220)
        changed, value = psim.SliderInt("frame", self.frame, 0, count - 1)
        if changed:
            self.frame = value
        if psim.Button("<"):
            self.step(-1)
        psim.SameLine()
        if psim.Button(">"):
            self.step(1)
        psim.SameLine()
        _, self.playing = psim.Checkbox("Play", self.playing)
        psim.SameLine()
        _, self.loop = psim.Checkbox("Loop", self.loop)
        _, self.fps = psim.SliderInt("fps", self.fps, 1, 60)
        changed, choice = psim.Combo("colour by", self.choice, self.choices)
        if changed:
            self.choice = choice
        psim.PopItemWidth()
        if self.color_by is not None:
            _, self.global_range = psim.Checkbox("Range over all frames", self.global_range)
        if psim.Button("Home view"):
            _look(self.ps, self.home)
        frame = self.run.frame(self.frame)
        time_s = self.run.entries[self.frame][0]
        psim.TextUnformatted(f"t = {time_s:.6g} s, {len(frame.positions)} particles")
        if "thickness" in frame.data and len(frame.positions):
            h = frame.data["thickness"] * 1e9
            psim.TextUnformatted(f"thickness {h.min():.4g} to {h.max():.4g} nm")
        if self.message:
            psim.TextUnformatted(self.message)
        psim.TextUnformatted("keys: Left / Right, Home / End, Space (play)")

    def _keys(self, psim: Any) -> None:
        if psim.IsKeyPressed(psim.ImGuiKey_LeftArrow):
            self.step(-1)
        if psim.IsKeyPressed(psim.ImGuiKey_RightArrow):
            self.step(1)
        if psim.IsKeyPressed(psim.ImGuiKey_Home, False):
            self.frame = 0
        if psim.IsKeyPressed(psim.ImGuiKey_End, False):
            self.frame = len(self.run) - 1
        if psim.IsKeyPressed(psim.ImGuiKey_Space, False):
            self.playing = not self.playing


def view_run(run_dir: str | os.PathLike[str], color_by: str | None = None) -> None:
    """Open a window on a run folder and block until it is closed.

    The film is a point cloud; the "lamella" panel has the frame slider (frames are read when
    shown and the latest 16 kept), playback, the choice of colouring (``color_by``: None for
    the interference colour at each particle's view angle, recomputed as the camera moves,
    or an attribute of the frames, shown with Polyscope's colour map) and a home-view button;
    see the module's docstring for every control.

    Raises RenderError for a missing run folder, a run without frames, an unknown attribute,
    no display, or no OpenGL (the message names the system packages to install).
    """
    run = _Run(run_dir)
    _check_attribute(run, run.frame(0), color_by, 0)
    ps = _polyscope(headless=False)
    ps.clear_user_callback()
    ps.remove_all_structures()
    ps.set_build_default_gui_panels(True)
    ps.set_window_size(1280, 800)
    ps.set_ui_scale(1.0)
    ps.set_open_imgui_window_for_user_callback(False)  # the panel opens its own window
    _setup_scene(ps)
    viewer = _Viewer(ps, run, color_by)
    _look(ps, viewer.home)
    viewer.update()
    ps.set_user_callback(viewer.callback)
    try:
        ps.show()
    finally:
        ps.clear_user_callback()
        ps.remove_all_structures()
