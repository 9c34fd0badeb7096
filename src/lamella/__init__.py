"""lamella: thin liquid films (soap films, bubbles, wet films) with codimensional SPH, in SI units.

Public API: ``FilmState`` (the particles), ``PointSurface`` (their geometry and surface operators),
``lamella.sample`` (oriented point sets on simple surfaces), ``Simulation`` with
``FilmParameters`` and ``Boundaries`` (the dynamics), the rims ``CircleRim`` and ``PolygonRim``,
wire motions, obstacles, and ``KernelKind``.
"""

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
from lamella.params import FilmParameters
from lamella.physics.gas import EnclosedGas
from lamella.physics.surfactant import with_concentration
from lamella.runner import run
from lamella.scene import Scene, SceneError, load_scene
from lamella.solver import Boundaries, Simulation, SimulationError, Wire
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface
from lamella.topology import Rupture, TopologyParameters

__version__ = "0.1.0.dev0"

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
    "ParticleFlag",
    "PlaneObstacle",
    "PointSurface",
    "PolygonRim",
    "Rotation",
    "Rupture",
    "Scene",
    "SceneError",
    "ScriptedPath",
    "Simulation",
    "SimulationError",
    "SphereObstacle",
    "TopologyParameters",
    "Translation",
    "Wire",
    "__version__",
    "load_scene",
    "run",
    "sample",
    "with_concentration",
]
