"""Output files of a simulation, all written atomically (a reader or a crash never sees a
half-written file).

- ``lamella.io.vtk``: VTK XML ``.vtp`` frames, droplets and meshes and ``.pvd`` collections for
  ParaView, written without the ``vtk`` package, and readers of exactly these files.
- ``lamella.io.usd``: one time-sampled ``.usdc`` file of ``UsdGeom.Points`` (positions in m,
  up axis Z, time code = frame number).
- ``lamella.io.ply``: a film mesh as a binary ``.ply`` file.
- ``lamella.io.recorder``: the run folder's writers behind one interface (``Writer``), and the
  ``Recorder`` that calls the enabled ones per frame.
- ``lamella.io.atomic``: the temporary-file-and-rename helpers all of them use.

The USD names load ``pxr`` at their first use (``lamella.io.PARTICLES_PATH`` and the others
below), not on ``import lamella.io``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from lamella.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from lamella.io.vtk import FieldValue, read_pvd, read_vtp, write_pvd, write_vtp

if TYPE_CHECKING:
    from lamella.io.usd import PARTICLES_PATH, UsdPointsWriter, read_usd_frames

__all__ = [
    "PARTICLES_PATH",
    "FieldValue",
    "UsdPointsWriter",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "read_pvd",
    "read_usd_frames",
    "read_vtp",
    "write_pvd",
    "write_vtp",
]

_LAZY = {"PARTICLES_PATH": "lamella.io.usd", "UsdPointsWriter": "lamella.io.usd",
         "read_usd_frames": "lamella.io.usd"}


def __getattr__(name: str) -> object:  # PEP 562: pxr only when a USD name is used
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
