"""Output files of a simulation, all written atomically (a reader or a crash never sees a
half-written file).

- ``lamella.io.vtk``: VTK XML ``.vtp`` frames and ``.pvd`` collections for ParaView, written
  without the ``vtk`` package, and readers of exactly these files.
- ``lamella.io.usd``: one time-sampled ``.usdc`` file of ``UsdGeom.Points`` (positions in m,
  up axis Z, time code = frame number).
- ``lamella.io.atomic``: the temporary-file-and-rename helpers both use.
"""

from lamella.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from lamella.io.usd import PARTICLES_PATH, UsdPointsWriter, read_usd_frames
from lamella.io.vtk import FieldValue, read_pvd, read_vtp, write_pvd, write_vtp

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
