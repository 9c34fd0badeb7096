"""Blender Cycles renders (lamella.render.blender): thin-film colours against film_color, a run
folder end to end, and the errors. The renders need Blender (``make blender-env``).

Set-up of the colour check: five flat square films (0, 150, 300, 450, 600 nm) side by side,
seen face-on by a narrow camera (incidence below 2 degrees) in the "studio" world with a black
backdrop: the camera looks into black, the film transmits that black, and reflects the white
light from straight behind the camera. So only the film's reflection of white (D65) light
reaches the camera: film_color(h, 0) with the same exposure (10). A uniform white world would
show R + T = 1: white films, no colours at all (checked below as well).
"""

import json
import os
import subprocess
import time

import colour
import numpy as np
import pytest
from PIL import Image

from lamella.io.vtk import write_vtp
from lamella.render.blender import find_blender, render_cycles, render_meshes
from lamella.render.frames import RenderError
from lamella.render.interference import film_color, film_reflectance_rgb
from lamella.render.preview import Camera, studio_radiance

THICKNESS_NM = [0.0, 150.0, 300.0, 450.0, 600.0]
PITCH = 0.013  # m between patch centres
SIDE = 0.010  # m, patch side
WIDTH, HEIGHT = 200, 60  # pixels

needs_blender = pytest.mark.skipif(find_blender() is None,
                                   reason="no Blender: run make blender-env")


def patches():
    meshes = []
    for k in range(len(THICKNESS_NM)):
        x, h = (k - 2) * PITCH, SIDE / 2
        points = np.array([[x - h, -h, 0], [x + h, -h, 0], [x + h, h, 0], [x - h, h, 0]])
        meshes.append((points, np.array([[0, 1, 2], [0, 2, 3]])))
    normals = [np.tile([0.0, 0.0, 1.0], (4, 1)) for _ in meshes]
    return meshes, normals


def face_on_camera():
    distance = 1.0  # m; the patches span +-32.5 mm: incidence <= 1.9 degrees
    half_height = 0.5 * len(THICKNESS_NM) * PITCH * HEIGHT / WIDTH
    fov = np.degrees(2 * np.arctan(half_height / distance))
    return Camera((0.0, 0.0, distance), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_deg=fov)


