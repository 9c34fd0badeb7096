"""The Numba back-end: ``@njit`` kernels, compiled at first call and cached on disk
(``cache=True``); the pair loops are ``parallel=True`` over particles (``prange``).

One module per subject, each imported by the lamella module that wraps it; for instance
``kernels`` (the SPH smoothing kernels), ``pairs`` (the inline pair primitives the pair loops
share), ``geometry``, ``operators``, ``threads`` (the thread count). Nothing is re-exported
here: import from the module itself, e.g.
``from lamella.backends.numba.pairs import tangent_offset``.
"""
