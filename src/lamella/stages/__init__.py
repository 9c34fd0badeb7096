"""The stages of a film step, each a function of its inputs that returns its outputs
(``lamella.solver`` orders them): ``geometry`` (the workspace of a film), ``forces`` (the terms
summed), ``gas`` (the bubbles' implicit pressure), ``integrate`` (kick, filters, wires,
obstacles, drift), ``transport`` (surfactant diffusion, advected thickness), ``topology``
(droplets, ruptures, transitions, resampling) and ``checks``."""
