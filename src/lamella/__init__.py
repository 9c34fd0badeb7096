"""lamella: thin liquid films (soap films, bubbles, wet films) with codimensional SPH, in SI units.

Public API: ``FilmState`` (the particles), ``PointSurface`` (their geometry and surface operators),
``lamella.sample`` (oriented point sets on simple surfaces), ``Simulation`` with
``FilmParameters`` and ``Boundaries`` (the dynamics), the rims ``CircleRim`` and ``PolygonRim``,
wire motions, obstacles, and ``KernelKind``; ``lamella.sweep`` runs a sweep file
(``lamella.sweeps``).

The names are loaded at their first use (PEP 562), so that ``import lamella`` is fast and loads
neither USD (``pxr``) nor SciPy, Polyscope or imageio; ``lamella.run`` loads the writers.
"""

from __future__ import annotations

import importlib
import os
from typing import TYPE_CHECKING

# Numba's OpenMP workers sleep between the step's parallel regions instead of spinning: on a
# busy machine a spinning idle worker takes the core the main thread needs (2.8k bubble, 2
# cores under load: 109 ms a step spinning, 21 ms passive; quiet: 12.5 and 12.7 ms). Read by
# the OpenMP runtime when Numba loads it, after this; a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

if TYPE_CHECKING:
    from lamella import sample
    from lamella.boundary import (
        BoxObstacle,
        CircleRim,
        Fixed,
        PlaneObstacle,
        PolygonRim,
        Rotation,
        ScriptedPath,
        SphereObstacle,
        Translation,
    )
    from lamella.droplets import DropletState
    from lamella.kernels import KernelKind
    from lamella.model import Boundaries, Model, Wire
    from lamella.params import FilmParameters
    from lamella.physics.gas import EnclosedGas
    from lamella.physics.surfactant import with_concentration
    from lamella.render.frames import preview
    from lamella.runner import run
    from lamella.scene import Scene, SceneError, load_scene
    from lamella.scene.schema import Output
    from lamella.solver import Simulation, SimulationError
    from lamella.state import FilmState, ParticleFlag, SimState
    from lamella.surface import PointSurface
    from lamella.sweeps import sweep
    from lamella.topology import Rupture, TopologyParameters

__version__ = "0.1.0.dev0"

# public name -> the module that defines it (a module itself where the name is the module's)
_EXPORTS = {
    "sample": "lamella.sample",
    **dict.fromkeys(("BoxObstacle", "CircleRim", "Fixed", "PlaneObstacle", "PolygonRim",
                     "Rotation", "ScriptedPath", "SphereObstacle", "Translation"),
                    "lamella.boundary"),
    "DropletState": "lamella.droplets",
    "KernelKind": "lamella.kernels",
    **dict.fromkeys(("Boundaries", "Model", "Wire"), "lamella.model"),
    "FilmParameters": "lamella.params",
    "EnclosedGas": "lamella.physics.gas",
    "with_concentration": "lamella.physics.surfactant",
    "preview": "lamella.render.frames",
    "run": "lamella.runner",
    "sweep": "lamella.sweeps",
    **dict.fromkeys(("Scene", "SceneError", "load_scene"), "lamella.scene"),
    "Output": "lamella.scene.schema",
    **dict.fromkeys(("Simulation", "SimulationError"), "lamella.solver"),
    **dict.fromkeys(("FilmState", "ParticleFlag", "SimState"), "lamella.state"),
    "PointSurface": "lamella.surface",
    **dict.fromkeys(("Rupture", "TopologyParameters"), "lamella.topology"),
}

__all__ = [
    "Boundaries",
    "BoxObstacle",
    "CircleRim",
    "DropletState",
    "EnclosedGas",
    "FilmParameters",
    "FilmState",
    "Fixed",
    "KernelKind",
    "Model",
    "Output",
    "ParticleFlag",
    "PlaneObstacle",
    "PointSurface",
    "PolygonRim",
    "Rotation",
    "Rupture",
    "Scene",
    "SceneError",
    "ScriptedPath",
    "SimState",
    "Simulation",
    "SimulationError",
    "SphereObstacle",
    "TopologyParameters",
    "Translation",
    "Wire",
    "__version__",
    "load_scene",
    "preview",
    "run",
    "sample",
    "sweep",
    "with_concentration",
]


def __getattr__(name: str) -> object:
    """Load a public name (or a submodule, ``lamella.scene``, ...) at its first use."""
    if name in _EXPORTS:
        module = importlib.import_module(_EXPORTS[name])
        value = module if module.__name__ == f"{__name__}.{name}" else getattr(module, name)
    elif name.startswith("_"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    else:
        try:
            value = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