def patch_means(path):
    image = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64) / 255.0
    assert image.shape == (HEIGHT, WIDTH, 3)
    span = len(THICKNESS_NM) * PITCH
    means = []
    for k in range(len(THICKNESS_NM)):
        cx = round(WIDTH / 2 + (k - 2) * PITCH / span * WIDTH)
        block = image[HEIGHT // 2 - 6:HEIGHT // 2 + 6, cx - 6:cx + 6]  # patch: ~31 px wide
        means.append(block.reshape(-1, 3).mean(axis=0))
    gap = image[HEIGHT // 2, round(WIDTH / 2 + 0.5 * PITCH / span * WIDTH)]
    return np.array(means), gap


def lab(srgb):
    return colour.XYZ_to_Lab(colour.sRGB_to_XYZ(np.clip(srgb, 0, 1)))


def hue_difference(a, b):
    return abs((np.degrees(np.arctan2(a[2], a[1]) - np.arctan2(b[2], b[1])) + 180) % 360 - 180)


@needs_blender
def test_face_on_film_colours_match_film_color(tmp_path):
    meshes, normals = patches()
    start = time.perf_counter()
    out = render_meshes(meshes, THICKNESS_NM, face_on_camera(), (WIDTH, HEIGHT), 32,
                        tmp_path / "patches.png", normals=normals, backdrop=0.0,
                        blend=tmp_path / "patches.blend")
    seconds = time.perf_counter() - start
    got, gap = patch_means(out)
    want = film_color(np.array(THICKNESS_NM) * 1e-9, 0.0)
    got_lab, want_lab = lab(got), lab(want)
    delta_e = colour.delta_E(got_lab, want_lab, method="CIE 2000")
    for h, g, w, gl, wl, de in zip(THICKNESS_NM, got, want, got_lab, want_lab, delta_e,
                                   strict=True):
        print(f"{h:5.0f} nm  cycles {np.round(g, 3)}  film_color {np.round(w, 3)}  "
              f"dL* {gl[0] - wl[0]:+.1f}  dh {hue_difference(gl, wl):.1f} deg  dE2000 {de:.2f}")
    print(f"render: {seconds:.1f} s")
    assert (tmp_path / "patches.blend").stat().st_size > 0
    assert np.all(gap < 0.02)  # the black backdrop between the patches
    assert got_lab[0, 0] < 3 and want_lab[0, 0] < 3  # 0 nm: no reflection, black
    # 150-600 nm: hues (CIELAB h_ab) within 6 degrees, the lightness ranking identical,
    # CIEDE2000 below 3 (measured with 32 samples and the denoiser: <= 1.33, hues within 2.1)
    for gl, wl in zip(got_lab[1:], want_lab[1:], strict=True):
        assert hue_difference(gl, wl) < 6.0
    assert list(np.argsort(got_lab[1:, 0])) == list(np.argsort(want_lab[1:, 0]))
    assert np.all(delta_e[1:] < 3.0)


@needs_blender
def test_uniform_white_world_shows_no_colour(tmp_path):
    """R + T = 1: in a uniform environment a non-absorbing film is invisible (exposure 1)."""
    meshes, normals = patches()
    out = render_meshes(meshes, THICKNESS_NM, face_on_camera(), (WIDTH, HEIGHT), 8,
                        tmp_path / "uniform.png", normals=normals, environment="uniform",
                        exposure=1.0)
    got, gap = patch_means(out)
    assert np.all(np.abs(got - 1.0) < 0.02) and np.all(gap > 0.98)


@needs_blender
def test_the_lights_world_shows_the_films_physical_reflectance_as_the_preview(tmp_path):
    """environment="lights" at exposure 1 (lamella render --engine cycles): a face-on film's
    colour is R L_mirror + (1 - R) L_behind in the preview's studio, R the Airy reflectance."""
    meshes, normals = patches()
    camera = face_on_camera()
    out = render_meshes(meshes, THICKNESS_NM, camera, (WIDTH, HEIGHT), 32,
                        tmp_path / "lights.png", normals=normals, environment="lights",
                        exposure=1.0)
    got, _ = patch_means(out)
    forward = np.array([[0.0, 0.0, -1.0]])
    mirrored = studio_radiance(-forward, camera)[0]
    behind = studio_radiance(forward, camera, lights=False)[0]
    reflect = film_reflectance_rgb(np.array(THICKNESS_NM) * 1e-9, 0.0)
    linear = reflect * mirrored + (1.0 - reflect) * behind
    want = np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)
    for h, g, w in zip(THICKNESS_NM, got, want, strict=True):
        print(f"{h:5.0f} nm  cycles {np.round(g, 3)}  expected {np.round(w, 3)}")
    # 8-bit sRGB, 32 samples and the denoiser: within 0.015 per channel (measured: 0.003; a
    # film reflects at most 8 %: with the studio's soft box at 0.6 it is dark, as in a photo)
    np.testing.assert_allclose(got, want, atol=0.015)
    assert got.max() < 0.45


def write_run(folder, frames=2, count=12, spacing=1e-3):
    """A tiny run folder: a flat square film of count x count particles, thickness rising
    from 200 nm to 800 nm along x (later frames 50 nm thinner)."""
    ticks = (np.arange(count) - (count - 1) / 2) * spacing
    x, y = (a.ravel() for a in np.meshgrid(ticks, ticks))
    positions = np.column_stack([x, y, np.zeros(x.size)])
    (folder / "frames").mkdir(parents=True)
    for k in range(frames):
        thickness = (200e-9 + 600e-9 * (x - x.min()) / np.ptp(x)) - 50e-9 * k
        write_vtp(folder / "frames" / f"frame_{k:05d}.vtp", positions,
                  {"normal": np.tile([0.0, 0.0, 1.0], (x.size, 1)), "thickness": thickness,
                   "thickness_nm": thickness * 1e9, "area": np.full(x.size, spacing**2)})
    return folder


@needs_blender
def test_relative_run_and_out_paths(tmp_path, monkeypatch):
    """The README writes ``lamella render runs/x --engine cycles --out renders/x``: relative
    paths, which Blender (run in its work folder) must not see as they are."""
    write_run(tmp_path / "runs" / "film", frames=1)
    monkeypatch.chdir(tmp_path)
    camera = Camera((0.0, -0.004, 0.03), (0.0, 0.0, 0.0), fov_deg=35.0)
    paths = render_cycles("runs/film", size=(32, 24), samples=2, camera=camera,
                          out_dir="renders/film")
    assert [p.name for p in paths] == ["frame_00000.png"]
    assert (tmp_path / "renders" / "film" / "frame_00000.png").stat().st_size > 0
    assert (tmp_path / "renders" / "film" / "scene.blend").stat().st_size > 0
    out = render_meshes(*patches()[:1], [300.0] * 5, face_on_camera(), (40, 12), 2,
                        "meshes/patches.png", blend="meshes/patches.blend")
    assert (tmp_path / "meshes" / "patches.png").stat().st_size > 0
    assert (tmp_path / "meshes" / "patches.blend").stat().st_size > 0
    assert out.name == "patches.png"


@needs_blender
def test_render_cycles_run_folder(tmp_path):
    folder = write_run(tmp_path / "run")
    camera = Camera((0.0, -0.004, 0.03), (0.0, 0.0, 0.0), fov_deg=35.0)
    calls = []
    paths = render_cycles(folder, size=(64, 48), samples=8, camera=camera,
                          progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 2), (2, 2)]  # as Blender writes each image
    assert [p.name for p in paths] == ["frame_00000.png", "frame_00001.png"]
    assert all(p.parent == folder / "render_cycles" for p in paths)
    assert (folder / "render_cycles" / "scene.blend").stat().st_size > 0
    assert not list((folder / "render_cycles").glob(".cycles-*"))  # work folder removed
    image = np.asarray(Image.open(paths[0]).convert("RGB"), dtype=np.float64)
    assert image.shape == (48, 64, 3)
    assert image.std() > 10  # coloured film on the dark backdrop, not a blank picture
    # the .blend plays the run: one film object per frame, each shown only in its frame
    script = tmp_path / "read_blend.py"  # not inspect.py: that would shadow the module
    script.write_text(
        "import json, sys, bpy\n"
        "bpy.ops.wm.open_mainfile(filepath=sys.argv[-1])\n"
        "scene = bpy.context.scene\n"
        "shown = {}\n"
        "for f in range(scene.frame_start, scene.frame_end + 1):\n"
        "    scene.frame_set(f)\n"
        "    shown[f] = sorted(o.name for o in scene.objects if o.type == 'MESH'\n"
        "                      and not o.hide_render and not o.hide_viewport)\n"
        "print('SHOWN ' + json.dumps(shown))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    done = subprocess.run([*find_blender(), str(script), "--",
                           str(folder / "render_cycles" / "scene.blend")],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    shown = json.loads(done.stdout.split("SHOWN ")[1].splitlines()[0])
    print(f"scene.blend: {shown}")
    assert shown == {"1": ["film_00001"], "2": ["film_00002"]}
    only = render_cycles(folder, frames=[1], size=(32, 24), samples=4,
                         out_dir=tmp_path / "one")
    assert [p.name for p in only] == ["frame_00001.png"]
    with pytest.raises(RenderError, match="outside the run's frames"):
        render_cycles(folder, frames=[5])


