"""`lamella sweep` and `lamella.sweep`: the sweep file (cases, refusals), running the cases into
one folder with a table, failures, resume after Ctrl-C, the Numba threads of the workers, a real
Dask cluster, the plot. Cases are 201-particle bubbles of 2-40 frames (about 1 s each)."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lamella
from lamella.cli import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, main
from lamella.sweeps import MAX_CASES, SweepError, expand_cases, load_sweep
from lamella.sweeps.summaries import DIAGNOSTICS

HEADER = """schema_version = 1

[sweep]
name = "tiny"
scene = "oscillating_bubble"
frames = {frames}

[set]
"output.frame_time" = 5e-4
"output.usd" = false
"output.mesh" = false
"geometry.spacing" = 2.5e-3
"""
RECORD = """
[record.pressure]
series = "gas_pressure_excess[0]"
stat = "last"
unit = "Pa"

[record.peak_speed]
series = "max_speed"
stat = "max"
unit = "m/s"

[record.mean_radius]
series = "frame:mean_radius"
stat = "mean"
unit = "m"

[[laws]]
x = "film.thickness"
y = "pressure"
expression = "laplace_pressure(tension, radius) + 0 * x"
constants = { tension = 0.030007, radius = 0.01 }
label = "4 gamma / R"
"""
NO_LAW = RECORD.split("[[laws]]")[0]
TWO_THICKNESSES = """
[vary.grid]
"film.thickness" = [4e-7, 6e-7]
"""
POKE = ('[{time = 0.0, duration = 5e-4, center = [0.0, 0.0, 0.01], radius = 2e-3, '
        'acceleration = [0.0, 0.0, 1e9]}]')


def write(tmp_path, body, frames=2, record=RECORD, name="sweep.toml"):
    path = tmp_path / name
    path.write_text(HEADER.format(frames=frames) + body + record)
    return path


def test_grid_is_every_combination_in_order_with_log_ranges(tmp_path):
    path = write(tmp_path, """
[vary.grid]
"film.thickness" = { start = 1e-7, stop = 3e-6, num = 3, spacing = "log" }
"air.model" = ["none", "bubble"]
""")
    _, cases, scene = load_sweep(path)
    thicknesses = [c["film.thickness"] for c in cases]
    assert scene == "oscillating_bubble"
    assert len(cases) == 6 and [c["air.model"] for c in cases] == ["none", "bubble"] * 3
    assert thicknesses[::2] == pytest.approx([1e-7, math.sqrt(1e-7 * 3e-6), 3e-6], rel=1e-12)


@pytest.mark.parametrize("method", ["latin_hypercube", "random"])
def test_samples_are_reproducible_and_the_hypercube_fills_every_stratum(tmp_path, method):
    def cases(seed):
        path = write(tmp_path, f"""
