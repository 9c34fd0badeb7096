"""docs/design/extending.md stays true: its term and its output format, run from the page's own
code blocks, are registered from here, appear in the scene schema and docs, change the step as
their closed form says, and write their files; unregistered afterwards."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from lamella import Simulation, run, sample
from lamella.io.recorder import WRITERS
from lamella.physics.surfactant import with_concentration
from lamella.scene import load_scene, preset_path
from lamella.scene.builders import build_simulation
from lamella.scene.docs import render
from lamella.scene.schema import scene_model
from lamella.terms import TERMS, default_terms, unregister

PAGE = Path(__file__).resolve().parents[2] / "docs" / "design" / "extending.md"


def blocks(language: str) -> list[str]:
    """The page's fenced code blocks of ``language``, in order."""
    return re.findall(rf"```{language}\n(.*?)```", PAGE.read_text(), flags=re.DOTALL)


@pytest.fixture
def air_drag():
    """The page's AirDrag term, registered while the test runs."""
    before = list(TERMS)
    namespace: dict = {}
    exec(blocks("python")[0], namespace)
    term = namespace["AirDrag"]
    try:
        yield term
    finally:
        unregister(term)
    assert list(TERMS) == before


def test_a_new_term_appears_in_the_schema_and_the_docs(air_drag):
    table = scene_model().model_json_schema()["$defs"]["TermsAirDrag"]["properties"]
    assert set(table) == {"enabled", "coefficient"}
    assert table["coefficient"]["minimum"] == 0 and "kg/(m^2 s)" in table["coefficient"][
        "description"]
    assert "## `[terms.air_drag]`" in render() and "`coefficient`" in render()
    with pytest.raises(ValueError, match=r"coefficient: -1.0; allowed: a finite value >= 0"):
        air_drag(coefficient=-1.0)


def test_a_new_term_is_set_from_a_scene_file_and_changes_the_step(air_drag, tmp_path):
    toml = blocks("toml")[0]
    path = tmp_path / "drag.toml"
    path.write_text(preset_path("marangoni").read_text() + "\n" + toml)
    sim = build_simulation(load_scene(path, {"geometry.spacing": 1e-3}))
    term = sim.model.term(air_drag)
    assert term is not None and term.coefficient == 0.05
    assert "air_drag" in sim.time_step_bounds()


def test_a_new_term_matches_its_closed_form(air_drag):
    """One step from a uniform in-plane velocity v0: the drag changes it by -dt c v0 / (rho h)
    (the regulariser and viscosity act on differences, which a uniform field has none of)."""
    coefficient, v0, dt = 0.05, np.array([0.01, 0.0, 0.0]), 1e-5

    def velocity_after_one_step(terms):
        state = with_concentration(sample.square(0.01, 5e-4), 4.1e-6)
        state.velocities[:] = v0
        sim = Simulation(state, terms=terms)
        rho_h = sim.params.density * sim.workspace.thickness
        sim.step(dt)
        return sim.state.velocities, rho_h, sim.workspace.wire

    with_drag, rho_h, _ = velocity_after_one_step(default_terms(air_drag(coefficient)))
    without, _, wire = velocity_after_one_step(default_terms())
    free = ~wire
    change = (with_drag - without)[free]
    expected = -dt * coefficient * v0[None, :] / rho_h[free, None]
    error = np.abs(change - expected).max() / np.abs(expected).max()
    print(f"\nair drag: velocity change {change[:, 0].mean():.4g} m/s, expected "
          f"{expected[:, 0].mean():.4g} m/s, relative error {error:.1e}")
    assert error < 1e-6
    assert math.isclose(change[:, 0].mean(), expected[:, 0].mean(), rel_tol=1e-6)


def test_a_new_output_format_writes_its_files(tmp_path):
    namespace: dict = {}
    exec(blocks("python")[1], namespace)
    try:
        scene = load_scene("marangoni", {"geometry.spacing": 1e-3, "output.frames": 2,
                                         "output.usd": False, "output.mesh": False})
        run(scene, tmp_path / "run")
        table = np.loadtxt(tmp_path / "run" / "frames" / "points_00002.csv", delimiter=",")
        assert table.shape[1] == 4 and 400 < np.median(table[:, 3]) < 600  # nm
        assert (tmp_path / "run" / "frames" / "points_00000.csv").exists()
    finally:
        del WRITERS["csv"]
    assert "csv" not in WRITERS
