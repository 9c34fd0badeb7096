"""The paper-quality presets (``--quality paper``): one per paper example, at the paper's particle
count (``../shared/reference/original-code-notes.md`` section 3), documented with their cost,
reachable from the command line; checked without running them (they take hours)."""

import json

import pytest

from lamella.cli import main
from lamella.scene import SceneError, load_scene, preset_names
from lamella.scene.builders import estimated_particles
from lamella.scene.load import preset_path

PAPER_COUNTS = {  # the particles of the paper's scene for each example
    "oscillating_bubble": 10_242, "irregular_bubble": 10_242, "marangoni": 127_000,
    "rayleigh_taylor_circular": 127_000, "rayleigh_taylor_square": 57_600, "catenoid": 5_000,
    "wet_film_dripping": 5_000, "half_bubble": 85_978, "bubble_burst": 2_562}


def test_every_paper_example_has_a_paper_variant_at_the_papers_count():
    assert preset_names("paper") == sorted(PAPER_COUNTS)
    for name, count in PAPER_COUNTS.items():
        scene = load_scene(name, quality="paper")
        assert scene.scene.name == f"{name}_paper"
        assert scene.scene.paper_figure
        estimate = estimated_particles(scene)
        print(f"{name}: {estimate:.0f} particles (paper {count})")
        assert abs(estimate / count - 1.0) < 0.15, name
        # at least as fine as the default preset, and never coarser
        assert scene.geometry.spacing <= load_scene(name).geometry.spacing


def test_each_paper_header_states_particles_simulated_time_and_measured_wall_time():
    for name in PAPER_COUNTS:
        header = preset_path(name, "paper").read_text().split("schema_version")[0]
        assert header.startswith(f"# {name} (paper quality)"), name
        text = " ".join(line.removeprefix("#").strip() for line in header.splitlines()).lower()
        for needed in ("particles", "simulated", "wall time", "benchmarks/paper_presets.py"):
            assert needed in text, (name, needed)


def test_quality_from_the_command_line(tmp_path, capsys):
    assert main(["scenes", "--quality", "paper", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == sorted(PAPER_COUNTS)
    assert main(["validate", "bubble_burst", "--quality", "paper"]) == 0
    assert "bubble_burst_paper" in capsys.readouterr().out
    target = tmp_path / "paper.toml"
    assert main(["scenes", "--export", "catenoid", str(target), "--quality", "paper"]) == 0
    assert target.read_text() == preset_path("catenoid", "paper").read_text()


def test_bad_quality_requests_are_refused(tmp_path):
    with pytest.raises(SceneError, match="--quality 'best': allowed: default, paper"):
        load_scene("catenoid", quality="best")
    with pytest.raises(SceneError, match="presets with a 'paper' variant"):
        load_scene("validation_flexural_wave", quality="paper")
    scene_file = tmp_path / "s.toml"
    scene_file.write_text(preset_path("catenoid").read_text())
    with pytest.raises(SceneError, match="chooses a preset's variant"):
        load_scene(scene_file, quality="paper")