def test_no_blender_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setattr("lamella.render.blender.find_blender", lambda run_dir=None: None)
    meshes, _ = patches()
    with pytest.raises(RenderError, match="make blender-env"):
        render_meshes(meshes, THICKNESS_NM, face_on_camera(), (32, 32), 1, tmp_path / "x.png")
    with pytest.raises(RenderError, match="make blender-env"):
        render_cycles(write_run(tmp_path / "run", frames=1), size=(32, 32))
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.skipif(os.name == "nt", reason="uses a shell script as the Blender python")
def test_blender_failure_quotes_its_stderr(tmp_path, monkeypatch):
    fake = tmp_path / "python"
    fake.write_text("#!/bin/sh\necho 'Traceback: something broke in bpy' >&2\nexit 3\n")
    fake.chmod(0o755)
    monkeypatch.setenv("LAMELLA_BLENDER_PYTHON", str(fake))
    meshes, _ = patches()
    with pytest.raises(RenderError, match="something broke in bpy") as failure:
        render_meshes(meshes, THICKNESS_NM, face_on_camera(), (32, 32), 1, tmp_path / "x.png")
    assert "exit status 3" in str(failure.value)
    assert not (tmp_path / "x.png").exists()


@needs_blender
def test_a_render_past_its_timeout_is_stopped(tmp_path):
    folder = write_run(tmp_path / "run", frames=1)
    with pytest.raises(RenderError, match=r"did not finish within 0\.5 s"):
        render_cycles(folder, size=(32, 24), samples=2, timeout=0.5, out_dir=tmp_path / "out")
    assert list((tmp_path / "out").iterdir()) == []  # no work folder, no partial image
