"""The force group: the registered term classes, in the order the step sums them.

Adding a term is one file with its class and one ``register`` line below (or, from outside
lamella, one call of ``register``); its parameters then appear in scene files, their JSON Schema
and the scene-format docs by themselves (``lamella.scene.schema``).
"""

from __future__ import annotations

from lamella.terms.base import Term
from lamella.terms.capillary import Capillary
from lamella.terms.external import External
from lamella.terms.hyperviscosity import Hyperviscosity
from lamella.terms.marangoni import Marangoni
from lamella.terms.thickness_capillarity import ThicknessCapillarity
from lamella.terms.trouton import TroutonViscosity
from lamella.terms.viscosity import Viscosity

__all__ = ["TERMS", "default_terms", "register", "unregister"]

TERMS: list[type[Term]] = []
"""The registered term classes, in step order."""


def register(cls: type[Term], *, before: type[Term] | None = None) -> type[Term]:
    """Add a term class to the force group (at the end, or before ``before``); returns it, so
    it also works as a class decorator."""
    if not (isinstance(cls, type) and issubclass(cls, Term)) or not cls.name:
        raise ValueError(f"{cls!r}: allowed: a Term subclass with a name")
    if any(t.name == cls.name for t in TERMS):
        raise ValueError(f"{cls.name}: a term of this name is already registered")
    TERMS.insert(len(TERMS) if before is None else TERMS.index(before), cls)
    return cls


def unregister(cls: type[Term]) -> None:
    """Remove a term class from the force group."""
    TERMS.remove(cls)


def default_terms(*chosen: Term) -> tuple[Term, ...]:
    """One term per registered class, in registry order: the ``chosen`` instances where given,
    the other non-optional classes with their default parameters; optional classes only when
    chosen. E.g. ``default_terms(Hyperviscosity(factor=0.0), TroutonViscosity())``."""
    by_class = {type(t): t for t in chosen}
    unknown = [type(t).__name__ for t in chosen if type(t) not in TERMS]
    if unknown:
        raise ValueError(f"terms: {', '.join(unknown)} not registered; allowed: "
                         f"{', '.join(t.__name__ for t in TERMS)}")
    return tuple(by_class[cls] if cls in by_class else cls()
                 for cls in TERMS if cls in by_class or not cls.optional)


register(Marangoni)
register(Viscosity)
register(TroutonViscosity)
register(ThicknessCapillarity)
register(External)
register(Capillary)
register(Hyperviscosity)
