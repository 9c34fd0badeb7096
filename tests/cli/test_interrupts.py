"""Runs that never lie (issue 11, classes 1-4, 6, 7): real SIGINT and SIGKILL sent to a real
``lamella run`` process at moments spread over steps, frame writes, checkpoint writes and the
``run.json`` rewrite (widened by the runner's ``LAMELLA_TEST_DELAY`` hook); every interrupted and
resumed run must equal an uninterrupted one byte for byte in every frame file and ``.pvd``, and
in ``run.json``'s frames. Also: the folder lock, stale temporaries, and messages that are true of
what is on disk."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lamella import runner
from lamella.cli import main
from lamella.scene import load_scene

SETTINGS = {"geometry.spacing": 2e-3, "output.frames": 6, "output.frame_time": 2e-4,
            "solver.max_dt": 5e-5, "output.checkpoint_every": 2,
            "output.usd": False}  # 314 particles, 4 steps per frame


def overrides(settings: dict) -> list[str]:
    """``--set key=value`` arguments of ``settings``."""
    return [arg for key, value in settings.items()
            for arg in ("--set", f"{key}={json.dumps(value)}")]


def command(out: Path, *extra: str, settings: dict = SETTINGS) -> list[str]:
    return [sys.executable, "-m", "lamella", "run", "oscillating_bubble", *overrides(settings),
            "--out", str(out), "--quiet", *extra]


def start(out: Path, delay: str, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "LAMELLA_TEST_DELAY": delay}
    return subprocess.Popen(command(out, *extra), env=env, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, process: subprocess.Popen, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not path.exists():
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.01)


def outputs(folder: Path) -> dict[str, bytes]:
    """Every frame file and .pvd of a run folder, by name."""
    files = sorted((folder / "frames").glob("*")) + sorted(folder.glob("*.pvd"))
    return {str(p.relative_to(folder)): p.read_bytes() for p in files}


def frames_of(folder: Path) -> list[dict]:
    return json.loads((folder / "run.json").read_text())["frames"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The uninterrupted run."""
    out = tmp_path_factory.mktemp("reference") / "run"
    subprocess.run(command(out), check=True)
    return out


def assert_same_run(folder: Path, reference: Path) -> None:
    got, want = outputs(folder), outputs(reference)
    assert sorted(got) == sorted(want)
    different = [name for name in want if got[name] != want[name]]
    assert not different, different
    assert frames_of(folder) == frames_of(reference)
    assert json.loads((folder / "run.json").read_text())["status"] == "complete"
    assert not list(folder.rglob(".*.tmp-*"))


# (what is slowed, the file after which the signal is sent, seconds after it appears)
MOMENTS = [
    ("step=0.05", "frames/frame_00002.vtp", 0.1),  # during frame 3's steps
    ("frame=0.6", "frames/frame_00002.vtp", 0.3),  # while frame 3's files are being written
    ("checkpoint=0.6", "checkpoints/checkpoint_00002.npz", 0.3),  # during checkpoint 4
    ("record=0.6", "checkpoints/checkpoint_00002.npz", 0.2),  # before run.json lists frame 2
    ("frame=0.3", "run.json", 0.0),  # the first moments after frame 0
]


@pytest.mark.parametrize(("delay", "after", "wait"), MOMENTS,
                         ids=[f"{d}-{Path(a).name}" for d, a, _ in MOMENTS])
