"""Cost of the geometry core per particle and pass, on spheres of 10k, 100k and 1M particles.

    python benchmarks/bench_core.py --out benchmarks/results/bench_core.json

Each size runs in its own process (so peak memory is that size's own), times every pass after a
warm-up, and reports the median of the repeats in ns per particle. Passes, in the order the
solver will run them: the neighbour grid and radius query, oriented PCA frames, the tangential
filter, the thickness sum, the curvature height fit, and one operator sweep (corrected gradient of
a scalar; corrected Laplacian of a scalar). "core" is the sum of the first five: the per-step
geometry the issue's target of <= 1.5 us per particle covers.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import sys
import time
from pathlib import Path

from _harness import run_child, write_report

SIZES = (10_000, 100_000, 1_000_000)
CORE_PASSES = ("neighbors", "frames", "tangential_filter", "thickness", "curvature_fit")


def measure(count: int, repeats: int) -> dict:
    import numpy as np

    from lamella import geometry, operators, sample
    from lamella.backends.numba.threads import thread_count
    from lamella.kernels import KernelKind
    from lamella.neighbors import build_grid, self_neighbors, tangential_filter
    from lamella.operators import GradientForm, LaplacianForm
    from lamella.physics.thickness import projected_density
    from lamella.surface import DEFAULT_MAX_NORMAL_ANGLE, SUPPORT_FACTOR

    radius = 1.0  # m; only the particle count and the neighbour count matter
    spacing = math.sqrt(4 * math.pi * radius**2 / count)
    state = sample.sphere(radius, spacing, 5e-7, seed=0, jitter=0.2)
    support = SUPPORT_FACTOR * spacing
    kind = KernelKind.WENDLAND_C2.code
    cos_max = math.cos(DEFAULT_MAX_NORMAL_ANGLE)
    x = state.positions
    field = np.ascontiguousarray(x[:, 2:3])
    out: dict = {}

    def neighbors():
        out["candidates"] = self_neighbors(build_grid(x, support))

    def frames():
        c = out["candidates"]
        out["frames"] = geometry.pca_frames(c.offsets, c.indices, x, state.normals,
                                            state.tangent1, support, cos_max, kind)

    def filter_():
        out["tangential"] = tangential_filter(out["candidates"], x, out["frames"][0], support,
                                              DEFAULT_MAX_NORMAL_ANGLE)

    def thickness():
        t = out["tangential"]
        out["thickness"] = projected_density(t.offsets, t.indices, x, state.volumes, x,
                                             out["frames"][0], support, kind)

    def curvature():
        t = out["tangential"]
        n, t1, t2, _ = out["frames"]
        geometry.height_fit_curvature(t.offsets, t.indices, x, n, t1, t2, support, kind,
                                      geometry.max_row_length(t.offsets))

    def gradient():
        t = out["tangential"]
        _, t1, t2, _ = out["frames"]
        operators.gradient(GradientForm.CORRECTED, t.offsets, t.indices, x, t1, t2,
                           state.volumes / out["thickness"], out["thickness"], support, kind,
                           field)

    def laplacian():
        t = out["tangential"]
        _, t1, t2, _ = out["frames"]
        operators.laplacian(LaplacianForm.CORRECTED, t.offsets, t.indices, x, t1, t2,
                            state.volumes / out["thickness"], support, kind, field,
                            geometry.max_row_length(t.offsets))

    passes = {"neighbors": neighbors, "frames": frames, "tangential_filter": filter_,
              "thickness": thickness, "curvature_fit": curvature,
              "gradient_corrected": gradient, "laplacian_corrected": laplacian}
    samples: dict[str, list[float]] = {name: [] for name in passes}
    for repeat in range(repeats + 1):  # the first round is the warm-up (JIT, caches)
        for name, run in passes.items():
            start = time.perf_counter()
            run()
            elapsed = time.perf_counter() - start
            if repeat:
                samples[name].append(elapsed)
    ns = {name: statistics.median(s) / count * 1e9 for name, s in samples.items()}
    return {
        "particles": count,
        "spacing_m": spacing,
        "support_radius_m": support,
        "candidates_per_particle": float(out["candidates"].counts.mean()),
        "neighbors_per_particle": float(out["tangential"].counts.mean()),
        "threads": thread_count(),
        "repeats": repeats,
        "ns_per_particle": ns,
        "core_ns_per_particle": sum(ns[name] for name in CORE_PASSES),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, help="write the results here as JSON")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)  # child process: one size
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure(args.one, args.repeats)))
        return 0
    results = []
    for count in args.sizes:
        result = run_child(__file__, count, "--repeats", str(args.repeats))
        results.append(result)
        passes = ", ".join(f"{k} {v:.0f}" for k, v in result["ns_per_particle"].items())
        print(f"N={count}: core {result['core_ns_per_particle']:.0f} ns/particle "
              f"({passes}); {result['neighbors_per_particle']:.1f} neighbours; "
              f"peak {result['peak_rss_mib']:.0f} MiB; {result['threads']} threads", flush=True)
    write_report("bench_core", args.out, results=results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
