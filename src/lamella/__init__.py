"""lamella: thin liquid films (soap films, bubbles, wet films) with codimensional SPH, in SI units.

Public API: ``FilmState`` (the particles), ``PointSurface`` (their geometry and surface operators),
``lamella.sample`` (oriented point sets on simple surfaces), the rims ``CircleRim`` and
``PolygonRim``, and ``KernelKind``.
"""

from lamella import sample
from lamella.boundary import CircleRim, PolygonRim
from lamella.kernels import KernelKind
from lamella.state import FilmState, ParticleFlag
from lamella.surface import PointSurface

__version__ = "0.1.0.dev0"

__all__ = [
    "CircleRim",
    "FilmState",
    "KernelKind",
    "ParticleFlag",
    "PointSurface",
    "PolygonRim",
    "__version__",
    "sample",
]
