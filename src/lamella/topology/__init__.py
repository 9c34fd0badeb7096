"""Topology changes: free film edges and their tension (``edges``), film <-> droplet transitions
(``transitions``), resampling (``resample``), and their parameters and rupture events
(``params``). ``Simulation`` (solver.py) orders them in its topology stage; the design and
measurements are in docs/design/topology.md."""

from lamella.topology.params import Rupture, TopologyParameters
from lamella.topology.resample import ResampleBudgetError, Resampled, resample

__all__ = ["ResampleBudgetError", "Resampled", "Rupture", "TopologyParameters", "resample"]
