"""Running a sweep into its folder: every case into its own run folder, one table of the cases
and their results, resumable.

The sweep folder holds ``sweep.json`` (the sweep: its file, the cases, the hash of what decides
the runs), ``cases/case_NNNN/`` (a ``lamella run`` folder each, with ``case.json``: the case's
status, exit status, error, wall time and summaries), ``results.csv`` and ``results.parquet``
(one row per case) and, with [convergence], ``convergence.json``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from pathlib import Path

from lamella.sweeps.engine import STOP_NAME, open_engine, run_case
from lamella.sweeps.spec import SweepError, SweepFile, load_sweep, record_hash, runs_hash

__all__ = ["SweepResult", "collect_rows", "read_manifest", "sweep"]

MANIFEST = "sweep.json"


class SweepResult:
    """What ``sweep`` did: ``rows`` (one dict per case, the table's), ``interrupted`` (Ctrl-C
    stopped it), ``folder``, ``convergence`` (the observed order, or None)."""

    def __init__(self, rows: list[dict], interrupted: bool, folder: Path,
                 convergence: dict | None) -> None:
        self.rows, self.interrupted, self.folder = rows, interrupted, folder
        self.convergence = convergence

    @property
    def failed(self) -> int:
        return sum(r["status"] == "failed" for r in self.rows)

    @property
    def complete(self) -> int:
        return sum(r["status"] == "complete" for r in self.rows)


def read_manifest(folder: Path) -> dict:
    """The sweep folder's ``sweep.json``; SweepError if there is none or it is unreadable."""
    path = Path(folder) / MANIFEST
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{folder}: not a sweep folder (no {MANIFEST})") from None
    except (OSError, ValueError) as exc:
        raise SweepError(f"{path}: cannot be read ({exc})") from None


def _check_folder(out: Path, digest: str, name: str, source: str) -> None:
    """Refuse an output folder that holds another sweep or other files (SweepError)."""
    if not out.exists():
        return
    if not out.is_dir():
        raise SweepError(f"--out {out}: not a folder; allowed: a new or empty folder, or this "
                         "sweep's folder (to resume it)")
    if (out / MANIFEST).exists():
        old = read_manifest(out)
        if old.get("runs_hash") != digest:
            raise SweepError(
                f"--out {out}: holds another sweep ({old.get('name')!r} from "
                f"{old.get('sweep_file')}, {len(old.get('cases', []))} cases); its scene, "
                f"[set] or cases differ from those of {source} ({name!r}); allowed: a new or "
                "empty folder, or the folder of this same sweep (to resume it)")
        return
    others = [p.name for p in out.iterdir() if p.name != ".lamella.lock"]
    if others:
        raise SweepError(f"--out {out}: holds other files ({', '.join(sorted(others)[:3])}) "
                         "and no sweep.json; allowed: a new or empty folder, or a sweep's "
                         "folder (to resume it)")


def _row(result: dict, keys: list[str], spec: SweepFile, folder: str) -> dict:
    from lamella.sweeps.laws import evaluate

    row = {"case": result["case"], "status": result["status"],
           "exit_status": result["exit_status"], "wall_s": result.get("wall_s", math.nan)}
    for key in keys:
        row[key] = result["parameters"].get(key)
    for name in spec.record:
        row[name] = result.get("summaries", {}).get(name, math.nan)
    for law in spec.laws:
        x = row.get(law.x)
        try:
            row[f"{law.y}_law"] = evaluate(law.expression, {"x": float(x), **law.constants})
        except (TypeError, ValueError, ArithmeticError):
            row[f"{law.y}_law"] = math.nan
    row["error"] = result.get("error", "")
    row["notes"] = "; ".join(result.get("notes", []))
    row["run_folder"] = folder
    return row


def _cell(value):
    if isinstance(value, list | tuple | dict):
        return json.dumps(value)
    return value


