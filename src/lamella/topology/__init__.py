"""Topology changes: resampling (inserting and merging particles). Rupture, the film-droplet
transition and droplets are not built yet (issue #6)."""

from lamella.topology.resample import ResampleBudgetError, Resampled, resample

__all__ = ["ResampleBudgetError", "Resampled", "resample"]
