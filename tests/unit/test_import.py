"""``import lamella`` is light: it loads neither USD (pxr), SciPy, Polyscope nor imageio (they
load when used), and every public name still resolves."""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("pxr", "scipy", "polyscope", "imageio")


def _loaded_after(code: str) -> list[str]:
    script = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True, timeout=120)
    return done.stdout.split()


def test_import_lamella_loads_no_heavy_package():
    assert _loaded_after("import lamella") == []


@pytest.mark.parametrize("module", ["lamella.io", "lamella.io.vtk", "lamella.io.ply"])
def test_the_file_modules_load_no_heavy_package(module):
    assert _loaded_after(f"import {module}") == []


def test_the_runner_loads_usd_only_for_a_usd_output():
    # (Numba imports SciPy itself, so the runner, which needs Numba, loads SciPy)
    assert "pxr" not in _loaded_after("import lamella.runner")


def test_public_names_resolve_lazily():
    import lamella

    for name in lamella.__all__:
        assert getattr(lamella, name) is not None, name
    assert set(lamella.__all__) <= set(dir(lamella))
    assert lamella.run.__module__ == "lamella.runner"
    assert lamella.scene.load_scene is lamella.load_scene  # submodules as attributes
    with pytest.raises(AttributeError, match="no_such_name"):
        lamella.no_such_name  # noqa: B018


@pytest.mark.parametrize("given, expected", [(None, "PASSIVE"), ("ACTIVE", "ACTIVE")])
def test_openmp_workers_sleep_unless_the_user_says_otherwise(given, expected):
    """Idle OpenMP workers must not spin between parallel regions (docs/design/runs.md); set
    before Numba loads its OpenMP layer, and a value the user set is kept."""
    import os

    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    if given is not None:
        env["OMP_WAIT_POLICY"] = given
    script = ("import lamella, os, numba\nassert 'numba.np.ufunc.omppool' not in "
              "__import__('sys').modules\nprint(os.environ['OMP_WAIT_POLICY'])")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True, timeout=120, env=env)
    assert done.stdout.split() == [expected]
