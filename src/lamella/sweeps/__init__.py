"""Parameter sweeps and batches of runs: ``lamella sweep FILE --out DIR`` and ``lamella.sweep``.

A sweep file (TOML, ``lamella.sweeps.spec``) names a base scene, the scene keys to vary (a
grid, a list of cases, or a random or Latin-hypercube sample) and the summaries to record; each
case runs into its own run folder, on this machine's cores or a Dask cluster
(``lamella.sweeps.engine``), and the cases and their results go into one table
(``lamella.sweeps.batch``). ``lamella sweep plot`` draws a summary against a key with the
sweep's analytic law (``lamella.sweeps.plot``). Design and limits: ``docs/design/sweeps.md``.

Importing this package imports neither Numba nor Dask.
"""

from __future__ import annotations

from lamella.sweeps.batch import SweepResult, collect_rows, sweep
from lamella.sweeps.spec import MAX_CASES, SweepError, SweepFile, expand_cases, load_sweep

__all__ = ["MAX_CASES", "SweepError", "SweepFile", "SweepResult", "collect_rows",
           "expand_cases", "load_sweep", "sweep"]