def _write_tables(out: Path, rows: list[dict]) -> list[Path]:
    from lamella.io.atomic import atomic_write_bytes, atomic_write_text

    columns = list(rows[0]) if rows else []
    text = io.StringIO()
    writer = csv.DictWriter(text, columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows({k: _cell(v) for k, v in row.items()} for row in rows)
    atomic_write_text(out / "results.csv", text.getvalue())
    written = [out / "results.csv"]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # the CSV is the table; Parquet needs lamella[sweep]
        return written
    table = pa.Table.from_pylist([{k: _cell(v) for k, v in row.items()} for row in rows])
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    atomic_write_bytes(out / "results.parquet", sink.getvalue().to_pybytes())
    written.append(out / "results.parquet")
    return written


def convergence_order(spec: SweepFile, rows: list[dict]) -> dict | None:
    """The observed order of [convergence]: the slope of log |summary - reference| against
    log key over the complete cases (least squares), and the order between each neighbouring
    pair; None without [convergence]."""
    import numpy as np

    from lamella.sweeps.laws import evaluate

    c = spec.convergence
    if c is None:
        return None
    exact = evaluate(c.reference, dict(c.constants))
    points = sorted((float(r[c.key]), abs(float(r[c.summary]) - exact)) for r in rows
                    if r["status"] == "complete" and math.isfinite(float(r[c.summary])))
    result = {"key": c.key, "summary": c.summary, "reference": exact,
              "points": [{"key": x, "error": e} for x, e in points]}
    usable = [(x, e) for x, e in points if e > 0]
    if len(usable) >= 2:
        x, e = np.log([p[0] for p in usable]), np.log([p[1] for p in usable])
        result["observed_order"] = float(np.polyfit(x, e, 1)[0])
        result["pairwise_orders"] = [float((e[k + 1] - e[k]) / (x[k + 1] - x[k]))
                                     for k in range(len(x) - 1)]
    else:
        result["observed_order"] = math.nan
    return result


def collect_rows(folder: str | Path) -> tuple[dict, SweepFile, list[dict]]:
    """The manifest, the sweep and the rows of a sweep folder, from its cases' ``case.json``
    (a case without one: status 'pending')."""
    folder = Path(folder)
    manifest = read_manifest(folder)
    spec = SweepFile.model_validate(manifest["spec"])
    rows = []
    for case in manifest["cases"]:
        path = folder / case["folder"] / "case.json"
        try:
            result = json.loads(path.read_text())
        except (OSError, ValueError):
            result = {"case": case["case"], "parameters": case["parameters"],
                      "status": "pending", "exit_status": None}
        rows.append(_row(result, manifest["keys"], spec, case["folder"]))
    return manifest, spec, rows


class _Progress:
    def __init__(self, total: int, done: int, failed: int, slots: int, quiet: bool,
                 stream) -> None:
        self.total, self.done, self.failed, self.slots = total, done, failed, slots
        self.quiet, self.stream = quiet, stream
        self.start, self.walls = time.perf_counter(), []

    def show(self, running: int) -> None:
        if self.quiet:
            return
        elapsed = time.perf_counter() - self.start
        left = self.total - self.done
        if self.walls:
            eta = f", about {sum(self.walls) / len(self.walls) * left / self.slots:.0f} s left"
        else:
            eta = ""
        print(f"lamella sweep: {self.done}/{self.total} done ({self.failed} failed), "
              f"{running} running, {left - running} waiting; {elapsed:.0f} s{eta}",
              file=self.stream, flush=True)


def sweep(file: str | Path, out: str | Path, *, cluster=None, workers: int | None = None,
          threads: int = 1, yes: bool = False, retry_failed: bool = False, quiet: bool = True,
          stream=None) -> SweepResult:
    """Run the sweep file ``file`` into the folder ``out``: each case into
    ``out/cases/case_NNNN`` (a ``lamella run`` folder), then ``out/results.csv`` and
    ``out/results.parquet``. Runs on this machine (``workers`` processes, default one per core,
    ``threads`` Numba threads each) or, with ``cluster`` (a Dask scheduler address or a
    ``distributed.Client``), on that cluster (``out`` must then be on a file system its workers
    share).

    Running it again resumes: complete cases are skipped (their summaries computed again only
    if [record] changed), failed ones too unless ``retry_failed`` (then started afresh),
    interrupted ones continue from their checkpoints. Ctrl-C stops every running case after its
    current frame with a checkpoint (``SweepResult.interrupted``). SweepError (exit 2) for a bad
    sweep file, more than ``spec.MAX_CASES`` cases without ``yes``, or an ``out`` holding
    another sweep or other files. Progress (cases done, running, failed, time left) goes to
    ``stream`` (default stderr) unless ``quiet``."""
    from lamella.io.atomic import atomic_write_text
    from lamella.runner import _FolderLock
    from lamella.sweeps.summaries import summarize

    stream = sys.stderr if stream is None else stream
    file, out = Path(file), Path(out)
    spec, cases, scene = load_sweep(file, yes=yes)
    digest = runs_hash(spec, cases, scene)
    _check_folder(out, digest, spec.sweep.name, str(file))
    keys = list(dict.fromkeys(k for case in cases for k in case))
    manifest = {"name": spec.sweep.name, "sweep_file": str(file.resolve()), "scene": scene,
                "runs_hash": digest, "keys": keys, "spec": spec.model_dump(mode="json"),
                "cases": [{"case": k, "folder": f"cases/case_{k:04d}", "parameters": case}
                          for k, case in enumerate(cases)]}
    out.mkdir(parents=True, exist_ok=True)
    with _FolderLock(out):
        (out / STOP_NAME).unlink(missing_ok=True)
        atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=1, default=str) + "\n")
        results, todo = {}, []
        summaries_hash = record_hash(spec)
        for entry in manifest["cases"]:
            folder = out / entry["folder"]
            try:
                old = json.loads((folder / "case.json").read_text())
            except (OSError, ValueError):
                old = None
            if old and old["status"] == "complete":
                if old.get("record_hash") != summaries_hash:  # [record] changed: summarise again
                    from lamella.io.runrecord import read_run_record

                    record = read_run_record(folder / "run.json")
                    old["summaries"], old["notes"] = summarize(folder, record, spec.record)
                    old["record_hash"] = summaries_hash
                    atomic_write_text(folder / "case.json", json.dumps(old, indent=1) + "\n")
                results[entry["case"]] = old
            elif old and old["status"] == "failed" and not retry_failed:
                results[entry["case"]] = old
            else:
                restart = bool(old and old["status"] == "failed")
                todo.append({"index": entry["case"], "folder": str(folder.resolve()),
                             "scene": scene, "quality": spec.sweep.quality,
                             "overrides": {**spec.set, **entry["parameters"]},
                             "parameters": entry["parameters"], "frames": spec.sweep.frames,
                             "threads": threads, "restart": restart,
                             "summaries": dict(spec.record), "record_hash": summaries_hash,
                             "stop": str((out / STOP_NAME).resolve())})
        interrupted = False
        if todo:
            interrupted = _run_cases(todo, results, len(cases), cluster, workers, threads,
                                     quiet, stream, out)
        rows = [_row(results.get(e["case"], {"case": e["case"], "parameters": e["parameters"],
                                             "status": "pending", "exit_status": None}),
                     keys, spec, e["folder"]) for e in manifest["cases"]]
        _write_tables(out, rows)
        order = convergence_order(spec, rows)
        if order is not None:
            atomic_write_text(out / "convergence.json", json.dumps(order, indent=1) + "\n")
        (out / STOP_NAME).unlink(missing_ok=True)
    return SweepResult(rows, interrupted, out, order)


