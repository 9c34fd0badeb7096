"""Compute back-ends of lamella: the compiled loops behind the pure-Python/NumPy modules.

``lamella.backends.numba`` holds every Numba (``@njit``) kernel; it is the only package that
imports ``numba``. The modules above it (``lamella.kernels``, ``lamella.geometry``,
``lamella.operators``, ...) validate arguments, choose forms and call these kernels, and
re-export the kernels' names so that callers need not know where they live.
"""
