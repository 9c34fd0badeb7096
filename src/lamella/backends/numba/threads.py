"""Numba's worker threads: how many exist and how many the parallel kernels use."""

from __future__ import annotations

import numba

__all__ = ["max_threads", "set_threads", "thread_count"]


def max_threads() -> int:
    """The most threads the parallel kernels can use (``NUMBA_NUM_THREADS``, fixed at start)."""
    return int(numba.config.NUMBA_NUM_THREADS)


def thread_count() -> int:
    """The number of threads the parallel kernels use now."""
    return int(numba.get_num_threads())


def set_threads(count: int) -> None:
    """Use ``count`` threads, 1 to ``max_threads()``, in the parallel kernels from now on
    (ValueError otherwise)."""
    if not 1 <= count <= max_threads():
        raise ValueError(f"threads: {count!r}; allowed: 1 to {max_threads()}")
    numba.set_num_threads(count)