[vary.sample]
method = "{method}"
count = 8
seed = {seed}
[vary.sample.ranges]
"film.thickness" = {{ low = 1e-7, high = 1e-5, spacing = "log" }}
"solver.courant" = {{ low = 0.2, high = 0.6 }}
""")
        return expand_cases(load_sweep(path)[0])

    first, again, other = cases(3), cases(3), cases(4)
    assert first == again and first != other
    log_h = np.log10([c["film.thickness"] for c in first])
    courant = np.array([c["solver.courant"] for c in first])
    assert np.all((log_h >= -7) & (log_h < -5)) and np.all((courant >= 0.2) & (courant < 0.6))
    strata_h = np.floor((log_h + 7) / 2 * 8).astype(int)
    strata_c = np.floor((courant - 0.2) / 0.4 * 8).astype(int)
    if method == "latin_hypercube":  # one case in each eighth of each range
        assert sorted(strata_h) == list(range(8)) and sorted(strata_c) == list(range(8))
    else:  # independent draws: 8 of 8 distinct eighths in both ranges is unlikely
        assert len(set(strata_h)) < 8 or len(set(strata_c)) < 8


@pytest.mark.parametrize(("body", "record", "words"), [
    ('\n[vary.grid]\n"film.thicknes" = [5e-7]\n', NO_LAW,
     ["case 0", "film.thicknes: unknown key; did you mean 'thickness'?"]),
    ('\n[vary.grid]\n"film.thickness" = []\n', RECORD,
     ['vary.grid."film.thickness": [] is an empty array; allowed: at least one value']),
    ('\n[vary.grid]\n"film.thickness" = 5e-7\n', RECORD,
     ['vary.grid."film.thickness": 5e-07 is a single value; allowed: an array of values or a '
      "range table"]),
    ('\n[vary.grid]\nfilm.thickness = [5e-7]\n', NO_LAW,
     ['vary.grid."film": {\'thickness\': [5e-07]} is a table without start, stop, num',
      'a dotted scene key goes in quotes: "film.thickness" = [...]']),
    ('\n[vary.grid]\n"film.thickness" = { start = 1e-7, stop = 2e-7, num = 0 }\n', RECORD,
     ['vary.grid."film.thickness": num: Input should be greater than or equal to 1']),
    ('\n[vary.sample]\nmethod = "random"\ncount = 2\n'
     'ranges = { "film.thickness" = { low = 5e-7, high = 5e-7 } }\n', RECORD,
     ["vary.sample.ranges.film.thickness", "an empty range"]),
    ('\n[vary.grid]\n"film.thickness" = [5e-7]\n"solver.courant" = { start = 0.1, stop = 0.6, '
     f'num = {MAX_CASES + 1} }}\n', RECORD,
     [f"vary makes {MAX_CASES + 1} cases, more than {MAX_CASES}; pass --yes"]),
    (TWO_THICKNESSES, '\n[record.p]\nseries = "gas_pressure"\nstat = "last"\n',
     ["record.p.series: 'gas_pressure': unknown series; allowed:", "gas_pressure_excess"]),
    (TWO_THICKNESSES, '\n[record.p]\nseries = "max_speed"\nstat = "median"\n',
     ["record.p.stat:", "'median'", "'slope'"]),
    (TWO_THICKNESSES, RECORD.replace("laplace_pressure(", "open("),
     ["laws[0].expression:", "unknown name 'open'", "allowed: numbers"]),
    (TWO_THICKNESSES, RECORD + '\n[record.x]\nseries = "max_speed"\nwindow = 1\n',
     ["record.x.window: unknown key", "allowed: series, stat, from_time"]),
    ('\n[vary]\ngrid = { "film.thickness" = [5e-7] }\n'
     'cases = [{ "film.thickness" = 6e-7 }]\n', RECORD,
     ["vary:", "allowed: exactly one of grid, cases, sample"]),
])
def test_bad_sweep_files_are_refused_with_exit_2(tmp_path, capsys, body, record, words):
    path = write(tmp_path, body, record=record)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    message = capsys.readouterr().err
    assert str(path) in message
    for word in words:
        assert word in message
    assert not (tmp_path / "out").exists()  # refused before anything is written


@pytest.mark.parametrize(("scene", "words"), [
    ("oscillating_bubbl", ["sweep.scene: 'oscillating_bubbl' is neither a scene file nor a "
                           "preset (did you mean 'oscillating_bubble'?)"]),
    ("mine.toml", ["sweep.scene: 'mine.toml': no such scene file", "mine.toml); allowed: a "
                   "preset name or a scene file relative to the sweep file"]),
])
def test_a_missing_base_scene_is_refused_once(tmp_path, capsys, scene, words):
    path = write(tmp_path, TWO_THICKNESSES)
    path.write_text(path.read_text().replace('"oscillating_bubble"', f'"{scene}"'))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    message = capsys.readouterr().err
    assert message.count("\n") == 1 and "case 0" not in message
    for word in words:
        assert word in message


def test_a_scene_file_beside_the_sweep_file_is_the_base(tmp_path):
    (tmp_path / "scenes").mkdir()
    scene = tmp_path / "scenes" / "mine.toml"
    assert main(["scenes", "--export", "oscillating_bubble", str(scene)]) == EXIT_OK
    path = write(tmp_path, TWO_THICKNESSES)
    path.write_text(path.read_text().replace('"oscillating_bubble"', '"scenes/mine.toml"'))
    assert load_sweep(path)[2] == str(scene.resolve())


def test_too_many_cases_run_with_yes(tmp_path):
    path = write(tmp_path, '\n[vary.grid]\n"solver.courant" = { start = 0.1, stop = 0.6, '
                 f'num = {MAX_CASES + 1} }}\n', record=NO_LAW)
    with pytest.raises(SweepError):
        load_sweep(path)
    assert len(load_sweep(path, yes=True)[1]) == MAX_CASES + 1


def test_a_sweep_runs_every_case_records_failures_and_refuses_another_sweeps_folder(
        tmp_path, capsys):
    path = write(tmp_path, f"""
