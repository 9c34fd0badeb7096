"""Headless previews: the splat raster, `lamella render` images and videos, and its bad input."""

import imageio.v2 as imageio
import numpy as np
import pytest

from lamella.cli import main
from lamella.render.frames import RenderError, render_run
from lamella.render.preview import Camera, render_splats
from lamella.runner import run
from lamella.scene import load_scene


def plane(z, count=21, spacing=1e-3):
    ticks = (np.arange(count) - count // 2) * spacing
    x, y = (a.ravel() for a in np.meshgrid(ticks, ticks))
    positions = np.column_stack([x, y, np.full(x.size, z)])
    return positions, np.tile([0.0, 0.0, 1.0], (x.size, 1)), np.full(x.size, spacing**2)


def test_splats_cover_the_projected_area_and_the_nearest_wins():
    camera = Camera((0.0, 0.0, 0.1), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_deg=20.0)
    near, normals, areas = plane(0.01)
    far, _, _ = plane(0.0)
    red = np.tile([1.0, 0.0, 0.0], (len(near), 1))
    blue = np.tile([0.0, 0.0, 1.0], (len(far), 1))
    image, hits = render_splats(np.concatenate([far, near]), np.concatenate([normals, normals]),
                                np.concatenate([areas, areas]), np.concatenate([blue, red]),
                                camera, 200, 200)
    covered = image[..., 0] > 0.5
    # the near square (21 mm wide, 9 cm away) spans 2 * atan(10.5/90) of the 20 degree view
    expected = 200 * np.tan(np.arctan(10.5e-3 / 0.09)) / np.tan(np.radians(10.0))
    side = np.sqrt(covered.sum())
    assert abs(side / expected - 1) < 0.1
    assert image[100, 100, 0] > 0.9 and image[100, 100, 2] < 0.1  # red (near) in front
    assert hits > covered.sum()  # the far plane was drawn too, then covered
    behind = Camera((0.0, 0.0, -0.1), (0.0, 0.0, -0.2))
    assert render_splats(near, normals, areas, red, behind, 50, 50)[1] == 0


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run") / "bubble"
    scene = load_scene("oscillating_bubble", {"output.frame_time": 5e-4,
                                              "geometry.spacing": 1.25e-3})
    run(scene, folder, 3)
    return folder


def test_render_images_and_videos(run_folder, tmp_path):
    paths = render_run(run_folder, "1:3", size=(160, 90), video=tmp_path / "bubble.mp4")
    assert [p.name for p in paths] == ["frame_00001.png", "frame_00002.png", "frame_00003.png"]
    image = imageio.imread(paths[0])
    assert image.shape == (90, 160, 3)
    assert image.std() > 5  # a film on a background, not a blank picture
    reader = imageio.get_reader(tmp_path / "bubble.mp4")
    assert reader.count_frames() == 3
    gif = tmp_path / "bubble.gif"
    render_run(run_folder, "0:1", size=(64, 48), camera="orbit", video=gif,
               out_dir=tmp_path / "orbit")
    assert len(imageio.mimread(gif)) == 2
    bar = render_run(run_folder, "2", size=(320, 180), color_by="thickness_nm",
                     out_dir=tmp_path / "bar")
    assert imageio.imread(bar[0]).shape == (180, 320, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"frames": "2:9"}, "outside the run's frames 0 to 3"),
        ({"frames": "x"}, "allowed: N or A:B"),
        ({"color_by": "colour"}, "not an attribute of the frames; allowed: .*thickness_nm"),
        ({"camera": "1e6,0,0"}, "sees no particle"),  # too far: smaller than a pixel
        ({"camera": "1,2"}, "allowed: 'orbit' or x,y,z"),
        ({"video": "out.avi"}, "allowed: a .mp4 or .gif"),
    ],
)
def test_bad_render_input(run_folder, tmp_path, kwargs, message):
    with pytest.raises(RenderError, match=message):
        render_run(run_folder, size=(64, 48), out_dir=tmp_path / "x", **kwargs)


def test_missing_run_and_exit_codes(tmp_path, capsys, run_folder, monkeypatch):
    assert main(["render", str(tmp_path / "nothing")]) == 2
    assert "no such run folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["render", str(tmp_path / "empty")]) == 2
    assert "has no frames" in capsys.readouterr().err

    def partial(path, *args, **kwargs):  # the disk fills up half-way through the video
        with open(path, "wb") as handle:
            handle.write(b"GIF89a, half of it")
        raise OSError(28, "No space left on device")

    video = tmp_path / "videos" / "broken.gif"
    monkeypatch.setattr(imageio, "mimsave", partial)
    assert main(["render", str(run_folder), "--size", "64x48", "--video", str(video),
                 "--out", str(tmp_path / "frames")]) == 1
    assert "No space left" in capsys.readouterr().err
    assert not video.exists() and not list(video.parent.iterdir())  # no partial video
    assert main(["render", str(run_folder), "--size", "64x48", "--out",
                 str(tmp_path / "png")]) == 0


def test_scene_camera_and_turntable(tmp_path):
    def views(motion):
        scene = load_scene("irregular_bubble", {  # an ellipsoid: its views differ as it turns
            "output.frame_time": 2e-4, "geometry.spacing": 2e-3,
            "render.camera_position": [0.0, -0.08, 0.0], "render.camera_motion": motion})
        run(scene, tmp_path / motion, 2, overwrite=True)
        paths = render_run(tmp_path / motion, "0:1", size=(96, 64))
        first, second = (imageio.imread(p).astype(float) for p in paths)
        return np.abs(first - second).mean()

    fixed, orbit = views("fixed"), views("orbit")
    assert orbit > 3 * fixed  # half a turn between the two frames, against a still camera
