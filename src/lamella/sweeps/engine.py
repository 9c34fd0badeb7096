"""Where the cases run: an embedded process pool on this machine (the default: no server, one
worker per core, one Numba thread each), or a running Dask ``distributed`` cluster
(``--cluster ADDRESS``). Both are a ``concurrent.futures.Executor`` to the sweep, so the same
sweep runs on either unchanged; the engine choice and its numbers: ``docs/design/sweeps.md``.

A pool worker's initializer (``lamella._sweep_worker``, a module that imports nothing of
lamella's) sets ``NUMBA_NUM_THREADS`` before anything in that process imports Numba.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

from lamella._sweep_worker import init_worker

__all__ = ["STOP_NAME", "open_engine", "run_case"]

STOP_NAME = ".sweep-stop"
"""A file in the sweep folder that asks every running case to stop after its current frame
(written on Ctrl-C, so that workers on other machines stop too; removed by the next run)."""


class Engine:
    """An executor and its number of slots (cases that run at once); ``close()`` ends it."""

    def __init__(self, executor: Executor, slots: int, where: str, closer=None) -> None:
        self.executor, self.slots, self.where = executor, slots, where
        self._closer = closer

    def close(self, wait: bool = True) -> None:
        if self._closer is not None:
            self._closer(wait)
        else:
            self.executor.shutdown(wait=wait, cancel_futures=True)


def open_engine(cluster: str | None = None, workers: int | None = None,
                threads: int = 1) -> Engine:
    """The local pool of ``workers`` processes (default: one per core) with ``threads`` Numba
    threads each, or, with ``cluster`` (a Dask scheduler address such as tcp://host:8786, or a
    ``distributed.Client``), that cluster's workers, one case per worker thread."""
    if cluster is None:
        count = workers or os.cpu_count() or 1
        pool = ProcessPoolExecutor(count, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=init_worker, initargs=(threads,))
        return Engine(pool, count, f"{count} local worker processes x {threads} Numba thread"
                      f"{'s' if threads > 1 else ''}")
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--cluster needs Dask's 'distributed' (pip install "
                         "'lamella[sweep]')") from None
    own = not isinstance(cluster, Client)
    try:
        client = Client(cluster, timeout="10s") if own else cluster
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--cluster {cluster!r}: no Dask scheduler answered ({exc}); allowed: "
                         "the address of a running scheduler, e.g. tcp://host:8786") from None
    slots = sum(client.nthreads().values()) or 1
    if workers:
        slots = min(slots, workers)

    def close(wait: bool) -> None:
        if own:
            client.close()

    return Engine(client.get_executor(pure=False), slots,
                  f"Dask cluster {client.scheduler.address} ({slots} worker threads)", close)


def _exit_status(exc: BaseException) -> int:
    """The exit status ``lamella run`` gives for ``exc`` (``lamella.cli``'s codes)."""
    from lamella.cli import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED
    from lamella.io.runrecord import RunRecordError
    from lamella.runner import CheckpointError, RunFolderError
    from lamella.scene.load import SceneError

    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    if isinstance(exc, SceneError | RunFolderError | RunRecordError | CheckpointError):
        return EXIT_BAD_INPUT
    return EXIT_FAILURE


def run_case(task: dict) -> dict:
    """Run one case into its run folder and summarise it; never raises for the case's own
    failure. ``task``: index, folder (its run folder), scene, quality, overrides, frames,
    threads, restart (start again instead of resuming), summaries (name -> Summary),
    record_hash, stop (the stop file). Returns and writes ``case.json``: index, parameters,
    status (complete, failed, interrupted), exit_status (as ``lamella run``), error, wall_s
    (this attempt's and the earlier ones'), summaries, notes; plus the worker's pid and Numba
    thread count."""
    start = time.perf_counter()
    from lamella.backends.numba.threads import max_threads, set_threads, thread_count
    from lamella.io.atomic import atomic_write_text
    from lamella.io.checkpoint import jsonable
    from lamella.runner import run
    from lamella.scene import load_scene
    from lamella.sweeps.summaries import summarize

    set_threads(max(1, min(task["threads"], max_threads())))
    folder, stop = Path(task["folder"]), Path(task["stop"])
    case_file = folder / "case.json"
    earlier = 0.0
    if case_file.is_file():
        try:
            earlier = float(json.loads(case_file.read_text()).get("wall_s", 0.0))
        except (ValueError, OSError):
            earlier = 0.0
    result = {"case": task["index"], "parameters": task["parameters"], "status": "failed",
              "exit_status": 1, "error": "", "summaries": {}, "notes": [],
              "record_hash": task["record_hash"], "worker_pid": os.getpid(),
              "numba_threads": thread_count(), "numba_max_threads": max_threads()}

    def on_frame(frame, sim) -> None:
        if stop.exists():
            raise KeyboardInterrupt("the sweep was stopped")

    try:
        scene = load_scene(task["scene"], task["overrides"], task["quality"])
        resume = (folder / "run.json").is_file() and not task["restart"]
        record = run(scene, folder, task["frames"], resume=resume, overwrite=task["restart"],
                     quiet=True, scene_source=task["scene"], on_frame=on_frame)
        result["status"], result["exit_status"] = "complete", 0
        result["summaries"], result["notes"] = summarize(folder, record, task["summaries"])
    except KeyboardInterrupt as exc:
        result["status"], result["exit_status"] = "interrupted", _exit_status(exc)
        frame = getattr(exc, "frame", None)
        result["error"] = ("interrupted before its first frame" if frame is None else
                           f"interrupted; frames 0-{frame} are complete and checkpointed")
    except Exception as exc:
        result["exit_status"] = _exit_status(exc)
        result["error"] = f"{type(exc).__name__}: {exc}"
    result["wall_s"] = earlier + time.perf_counter() - start
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(case_file, json.dumps(jsonable(result), indent=1) + "\n")
    return result
