"""Interrupts that land only where a run can stop cleanly.

Inside ``DeferredInterrupts`` SIGINT (Ctrl-C) and SIGTERM do not raise where they arrive (in a
Numba kernel, half-way through a frame's files); they set a flag, and ``check()``, called by the
runner between steps and after each frame's files, raises ``KeyboardInterrupt`` there. So an
interrupt never leaves a frame half-written or a checkpoint labelled with another frame's state.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

__all__ = ["DeferredInterrupts"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class DeferredInterrupts:
    """A context manager that defers SIGINT and SIGTERM to ``check()`` (see the module
    docstring). Outside the main thread (where signals cannot be handled) it defers nothing."""

    def __init__(self) -> None:
        self.pending: int | None = None  # the signal that came, if any
        self._previous: dict[int, object] = {}

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.pending = signum

    def __enter__(self) -> DeferredInterrupts:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if an interrupt came since the block began."""
        if self.pending is not None:
            raise KeyboardInterrupt(f"signal {signal.Signals(self.pending).name}")

    def __exit__(self, *exc: object) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous.clear()
