"""What a step runs (issue #13, items 1, 2 and 6): the census of ``benchmarks/bench_step.py``
counts, per step of a 2.8k-particle bubble with its gas, the Numba kernels called, their
neighbour sweeps and the parallel regions they start. Each region wakes the OpenMP workers and
waits for them (3.7 us on a quiet machine, milliseconds on a busy one), so a kernel starts one
per pass over the particles: one, or two for a kernel that builds CSR lists (count, then
write) or the pair weights (each row's normalisation, then the pairs). A ``np.zeros`` in a
``parallel=True`` kernel is a region of its own; this test fails on it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_step.py"
TWO_PASS = {"neighbors.within_radius_csr", "neighbors.tangential_filter_csr",
            "neighbors.query_self", "neighbors.query_points", "neighbors.subset_csr",
            "operators.pair_weights"}


def test_a_step_starts_one_parallel_region_per_pass_over_the_particles():
    out = subprocess.run([sys.executable, str(BENCH), "--one", "2827", "--census", "--steps",
                          "2"], check=True, capture_output=True, text=True).stdout
    census = json.loads(out.strip().splitlines()[-1])
    print(f"\nper step: {census['kernel_calls_per_step']} kernel calls, "
          f"{census['neighbor_sweeps_per_step']} neighbour sweeps, "
          f"{census['parallel_regions_per_step']} parallel regions")
    # every region was started inside a kernel the census wrapped: the counts are complete
    assert census["parallel_regions_per_step"] > 0
    assert census["parallel_regions_per_step"] == census["parallel_regions_per_step_in_kernels"]
    assert census["neighbor_sweeps_per_step"] >= 10  # geometry, forces, transport at least
    for name, kernel in census["kernels"].items():
        passes = 2 if name in TWO_PASS else 1
        assert kernel["parallel_regions"] <= passes * kernel["calls"], (name, kernel)