def _run_cases(todo: list[dict], results: dict, total: int, cluster, workers, threads, quiet,
               stream, out: Path) -> bool:
    """Run ``todo`` on the engine, at most one case per slot at a time; True if Ctrl-C
    stopped it."""
    engine = open_engine(cluster, workers, threads)
    done = len(results)
    failed = sum(r["status"] == "failed" for r in results.values())
    progress = _Progress(total, done, failed, engine.slots, quiet, stream)
    if not quiet:
        resumed = sum(Path(t["folder"], "run.json").is_file() and not t["restart"] for t in todo)
        print(f"lamella sweep: {len(todo)} of {total} cases to run ({resumed} to resume from "
              f"their checkpoints) on {engine.where}", file=stream, flush=True)
    queue, running = list(todo), {}

    def collect(future) -> None:
        task = running.pop(future)
        try:
            result = future.result()
        except Exception as exc:  # the worker itself died (killed, out of memory)
            result = {"case": task["index"], "parameters": task["parameters"],
                      "status": "interrupted", "exit_status": 1,
                      "error": f"the worker stopped: {type(exc).__name__}: {exc}"}
        results[task["index"]] = result
        if result["status"] != "interrupted":
            progress.done += 1
            progress.failed += result["status"] == "failed"
            progress.walls.append(result.get("wall_s", 0.0))

    try:
        try:
            while queue or running:
                while queue and len(running) < engine.slots:
                    task = queue.pop(0)
                    running[engine.executor.submit(run_case, task)] = task
                progress.show(len(running))
                finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for future in finished:
                    collect(future)
            progress.show(0)
            return False
        except KeyboardInterrupt:
            (out / STOP_NAME).touch()
            if not quiet:
                print(f"\nlamella sweep: stopping; {len(running)} running cases write a "
                      "checkpoint after their current frame (Ctrl-C again to stop at once)",
                      file=stream, flush=True)
            try:
                for future in list(running):
                    future.exception()  # wait
                    collect(future)
            except KeyboardInterrupt:
                engine.close(wait=False)
                engine = None
            return True
    finally:
        if engine is not None:
            engine.close()