def test_ctrl_c_at_any_moment_resumes_to_the_same_run(tmp_path, reference, delay, after, wait):
    out = tmp_path / "run"
    process = start(out, delay)
    wait_for(out / after, process)
    time.sleep(wait)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err and "SystemError" not in err, err
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "interrupted"
    last = record["frames"][-1]["frame"]
    # the message is true: the checkpoint it names holds the frame it names, the last complete
    assert f"frames 0-{last} are complete" in err and f"holds frame {last}" in err, err
    path = Path(record["interrupted_checkpoint"])
    assert path.name == f"checkpoint_{last:05d}.npz" and path.exists()
    assert not list(out.rglob(".*.tmp-*"))
    resumed = subprocess.run(command(out, "--resume"), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_run(out, reference)


KILLS = [
    ("step=0.05", "frames/frame_00003.vtp", 0.1),
    ("frame=0.6", "frames/frame_00002.vtp", 0.3),
    ("checkpoint=0.6", "checkpoints/checkpoint_00002.npz", 0.3),
    # between a checkpoint's rename and the run.json that lists its frame
    ("record=0.6", "checkpoints/checkpoint_00004.npz", 0.2),
]


@pytest.mark.parametrize(("delay", "after", "wait"), KILLS,
                         ids=[f"{d}-{Path(a).name}" for d, a, _ in KILLS])
def test_kill_9_at_any_moment_resumes_to_the_same_run(tmp_path, reference, delay, after, wait):
    out = tmp_path / "run"
    process = start(out, delay)
    wait_for(out / after, process)
    time.sleep(wait)
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=60)
    resumed = subprocess.run(command(out, "--resume"), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_run(out, reference)


def test_a_run_folder_is_locked_while_a_run_uses_it(tmp_path):
    out = tmp_path / "run"
    process = start(out, "step=0.5")  # 24 steps: 12 s, longer than the three tries below
    try:
        wait_for(out / "run.json", process)
        for extra in ((), ("--overwrite",), ("--resume",)):
            second = subprocess.run(command(out, *extra), capture_output=True, text=True)
            assert second.returncode == 2, second.stderr
            assert f"in use by lamella process {process.pid}" in second.stderr
        assert (out / "frames" / "frame_00000.vtp").exists()  # --overwrite deleted nothing
    finally:
        process.send_signal(signal.SIGKILL)
        process.communicate(timeout=60)
    # the killed run's lock died with it: the folder can be resumed
    resumed = subprocess.run(command(out, "--resume"), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr


def test_a_resume_removes_the_temporaries_a_killed_run_left(tmp_path):
    out = tmp_path / "run"
    scene = load_scene("oscillating_bubble", SETTINGS)
    runner.run(scene, out, 2)
    left = [out / "frames" / ".frame_00003.vtp.tmp-99999-0a1b2c3d",
            out / ".run.json.tmp-99999-0a1b2c3d",
            out / "checkpoints" / ".checkpoint_00004.npz.tmp-99999-0a1b2c3d"]
    for path in left:
        path.write_bytes(b"half")
    runner.run(scene, out, 3, resume=True)
    assert not any(path.exists() for path in left)


def cli(*args: str) -> int:
    return main(["run", "oscillating_bubble", *overrides(SETTINGS), *args])


def test_ctrl_c_before_the_first_frame_says_nothing_was_written(tmp_path, monkeypatch, capsys):
    def interrupted(scene):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "build_simulation", interrupted)
    assert cli("--out", str(tmp_path / "run")) == 130
    err = capsys.readouterr().err
    assert "nothing new was written" in err and "checkpoint" not in err
    assert not list((tmp_path / "run" / "checkpoints").glob("*.npz"))


def test_a_write_error_on_frame_0_says_no_frame_is_complete(tmp_path, monkeypatch, capsys):
    from lamella.io import recorder

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(recorder, "write_vtp", full)
    assert cli("--out", str(tmp_path / "run")) == 1
    err = capsys.readouterr().err
    assert "No space left on device" in err and "no frame of this run is complete" in err
    assert "kept" not in err


class ClosedPipe:
    """A stdout whose reader went away (``lamella schema | head``)."""

    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        pass


def test_a_closed_pipe_is_not_reported_as_a_write_failure(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(["schema"]) == 1
    err = capsys.readouterr().err
    assert "cannot write" not in err and "kept" not in err and "frame" not in err, err


def test_resume_adds_the_frame_a_checkpoint_holds_that_run_json_does_not_list(tmp_path):
    """kill -9 between a checkpoint's rename and the run.json that lists its frame, made
    exactly: a complete run whose run.json is put back one frame."""
    scene = load_scene("oscillating_bubble", SETTINGS)
    runner.run(scene, tmp_path / "full", 4)
    out = tmp_path / "run"
    runner.run(scene, out, 4)
    record = json.loads((out / "run.json").read_text())
    record["frames"] = record["frames"][:-1]  # frame 4's files and checkpoint are on disk
    record["checkpoints"] = record["checkpoints"][:-1]
    record["status"] = "running"
    (out / "run.json").write_text(json.dumps(record))
    runner.run(scene, out, 4, resume=True)
    assert outputs(out) == outputs(tmp_path / "full")
    assert frames_of(out) == frames_of(tmp_path / "full")


def test_ctrl_c_while_the_kernels_run(tmp_path):
    """No delay at all, and a film whose steps are mostly Numba kernels (804 particles, 10
    steps per frame): the signal lands in a kernel most of the time; it must wait for the step's
    end (before: SystemError from the kernel's dispatcher, exit 1, no checkpoint)."""
    heavier = {**SETTINGS, "geometry.spacing": 1.25e-3, "solver.max_dt": 2e-5}
    subprocess.run(command(tmp_path / "reference", settings=heavier), check=True)
    out = tmp_path / "run"
    process = subprocess.Popen(command(out, settings=heavier), stderr=subprocess.PIPE,
                               text=True)
    wait_for(out / "frames" / "frame_00001.vtp", process)
    time.sleep(0.15)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err and "SystemError" not in err, err
    resumed = subprocess.run(command(out, "--resume", settings=heavier), capture_output=True,
                             text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert_same_run(out, tmp_path / "reference")
