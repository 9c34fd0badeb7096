"""The force terms of the film's momentum equation, one file each, and their registry (the
step's force group, in order). ``Term`` is the protocol (``terms.base``); ``TERMS`` the
registered classes; ``default_terms`` the force group of a simulation."""

from lamella.terms.base import Term
from lamella.terms.capillary import Capillary
from lamella.terms.external import External
from lamella.terms.hyperviscosity import Hyperviscosity
from lamella.terms.marangoni import Marangoni, MarangoniForm
from lamella.terms.registry import TERMS, default_terms, register, unregister
from lamella.terms.thickness_capillarity import ThicknessCapillarity
from lamella.terms.trouton import TroutonViscosity
from lamella.terms.viscosity import Viscosity

__all__ = ["TERMS", "Capillary", "External", "Hyperviscosity", "Marangoni", "MarangoniForm",
           "Term", "ThicknessCapillarity", "TroutonViscosity", "Viscosity", "default_terms",
           "register", "unregister"]
