"""Write the regression goldens: tests/regression/goldens/<case>.npz, one per case of cases.py.

REGENERATE ONLY IN A COMMIT OF ITS OWN whose message says why the results changed and by how
much (paste the deviations test_goldens.py prints, ``pytest -s``). A refactor that changes no
physics must pass the existing goldens, not new ones.

Usage: python tests/regression/generate.py  (runs every case, about 10 s with a warm Numba
cache). Each file holds float64 fields (counts as int64) and, as ``meta.*`` strings, the git
commit of the lamella source that made it.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from cases import CASES, run_case

import lamella

GOLDENS = Path(__file__).parent / "goldens"


def provenance() -> dict[str, np.ndarray]:
    """The lamella source used: its path, git commit, whether its tree had changes, and a
    sha256 of its .py and .toml files (names and contents, sorted) that needs no git."""
    source = Path(lamella.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(p for p in source.rglob("*") if p.suffix in (".py", ".toml")):
        digest.update(path.relative_to(source).as_posix().encode())
        digest.update(path.read_bytes())

    def git(*args: str) -> str:
        done = subprocess.run(["git", "-C", str(source), *args], capture_output=True,
                              text=True, check=False)
        return done.stdout.strip() if done.returncode == 0 else "unknown"

    changes = git("status", "--porcelain", "--", ".")
    dirty = changes if changes == "unknown" else ("yes" if changes else "no")
    return {"meta.lamella_source": np.array(str(source)),
            "meta.git_commit": np.array(git("rev-parse", "HEAD")),
            "meta.git_dirty": np.array(dirty),
            "meta.source_sha256": np.array(digest.hexdigest())}


def main() -> None:
    GOLDENS.mkdir(exist_ok=True)
    meta = provenance()
    print(f"lamella from {meta['meta.lamella_source']} at {meta['meta.git_commit']} "
          f"(uncommitted changes: {meta['meta.git_dirty']}; "
          f"source sha256 {meta['meta.source_sha256']})")
    for name in CASES:
        start = time.perf_counter()
        result = run_case(name)
        wall = time.perf_counter() - start
        path = GOLDENS / f"{name}.npz"
        np.savez_compressed(path, **result, **meta)
        print(f"{name}: {int(result['particle_count'])} particles, "
              f"{int(result['droplet_count'])} droplets, {int(result['steps'])} steps to "
              f"t = {float(result['time']):.6g} s, {wall:.1f} s wall -> {path} "
              f"({path.stat().st_size / 1024:.0f} KiB)")


if __name__ == "__main__":
    main()
