"""A census of the kernels a step runs: calls of every Numba kernel, its neighbour sweeps, and
the parallel regions each launches, counted while the step runs (issue #13, item 6).

Two counters, both for a benchmark's own process (they slow a step down a little, so time the
step without them):

- ``count_parallel_regions()`` puts a counter in front of Numba's ``numba_parallel_for``, the
  one function every parallel region (a ``prange`` loop or a fused array expression of a
  ``parallel=True`` kernel) calls to start its workers. It must run before the first kernel is
  compiled or loaded from the cache: a kernel links the function's address when it is loaded.
- ``KernelCensus`` replaces every Numba kernel that a ``lamella`` module holds by a wrapper
  that counts its calls from Python, the regions they start, and their wall time. A kernel is a
  *neighbour sweep* when its first parameters are the lists' ``offsets, indices`` (after an
  operator's ``form``): one pass over every particle's neighbours.
"""

from __future__ import annotations

import ctypes
import inspect
import sys
import time
from collections import defaultdict

REGIONS = [0]  # parallel regions started since count_parallel_regions()
_KEEP: list = []  # the ctypes objects the JIT calls: alive for the process


def count_parallel_regions() -> None:
    """Count every parallel region Numba starts from now on in ``REGIONS[0]``."""
    import llvmlite.binding as ll
    from numba.np.ufunc import parallel

    parallel._launch_threads()
    # void numba_parallel_for(void *fn, char **args, size_t *dims, size_t *steps, void *data,
    #                         intp inner_ndim, intp array_count, intp num_threads)
    prototype = ctypes.CFUNCTYPE(None, *[ctypes.c_void_p] * 5, *[ctypes.c_ssize_t] * 3)
    original = prototype(ll.address_of_symbol("numba_parallel_for"))

    def counted(*args):
        REGIONS[0] += 1
        original(*args)

    hook = prototype(counted)
    _KEEP.extend([original, hook])
    ll.add_symbol("numba_parallel_for", ctypes.cast(hook, ctypes.c_void_p).value)


def _is_sweep(function) -> bool:
    names = list(inspect.signature(function).parameters)
    if names[:1] == ["form"]:
        names = names[1:]
    return names[:2] == ["offsets", "indices"]


class KernelCensus:
    """Wraps every Numba kernel of the loaded ``lamella`` modules; ``counts()`` per kernel:
    calls, neighbour sweep or not, parallel regions started, seconds."""

    def __init__(self) -> None:
        from numba.core.dispatcher import Dispatcher

        self.calls: dict[str, int] = defaultdict(int)
        self.regions: dict[str, int] = defaultdict(int)
        self.seconds: dict[str, float] = defaultdict(float)
        self.sweep: dict[str, bool] = {}
        wrappers: dict[int, object] = {}
        for module in [m for name, m in sys.modules.items() if name.startswith("lamella")]:
            for attr, value in list(vars(module).items()):
                if isinstance(value, Dispatcher):
                    if id(value) not in wrappers:
                        wrappers[id(value)] = self._wrap(value)
                    setattr(module, attr, wrappers[id(value)])

    def _wrap(self, kernel):
        name = f"{kernel.py_func.__module__.rsplit('.', 1)[-1]}.{kernel.py_func.__name__}"
        self.sweep[name] = _is_sweep(kernel.py_func)

        def wrapper(*args, **kwargs):
            regions, start = REGIONS[0], time.perf_counter()
            try:
                return kernel(*args, **kwargs)
            finally:
                self.seconds[name] += time.perf_counter() - start
                self.calls[name] += 1
                self.regions[name] += REGIONS[0] - regions

        return wrapper

    def reset(self) -> None:
        """Forget what was counted so far."""
        self.calls.clear()
        self.regions.clear()
        self.seconds.clear()

    def counts(self, steps: int) -> dict:
        """Per step over ``steps`` steps: the kernels called, sweeps, parallel regions."""
        kernels = {name: {"calls": self.calls[name] / steps, "sweep": self.sweep[name],
                          "parallel_regions": self.regions[name] / steps,
                          "ms": self.seconds[name] / steps * 1e3}
                   for name in sorted(self.calls, key=lambda k: -self.seconds[k])}
        return {
            "kernel_calls_per_step": sum(self.calls.values()) / steps,
            "neighbor_sweeps_per_step": sum(v for k, v in self.calls.items()
                                            if self.sweep[k]) / steps,
            "parallel_regions_per_step_in_kernels": sum(self.regions.values()) / steps,
            "kernels": kernels,
        }
