"""Shared plumbing of the benchmarks: one child process per size (so that peak memory is that
size's own), and the JSON report with the machine it ran on."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path


def run_child(script: str, count: int, *args: str, env: dict | None = None) -> dict:
    """Run ``script --one COUNT ARGS`` in a fresh interpreter (``env``: variables to set in its
    environment); its last stdout line is JSON."""
    child = subprocess.run([sys.executable, script, "--one", str(count), *args], check=True,
                           capture_output=True, text=True, env={**os.environ, **(env or {})})
    return json.loads(child.stdout.strip().splitlines()[-1])


def write_report(name: str, out: Path | None, **sections: object) -> dict:
    """The report: benchmark name, the command that reproduces it, date, machine, sections."""
    report = {
        "benchmark": name,
        "command": " ".join(["python", f"benchmarks/{name}.py", *sys.argv[1:]]) if out else
                   f"python benchmarks/{name}.py --out benchmarks/results/{name}.json",
        "date": time.strftime("%Y-%m-%d"),
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpus": os.cpu_count(), "python": platform.python_version()},
        **sections,
    }
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2) + "\n")
    return report
