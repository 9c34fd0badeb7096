"""Damaged run folders (issue 11, class 10): a run.json that is truncated, empty, binary or not
lamella's, and checkpoints crafted with a recomputed checksum (missing or unknown arrays, wrong
dtypes and shapes, NaN, absurd frame numbers), are refused with one line and exit 2."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

import lamella.runner as runner
from lamella.cli import main
from lamella.io import checkpoint
from lamella.io.checkpoint import CheckpointError, load_checkpoint
from lamella.io.runrecord import RunRecordError, read_run_record
from lamella.scene import load_scene
from lamella.scene.builders import build_simulation

TINY = {"geometry.spacing": 2e-3, "output.frames": 3, "output.frame_time": 2e-4}
SETS = [a for key, value in TINY.items() for a in ("--set", f"{key}={value}")]


def scene():
    return load_scene("oscillating_bubble", TINY)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("damaged") / "run"
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--out", str(out),
                 "--frames", "2"]) == 0
    return out


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


RECORDS = {
    "truncated": lambda text: text[: len(text) // 2],
    "empty": lambda text: "",
    "whitespace": lambda text: "  \n",
    "binary": lambda text: "\x00\xff\xfe" * 100,
    "a list": lambda text: "[1, 2, 3]",
    "no scene": lambda text: json.dumps({k: v for k, v in json.loads(text).items()
                                         if k != "scene"}),
    "bad frames": lambda text: json.dumps({**json.loads(text), "frames": [{"frame": "x"}]}),
    "nested": lambda text: "[" * 100_000,
}


@pytest.mark.parametrize("damage", sorted(RECORDS))
def test_a_damaged_run_json_is_one_line(tmp_path, run_folder, capsys, damage):
    out = tmp_path / "run"
    out.mkdir()
    text = (run_folder / "run.json").read_text()
    data = RECORDS[damage](text)
    (out / "run.json").write_bytes(data.encode("latin-1") if damage == "binary"
                                   else data.encode())
    with pytest.raises(RunRecordError, match=r"run\.json"):
        read_run_record(out / "run.json")
    assert main(["info", str(out)]) == 2
    _one_line_error(capsys, "run.json")


def test_info_of_a_good_and_a_missing_run(run_folder, tmp_path, capsys):
    assert read_run_record(run_folder / "run.json")["status"] == "complete"
    assert main(["info", str(run_folder)]) == 0
    out = capsys.readouterr().out
    assert "frames       3 (0 to 2)" in out and "frames/film_*.usdc (3)" in out
    assert main(["info", str(tmp_path)]) == 2
    _one_line_error(capsys, "does not exist")
    assert main(["info", str(tmp_path / "nowhere")]) == 2
    _one_line_error(capsys, "no such run folder")


def test_resume_with_a_damaged_run_json_is_one_line(tmp_path, run_folder, capsys):
    # runner.run reads run.json through read_run_record
    out = tmp_path / "run"
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--out", str(out),
                 "--frames", "1"]) == 0
    text = (out / "run.json").read_text()
    (out / "run.json").write_text(text[: len(text) // 3])
    capsys.readouterr()
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--out", str(out),
                 "--frames", "2", "--resume"]) == 2
    _one_line_error(capsys, "run.json")


def _load(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    meta = json.loads(arrays.pop("meta").tobytes().decode())
    arrays.pop("digest")
    return arrays, meta


def _craft(path: Path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Write ``arrays`` and ``meta`` as a checkpoint with a correct checksum."""
    text = json.dumps(meta, sort_keys=True)
    digest = checkpoint.checkpoint_digest(arrays, text)
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.frombuffer(text.encode(), dtype=np.uint8),
             digest=np.frombuffer(digest.encode(), dtype=np.uint8), **arrays)
    path.write_bytes(buffer.getvalue())


def _nan_positions(a, m):
    a["positions"] = a["positions"].copy()
    a["positions"][5, 1] = np.nan


def _inf_field(a, m):
    a["field_areas"] = np.full_like(a["field_areas"], np.inf)


