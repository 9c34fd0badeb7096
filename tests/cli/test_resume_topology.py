"""A run whose film ruptures, sheds droplets and merges particles resumes from a checkpoint
taken before the rupture and writes the same bytes as an uninterrupted run."""

from lamella.runner import run
from lamella.scene import load_scene


def test_resume_across_a_rupture_is_byte_identical(tmp_path):
    scene = load_scene("bubble_burst", {"output.checkpoint_every": 1})  # rupture at 0.5 ms
    run(scene, tmp_path / "full", 6)
    run(scene, tmp_path / "split", 3)
    run(scene, tmp_path / "split", 6, resume=True)
    for frame in range(4, 7):
        for kind in ("frame", "droplets"):
            name = f"frames/{kind}_{frame:05d}.vtp"
            full = (tmp_path / "full" / name).read_bytes()
            assert full == (tmp_path / "split" / name).read_bytes(), name
    assert b"droplets" in (tmp_path / "full" / "droplets.pvd").read_bytes()
