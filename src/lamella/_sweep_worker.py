"""The start of a ``lamella sweep`` pool worker, in a module that imports nothing of lamella's
(``import lamella`` is light), so that a spawned worker runs it before Numba is imported."""

from __future__ import annotations

import os
import signal


def init_worker(threads: int) -> None:
    """A pool worker's start: ``threads`` Numba threads (``NUMBA_NUM_THREADS``, read when Numba
    is imported, after this), and Ctrl-C ignored while no case runs (a running case defers it
    to a clean stop, as ``lamella run`` does)."""
    os.environ["NUMBA_NUM_THREADS"] = str(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