[[vary.cases]]
"film.thickness" = 4e-7
[[vary.cases]]
"film.thickness" = 6e-7
"forces.pokes" = {POKE}
[[vary.cases]]
"film.thickness" = 6e-7
""")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == EXIT_FAILURE  # one case failed
    progress = capsys.readouterr().err
    assert "3/3 done (1 failed), 0 running, 0 waiting" in progress
    rows = {r["case"]: r for r in lamella.sweep(path, out).rows}  # again: nothing left to run
    assert [rows[k]["status"] for k in range(3)] == ["complete", "failed", "complete"]
    assert rows[1]["exit_status"] == 1 and "SimulationError: step 1: speed" in rows[1]["error"]
    for k in (0, 2):
        run = json.loads((out / rows[k]["run_folder"] / "run.json").read_text())
        assert run["status"] == "complete" and len(run["frames"]) == 3
        last = run["frames"][-1]
        assert rows[k]["pressure"] == last["gas_pressure_excess"][0]
        assert rows[k]["peak_speed"] == max(f["max_speed"] for f in run["frames"])
        assert run["scene"]["film"]["thickness"] == rows[k]["film.thickness"]
        assert run["scene"]["geometry"]["spacing"] == 2.5e-3  # [set] reached the case
        assert 0.0099 < rows[k]["mean_radius"] < 0.0101
        assert rows[k]["pressure_law"] == pytest.approx(4 * 0.030007 / 0.01)
        assert rows[k]["wall_s"] > 0
    table = (out / "results.csv").read_text().splitlines()
    assert table[0].startswith("case,status,exit_status,wall_s,film.thickness,forces.pokes,"
                               "pressure,peak_speed,mean_radius,pressure_law,error")
    assert len(table) == 4 and table[2].startswith("1,failed,1,")
    import pyarrow.parquet as pq

    parquet = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["status"] for r in parquet] == ["complete", "failed", "complete"]
    assert parquet[2]["pressure"] == rows[2]["pressure"]
    # the same folder for a sweep with other cases: refused, nothing changed
    other = write(tmp_path, TWO_THICKNESSES, name="other.toml")
    before = (out / "results.csv").read_text()
    assert main(["sweep", str(other), "--out", str(out)]) == EXIT_BAD_INPUT
    assert "holds another sweep ('tiny'" in capsys.readouterr().err
    assert (out / "results.csv").read_text() == before
    # a folder with files of something else
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    assert main(["sweep", str(path), "--out", str(tmp_path / "busy")]) == EXIT_BAD_INPUT
    assert "holds other files (notes.txt)" in capsys.readouterr().err


def test_ctrl_c_stops_cleanly_and_the_same_command_resumes(tmp_path):
    path = write(tmp_path, TWO_THICKNESSES, frames=40)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "lamella", "sweep", str(path), "--out", str(out)]
    env = {**os.environ, "LAMELLA_TEST_DELAY": "frame=0.1"}  # 4 s a case
    child = subprocess.Popen(command, env=env, start_new_session=True, stderr=subprocess.PIPE,
                             text=True)
    deadline = time.monotonic() + 60
    runs = [out / "cases" / f"case_{k:04d}" / "run.json" for k in range(2)]
    while time.monotonic() < deadline:  # until both cases have written a few frames
        if all(r.exists() and len(json.loads(r.read_text())["frames"]) > 5 for r in runs):
            break
        time.sleep(0.1)
    os.killpg(child.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole process group
    assert child.wait(timeout=60) == EXIT_INTERRUPTED
    assert "run the same command again to continue" in child.stderr.read()
    stopped = {}
    for k in range(2):
        case = json.loads((out / "cases" / f"case_{k:04d}" / "case.json").read_text())
        run = json.loads((out / "cases" / f"case_{k:04d}" / "run.json").read_text())
        assert case["status"] == "interrupted" and case["exit_status"] == EXIT_INTERRUPTED
        assert run["status"] == "interrupted" and 0 < run["frames"][-1]["frame"] < 40
        stopped[k] = run["frames"][-1]["frame"]
        assert stopped[k] in run["checkpoints"]  # the checkpoint of the frame it stopped at
    assert subprocess.run(command, capture_output=True).returncode == EXIT_OK
    resumed = lamella.sweep(path, out).rows
    assert [r["status"] for r in resumed] == ["complete", "complete"]
    for k in range(2):
        run = json.loads((out / "cases" / f"case_{k:04d}" / "run.json").read_text())
        # resumed from its checkpoint, not started again: the interrupt's checkpoint is kept
        assert [f["frame"] for f in run["frames"]] == list(range(41))
        assert stopped[k] in run["checkpoints"]
    # the resumed case ends where an uninterrupted run of it ends
    fresh = lamella.sweep(write(tmp_path, '\n[vary.grid]\n"film.thickness" = [4e-7]\n',
                                frames=40, name="fresh.toml"), tmp_path / "fresh").rows[0]
    assert fresh["pressure"] == resumed[0]["pressure"]
    assert fresh["peak_speed"] == resumed[0]["peak_speed"]


def test_local_workers_run_one_numba_thread_each(tmp_path):
    path = write(tmp_path, TWO_THICKNESSES)
    result = lamella.sweep(path, tmp_path / "out")
    cases = [json.loads((tmp_path / "out" / r["run_folder"] / "case.json").read_text())
             for r in result.rows]
    assert [c["status"] for c in cases] == ["complete", "complete"]
    assert all(c["numba_max_threads"] == 1 and c["numba_threads"] == 1 for c in cases)
    assert all(c["worker_pid"] != os.getpid() for c in cases)


def test_the_same_sweep_runs_unchanged_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")  # lamella[sweep], installed by make test
    path = write(tmp_path, TWO_THICKNESSES)
    local = lamella.sweep(path, tmp_path / "local").rows
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None,
                                  env={"NUMBA_NUM_THREADS": "1"}) as cluster:
        address = cluster.scheduler_address
        assert main(["sweep", str(path), "--out", str(tmp_path / "dask"), "--cluster",
                     address, "--quiet"]) == EXIT_OK
        with distributed.Client(address) as client:
            worker_pids = set(client.run(os.getpid).values())
    rows = lamella.sweep(path, tmp_path / "dask").rows  # resumes: all complete, nothing to run
    cases = [json.loads((tmp_path / "dask" / r["run_folder"] / "case.json").read_text())
             for r in rows]
    assert [r["status"] for r in rows] == ["complete", "complete"]
    assert len(worker_pids) == 2 and os.getpid() not in worker_pids
    assert all(c["worker_pid"] in worker_pids for c in cases)  # ran in the cluster's workers
    assert all(c["numba_threads"] == 1 and c["numba_max_threads"] == 1 for c in cases)
    for mine, theirs in zip(local, rows, strict=True):  # the same cases give the same numbers
        assert theirs["pressure"] == mine["pressure"]
        assert theirs["peak_speed"] == mine["peak_speed"]


def test_diagnostics_named_by_the_summaries_are_those_of_a_run():
    from lamella.scene import load_scene
    from lamella.scene.builders import build_simulation

    sim = build_simulation(load_scene("oscillating_bubble", {"geometry.spacing": 2.5e-3}))
    numeric = {k for k, v in sim.diagnostics().items() if not isinstance(v, str)}
    assert set(DIAGNOSTICS) == numeric


def test_plot_draws_the_summary_and_the_law(tmp_path, capsys):
    path = write(tmp_path, TWO_THICKNESSES)
    out = tmp_path / "out"
    lamella.sweep(path, out)
    assert main(["sweep", "plot", str(out), "--x", "film.thickness", "--y", "pressure"]) == 0
    png = out / "plot_pressure_vs_film.thickness.png"
    svg = png.with_suffix(".svg")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    text = svg.read_text()
    assert "<svg" in text and "4 gamma / R" in text and "lamella (2 cases)" in text
    assert main(["sweep", "plot", str(out), "--x", "film.thickness", "--y", "speed"]) == 2
    assert "--y 'speed': not a summary" in capsys.readouterr().err
    assert main(["sweep", "plot", str(out), "--x", "geometry.radius", "--y", "pressure"]) == 2
    assert "--x 'geometry.radius': not a varied key" in capsys.readouterr().err


def test_the_example_sweep_files_are_valid():
    examples = sorted((Path(__file__).parents[2] / "examples" / "sweeps").glob("*.toml"))
    assert len(examples) >= 3
    for example in examples:
        spec, cases, _ = load_sweep(example)
        assert len(cases) >= 3 and spec.record, example


def test_measurements_find_a_known_frequency_slope_and_hole():
    from lamella.measure import hole_radius, oscillation_frequency
    from lamella.sweeps.summaries import _statistic

    times = np.linspace(0.0, 0.05, 400)  # s
    omega = 2 * np.pi * 97.0  # rad/s
    signal = 3e-4 * np.cos(omega * times + 0.3) + 1e-3  # m, with an offset
    assert oscillation_frequency(times, signal) == pytest.approx(omega, rel=2e-3)
    assert _statistic("frequency", times, signal) == pytest.approx(97.0, rel=2e-3)
    assert math.isnan(oscillation_frequency(times[:5], signal[:5]))  # no crossing
    assert _statistic("slope", times, 4.5 * times + 2.0) == pytest.approx(4.5)
    ring = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.linspace(0, 6, 7)])
    centre = np.array([1e-3, 0.0, 0.0])
    positions = np.vstack([2e-3 * ring, 5e-3 * ring]) + centre
    assert hole_radius(positions, centre) == pytest.approx(2e-3)


@pytest.mark.parametrize("expression", ["__import__('os').getcwd()", "x.real", "open('f')",
                                        "(lambda: 1)()", "tension"])
def test_a_law_cannot_run_code_or_use_unknown_names(tmp_path, expression):
    from lamella.sweeps.laws import check_expression, evaluate

    assert check_expression(expression, {"x"}) is not None
    with pytest.raises((ValueError, TypeError)):
        evaluate(expression, {"x": 1.0})
    assert evaluate("taylor_culick_speed(0.03, 1000.0, x)", {"x": 5e-7}) == pytest.approx(
        math.sqrt(2 * 0.03 / (1000.0 * 5e-7)))


def test_a_summary_that_cannot_be_computed_is_nan_with_a_note(tmp_path):
    path = write(tmp_path, '\n[vary.grid]\n"output.vtk" = [false]\n', record="""
