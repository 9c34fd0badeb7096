"""Droplets in renders: shaded spheres in the splat preview (depth-tested, at least two pixels
wide), read from ``frames/droplets_NNNNN.vtp`` by ``render_run`` (runs without them still
render), and water spheres in Blender Cycles."""

import imageio.v2 as imageio
import numpy as np
import pytest

from lamella.io.vtk import write_vtp
from lamella.render.blender import find_blender, render_cycles
from lamella.render.frames import render_run
from lamella.render.preview import DROPLET_COLOR, Camera, render_splats

TOP = Camera((0.0, 0.0, 0.1), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_deg=20.0)
SIDE = 200  # pixels


def plane(count=21, spacing=1e-3):
    ticks = (np.arange(count) - count // 2) * spacing
    x, y = (a.ravel() for a in np.meshgrid(ticks, ticks))
    positions = np.column_stack([x, y, np.zeros(x.size)])
    return positions, np.tile([0.0, 0.0, 1.0], (x.size, 1)), np.full(x.size, spacing**2)


def pixel(camera, point, width, height):
    """The (row, column) of the pixel a point projects to."""
    eye, right, up, forward = camera.basis()
    focal = 0.5 * height / np.tan(np.radians(camera.fov_deg) / 2)
    d = np.asarray(point) - eye
    z = d @ forward
    return int(0.5 * height - focal * (d @ up) / z), int(0.5 * width + focal * (d @ right) / z)


def film_image(drops=None):
    positions, normals, areas = plane()
    colors = np.tile([0.8, 0.3, 0.1], (len(positions), 1))  # an orange film
    return render_splats(positions, normals, areas, colors, TOP, SIDE, SIDE, droplets=drops)


def test_droplets_are_shaded_spheres_in_front_of_the_film():
    bare, bare_hits = film_image()
    centre, radius = np.array([0.002, 0.003, 0.002]), 3e-4  # 1.8 mm above the film
    image, hits = film_image((centre[None], np.array([radius])))
    row, col = pixel(TOP, centre, SIDE, SIDE)
    changed = np.any(image != bare, axis=2)
    assert changed[row, col]
    r, g, b = image[row, col]
    assert b > g > r > 0.3  # light blue-grey, not the orange film
    # the projected disk: radius focal r / z = 567 px * 3e-4 / 0.098 = 1.7 px
    focal = 0.5 * SIDE / np.tan(np.radians(10.0))
    expected = np.pi * (focal * radius / 0.098) ** 2
    assert 0.5 * expected < changed.sum() < 2.0 * expected + 4
    rows, cols = np.nonzero(changed)
    assert abs(rows.mean() - row) <= 1 and abs(cols.mean() - col) <= 1
    assert hits == bare_hits + changed.sum()
    lit = image[changed]  # shaded: brighter towards the light than away from it
    assert lit.sum(axis=1).max() - lit.sum(axis=1).min() > 0.1
    assert np.allclose(image[0, 0], bare[0, 0])  # the background is untouched


def test_droplets_behind_the_film_are_hidden_and_tiny_ones_still_show():
    bare, _ = film_image()
    under, _ = film_image((np.array([[0.002, 0.003, -0.002]]), np.array([3e-4])))
    assert np.array_equal(under, bare)  # depth-tested against the splats
    tiny = np.array([[0.0, 0.0, 0.05], [0.004, -0.004, 0.01]])  # 10 um: 0.1 px and less
    image, _ = film_image((tiny, np.array([1e-5, 1e-5])))
    changed = np.any(image != bare, axis=2)
    for point in tiny:
        row, col = pixel(TOP, point, SIDE, SIDE)
        patch = changed[row - 2:row + 3, col - 2:col + 3]
        assert 2 <= patch.sum() <= 9  # at least ~2 px wide
    empty, _ = film_image((np.zeros((0, 3)), np.zeros(0)))
    assert np.array_equal(empty, bare)


def write_run(folder, frames=2, count=12, spacing=1e-3):
    """A tiny run folder without run.json: a flat square film, thickness rising along x."""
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


def write_droplets(folder, frame, centres, radii):
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float)
    write_vtp(folder / "frames" / f"droplets_{frame:05d}.vtp", centres,
              {"radius": radii, "velocity": np.zeros_like(centres),
               "volume": 4 / 3 * np.pi * radii**3, "surfactant_amount": np.zeros(len(radii))})


CENTRE = np.array([0.0015, 0.001, 0.002])  # above the film, in its middle


def test_render_run_draws_the_droplet_files(tmp_path):
    folder = write_run(tmp_path / "run")
    write_droplets(folder, 0, np.zeros((0, 3)), np.zeros(0))  # frame 0: none
    write_droplets(folder, 1, CENTRE, [4e-4])
    camera = "0,-0.004,0.03"
    size = (160, 120)
    with_drops = [imageio.imread(p).astype(float) for p in
                  render_run(folder, "0:1", camera=camera, size=size, out_dir=tmp_path / "a")]
    for k in (0, 1):
        (folder / "frames" / f"droplets_{k:05d}.vtp").unlink()  # an older run: no droplets
    bare = [imageio.imread(p).astype(float) for p in
            render_run(folder, "0:1", camera=camera, size=size, out_dir=tmp_path / "b")]
    assert np.array_equal(with_drops[0], bare[0])
    view = Camera((0.0, -0.004, 0.03), (0.0, 0.0, 0.0))  # run_camera: looks at the centre
    row, col = pixel(view, CENTRE, *size)
    difference = np.abs(with_drops[1] - bare[1]).sum(axis=2)
    assert difference[row, col] > 30
    assert 0 < np.count_nonzero(difference) < 0.02 * size[0] * size[1]  # only the droplet
    blue = with_drops[1][row, col] / 255
    assert np.allclose(blue, DROPLET_COLOR, atol=0.35) and blue[2] > blue[0]


@pytest.mark.skipif(find_blender() is None, reason="no Blender: run make blender-env")
def test_cycles_renders_droplets_as_water_spheres(tmp_path):
    folder = write_run(tmp_path / "run", frames=1)
    camera = Camera((0.0, -0.004, 0.03), (0.0, 0.0, 0.0), fov_deg=35.0)
    # the bright "studio" world (white light around the view, exposure 10), where a clear drop
    # stands out; in the default dark "lights" studio it shows only as small glints
    bright = {"environment": "studio", "exposure": 10.0}
    bare = render_cycles(folder, size=(64, 48), samples=8, camera=camera,
                         out_dir=tmp_path / "bare", **bright)
    write_droplets(folder, 0, [CENTRE, -CENTRE + [0, 0, 0.004]], [1.2e-3, 8e-4])
    drops = render_cycles(folder, size=(64, 48), samples=8, camera=camera,
                          out_dir=tmp_path / "drops", **bright)
    a, b = (imageio.imread(p)[..., :3].astype(float) for p in (bare[0], drops[0]))
    row, col = pixel(camera, CENTRE, 64, 48)
    near = np.abs(a - b)[max(row - 3, 0):row + 4, max(col - 3, 0):col + 4]
    assert near.mean() > 10  # the drop changes the picture where it is
    assert (tmp_path / "drops" / "scene.blend").stat().st_size > 0