CRAFTED = {
    "missing positions": (lambda a, m: a.pop("positions"), "no array positions"),
    "missing droplet array": (lambda a, m: a.pop("droplet_volumes"), "droplet_volumes"),
    "missing gas indices": (lambda a, m: a.pop("gas0_particles"), "gas0_particles"),
    "missing one field": (lambda a, m: a.pop("field_defects"), "field_defects"),
    "unknown array": (lambda a, m: a.update(extra=np.zeros(3)), "unknown array extra"),
    "positions (N, 2)": (lambda a, m: a.update(positions=a["positions"][:, :2].copy()),
                         "positions has shape"),
    "volumes too short": (lambda a, m: a.update(volumes=a["volumes"][:-1].copy()),
                          "volumes has shape"),
    "flags float": (lambda a, m: a.update(flags=a["flags"].astype(np.float64)),
                    "flags has dtype float64"),
    "positions float32": (lambda a, m: a.update(positions=a["positions"].astype(np.float32)),
                          "positions has dtype float32"),
    "NaN position": (_nan_positions, "positions is not finite at row 5"),
    "inf field": (_inf_field, "field_areas is not finite"),
    "negative volume": (lambda a, m: a.update(volumes=-a["volumes"]), "volumes"),
    "gas index out of range": (lambda a, m: a.update(gas0_particles=a["gas0_particles"] + 10**6),
                               "indices outside"),
    "absurd frame": (lambda a, m: m.update(frame=10**12), "frame is 1000000000000"),
    "negative frame": (lambda a, m: m.update(frame=-1), "frame is -1"),
    "frame not the name's": (lambda a, m: m.update(frame=1), "its name says frame 2"),
    "frame a float": (lambda a, m: m.update(frame=2.0), "frame is 2.0"),
    "no steps": (lambda a, m: m.pop("steps"), "meta lacks steps"),
    "time NaN": (lambda a, m: m.update(time=float("nan").hex()), "time is nan"),
    "time not hex": (lambda a, m: m.update(time="soon"), "time is 'soon'"),
    "negative dt": (lambda a, m: m.update(dt=(-1.0).hex()), "dt is -1.0"),
    "events not counts": (lambda a, m: m.update(events={"ruptures": "many"}), "events"),
    "gas value NaN": (lambda a, m: m["gas"][0].update(volume="nan"), "gas[0].volume"),
    "gas entry short": (lambda a, m: m["gas"][0].pop("constant"), "gas[0] lacks"),
    "random state bad": (lambda a, m: m.update(random_state={"bit_generator": "nope"}),
                         "not a valid lamella checkpoint"),
    "spacing zero": (lambda a, m: m.update(spacing=0.0), "spacing is 0.0"),
}


@pytest.mark.parametrize("case", sorted(CRAFTED))
def test_a_crafted_checkpoint_with_a_good_checksum_is_refused(tmp_path, run_folder, case):
    arrays, meta = _load(run_folder / "checkpoints" / "checkpoint_00002.npz")
    change, message = CRAFTED[case]
    change(arrays, meta)
    path = tmp_path / "checkpoint_00002.npz"
    _craft(path, arrays, meta)
    sim = build_simulation(scene())
    with pytest.raises(CheckpointError) as error:
        load_checkpoint(path, sim.model, runner.scene_hash(scene()), tuple(sim.events))
    text = str(error.value)
    assert message in text and "checkpoint_00002.npz" in text and "\n" not in text


def test_the_untouched_checkpoint_loads_and_the_time_matches_the_frame(tmp_path, run_folder):
    path = run_folder / "checkpoints" / "checkpoint_00002.npz"
    sim = build_simulation(scene())
    digest = runner.scene_hash(scene())
    state, frame = load_checkpoint(path, sim.model, digest, tuple(sim.events),
                                   frame_time=TINY["output.frame_time"])
    assert frame == 2 and state.film.count == sim.state.count
    arrays, meta = _load(path)
    meta["time"] = (3 * TINY["output.frame_time"]).hex()
    crafted = tmp_path / "checkpoint_00002.npz"
    _craft(crafted, arrays, meta)
    load_checkpoint(crafted, sim.model, digest)  # without frame_time: not checked
    with pytest.raises(CheckpointError, match="frame 2 at t = "):
        load_checkpoint(crafted, sim.model, digest, frame_time=TINY["output.frame_time"])


def test_resume_from_a_crafted_checkpoint_is_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--out", str(out),
                 "--frames", "2"]) == 0
    path = out / "checkpoints" / "checkpoint_00002.npz"
    arrays, meta = _load(path)
    _nan_positions(arrays, meta)
    _craft(path, arrays, meta)
    capsys.readouterr()
    assert main(["run", "oscillating_bubble", "--quiet", *SETS, "--out", str(out),
                 "--frames", "3", "--resume"]) == 2
    _one_line_error(capsys, "checkpoint_00002.npz", "not finite")