[record.radius]
series = "frame:mean_radius"
stat = "last"

[record.frequency]
series = "max_speed"
stat = "frequency"
from_time = 1.0

[record.pressure]
series = "gas_pressure_excess[0]"
stat = "last"
""")
    row = lamella.sweep(path, tmp_path / "out").rows[0]
    assert row["status"] == "complete" and row["exit_status"] == 0  # the run itself is fine
    assert math.isnan(row["radius"]) and math.isnan(row["frequency"])
    assert math.isfinite(row["pressure"])
    assert "radius: frame:mean_radius cannot be read" in row["notes"]
    assert "frequency: frequency of max_speed over 0 frames is not defined" in row["notes"]


def test_a_changed_record_is_summarised_again_without_running_again(tmp_path, capsys):
    path = write(tmp_path, TWO_THICKNESSES, record=NO_LAW)
    out = tmp_path / "out"
    first = lamella.sweep(path, out).rows
    run_json = (out / "cases" / "case_0000" / "run.json").read_bytes()
    path.write_text(path.read_text() + '\n[record.steps]\nseries = "steps"\nstat = "last"\n')
    assert main(["sweep", str(path), "--out", str(out)]) == EXIT_OK
    assert "cases to run" not in capsys.readouterr().err  # nothing ran
    again = lamella.sweep(path, out).rows
    assert (out / "cases" / "case_0000" / "run.json").read_bytes() == run_json
    steps = json.loads(run_json)["frames"][-1]["steps"]
    assert again[0]["steps"] == steps > 0
    assert again[0]["pressure"] == first[0]["pressure"]
    assert again[0]["wall_s"] == first[0]["wall_s"]
