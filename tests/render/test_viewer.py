"""The Polyscope viewer: headless screenshots of a run folder (EGL, no display), its controls
driven offscreen, and its bad input."""

import numpy as np
import pytest
from PIL import Image

from lamella.render.frames import RenderError
from lamella.render.viewer import INTERFERENCE, screenshot_run, view_run
from lamella.runner import run
from lamella.scene import load_scene


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("viewer") / "run"
    scene = load_scene("oscillating_bubble", {"output.frame_time": 5e-4,
                                              "geometry.spacing": 1.25e-3})
    run(scene, folder, 2)
    return folder


def film_fraction(pixels: np.ndarray) -> float:
    """The fraction of pixels that differ from the background (the top-left corner)."""
    return float((np.abs(pixels - pixels[0, 0]).sum(axis=-1) > 12).mean())


def load(path) -> np.ndarray:
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"), dtype=np.int64)


def test_screenshot_shows_the_film(run_folder, tmp_path):
    path = screenshot_run(run_folder, 1, tmp_path / "shots" / "frame1.png", size=(400, 300))
    assert path == tmp_path / "shots" / "frame1.png" and path.is_file()
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == (400, 300)
    pixels = load(path)
    assert 0.1 < film_fraction(pixels) < 0.9  # the bubble, on a background
    centre = pixels[150, 200]
    for corner in (pixels[0, 0], pixels[0, -1], pixels[-1, 0], pixels[-1, -1]):
        assert np.abs(centre - corner).sum() > 30
        assert np.array_equal(corner, pixels[0, 0])  # one background colour
    assert len({tuple(p) for p in pixels[100:200, 150:250].reshape(-1, 3)}) > 10  # colours


def test_screenshot_by_attribute(run_folder, tmp_path):
    by_colour = load(screenshot_run(run_folder, 1, tmp_path / "colour.png", size=(400, 300)))
    path = screenshot_run(run_folder, 1, tmp_path / "h.png", color_by="thickness_nm",
                          size=(400, 300))
    pixels = load(path)
    assert pixels.shape == (300, 400, 3)
    assert film_fraction(pixels) > 0.1
    assert np.abs(pixels - by_colour).sum(axis=-1).mean() > 10  # another colouring
    for name in ("velocity", "kind", "surface_tension"):  # a vector, an int, a float
        shown = load(screenshot_run(run_folder, 2, tmp_path / f"{name}.png", color_by=name,
                                    size=(200, 150)))
        assert film_fraction(shown) > 0.1
    same = load(screenshot_run(run_folder, 1, tmp_path / "again.png", color_by=INTERFERENCE,
                               size=(400, 300)))
    assert np.array_equal(same, by_colour)  # the scene is reset between screenshots


def test_bad_input(run_folder, tmp_path):
    with pytest.raises(RenderError, match="no such run folder"):
        screenshot_run(tmp_path / "missing", 0, tmp_path / "x.png")
    (tmp_path / "empty" / "frames").mkdir(parents=True)
    with pytest.raises(RenderError, match="no frames"):
        screenshot_run(tmp_path / "empty", 0, tmp_path / "x.png")
    for frame in (3, -1):
        with pytest.raises(RenderError, match="outside the run's frames 0 to 2"):
            screenshot_run(run_folder, frame, tmp_path / "x.png")
    with pytest.raises(RenderError, match="a frame number"):
        screenshot_run(run_folder, "1", tmp_path / "x.png")
    with pytest.raises(RenderError, match=r"'colour'.*allowed: None.*thickness_nm"):
        screenshot_run(run_folder, 0, tmp_path / "x.png", color_by="colour")
    with pytest.raises(RenderError, match="allowed: 16x16"):
        screenshot_run(run_folder, 0, tmp_path / "x.png", size=(8, 8))
    with pytest.raises(RenderError, match=r"allowed: a \.png file"):
        screenshot_run(run_folder, 0, tmp_path / "x.jpg")
    with pytest.raises(RenderError, match="no such run folder"):
        view_run(tmp_path / "missing")
    with pytest.raises(RenderError, match="'colour'"):
        view_run(run_folder, color_by="colour")
    assert not (tmp_path / "x.png").exists()


def test_no_window_without_a_display(run_folder, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    # "no display", or (after the screenshots above) "already started ... without a window"
    with pytest.raises(RenderError, match=r"display|without a window"):
        view_run(run_folder)


def test_viewer_controls_offscreen(run_folder, tmp_path):
    """The viewer's panel, run by Polyscope frame by frame on the offscreen context."""
    from lamella.render.viewer import FILM, _polyscope, _Run, _Viewer

    screenshot_run(run_folder, 0, tmp_path / "init.png", size=(64, 48))  # starts Polyscope
    ps = _polyscope(headless=True)
    ps.set_frame_tick_limit_fps_mode("ignore_limits")  # every frame_tick runs the panel
    viewer = _Viewer(ps, _Run(run_folder), None)
    assert viewer.choices[0] == INTERFERENCE and "thickness_nm" in viewer.choices
    ps.set_user_callback(viewer.callback)
    try:
        ps.look_at((0.05, -0.05, 0.03), (0.0, 0.0, 0.0))
        ps.frame_tick()
        assert viewer.drawn == (0, 0, False) and ps.has_point_cloud(FILM)
        first_view = viewer.drawn_view
        ps.look_at((0.0, -0.01, 0.06), (0.0, 0.0, 0.0))  # the colours follow the camera
        ps.frame_tick()
        assert viewer.drawn_view != first_view
        viewer.step(1)
        viewer.choice = viewer.choices.index("thickness_nm")
        viewer.global_range = True
        ps.frame_tick()
        assert viewer.drawn == (1, viewer.choice, True)
        lo, hi = viewer.run.value_range("thickness_nm")
        assert 400 < lo < hi < 600
        viewer.playing, viewer.loop, viewer.fps = True, True, 60
        for _ in range(6):
            viewer.last_step_time = 0.0  # due for the next frame
            ps.frame_tick()
        assert viewer.playing and viewer.frame == (1 + 6) % 3  # wrapped round
        viewer.loop = False
        viewer.frame = 1
        viewer.step(1)
        viewer.step(1)
        assert viewer.frame == 2 and not viewer.playing  # stops at the last frame
        viewer.step(-5)
        assert viewer.frame == 0
    finally:
        ps.clear_user_callback()
        ps.remove_all_structures()


def test_screenshot_shows_the_droplets(tmp_path):
    folder = tmp_path / "burst"
    run(load_scene("bubble_burst", {"output.frame_time": 5e-4}), folder, 3)  # rupture at 0.5 ms
    with_drops = load(screenshot_run(folder, 3, tmp_path / "drops.png", size=(400, 300)))
    for path in (folder / "frames").glob("droplets_*.vtp"):
        path.unlink()  # the same frame as a run written before droplets
    without = load(screenshot_run(folder, 3, tmp_path / "none.png", size=(400, 300)))
    changed = np.abs(with_drops - without).sum(axis=-1) > 30
    assert changed.any()  # the droplets are drawn
    assert 0.8 < film_fraction(without) / film_fraction(with_drops) <= 1.0  # the film too
