"""The physical and numerical parameters of a film simulation, SI units, checked on construction.

One parameter set for every scene: the defaults are a soap film (PHYSICS.md 3b): water's density
and viscosity, gamma = 0.03 N/m per face at the default surfactant concentration, a film
elasticity E = 20 mN/m (linear equation of state), no air loading. Every factor that is not
physics (blend rate, Courant number, here; background pressure and regulariser in their terms)
is named and documented.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from lamella._validate import parse_enum
from lamella.kernels import KernelKind
from lamella.parameters import check, parameter
from lamella.physics.surfactant import EquationOfState, collapse_concentration

__all__ = ["FilmParameters"]


@dataclass(frozen=True)
class FilmParameters:
    """The film's material and the numerics every stage shares; each field's unit, bounds and
    description are in its declaration (``lamella.parameters.parameter``), and the scene tables
    are generated from them. The force terms' own parameters (Marangoni form and background
    pressure, artificial viscosity, the regulariser, optional terms) live in their term
    (``lamella.terms``).
    """

    density: float = parameter(1000.0, unit="kg/m^3", gt=0, scene="fluid.density",
                               description="Liquid density rho.")
    viscosity: float = parameter(1.0e-3, unit="Pa s", ge=0, scene="fluid.viscosity",
                                 description="Dynamic viscosity mu of the liquid.")
    drainage: bool = parameter(
        False, unit="", scene="fluid.drainage",
        description="Drainage: the liquid flows between the film's two immobile faces, a "
        "Poiseuille flux h^3 / (12 mu) grad(-rho g . x - (gamma/2) LB h) that moves volume "
        "between particles (lamella.physics.drainage); needs viscosity > 0.")
    tension_clean: float = parameter(
        0.04, unit="N/m", gt=0, scene="surfactant.tension_clean",
        description="gamma0 of the equation of state: the tension without surfactant of the "
        "linear law (its intercept at the working point, 0.04 so that the default "
        "concentration gives 0.03 N/m), or of the Langmuir law (0.072 for water).")
    equation_of_state: EquationOfState | str = parameter(
        EquationOfState.LINEAR, unit="", scene="surfactant.equation_of_state",
        description="gamma(Gamma): 'linear' gamma0 - R T Gamma or 'langmuir' "
        "gamma0 + R T Gamma_inf ln(1 - Gamma/Gamma_inf).")
    minimum_tension: float = parameter(
        0.02, unit="N/m", ge=0, scene="surfactant.minimum_tension",
        description="Tension of a fully compressed surface: beyond the concentration where the "
        "law reaches it the monolayer has collapsed and the tension holds (elasticity 0); "
        "0.02 is water's 0.072 less a typical collapse pressure of 0.05 N/m; 0: no floor (a "
        "tension <= 0 is a defect).")
    temperature: float = parameter(293.15, unit="K", gt=0, scene="surfactant.temperature",
                                   description="Temperature T.")
    saturation_concentration: float = parameter(
        6.0e-6, unit="mol/m^2", gt=0, scene="surfactant.saturation_concentration",
        description="Gamma_inf of the Langmuir law.")
    surface_diffusivity: float = parameter(1.0e-9, unit="m^2/s", ge=0,
                                           scene="surfactant.diffusivity",
                                           description="Surface diffusivity D_s of the "
                                           "surfactant.")
    gravity: tuple[float, float, float] | np.ndarray = parameter(
        (0.0, 0.0, 0.0), unit="m/s^2", scene="forces.gravity",
        description="Gravity, e.g. (0, 0, -9.81); at time t it is turned by "
        "gravity_rotation_rate x t about gravity_rotation_axis.")
    gravity_rotation_rate: float = parameter(
        0.0, unit="rad/s", scene="forces.gravity_rotation_rate",
        description="Rate at which gravity turns about gravity_rotation_axis (right-handed; 0: "
        "fixed gravity), e.g. 2 pi / 2 s for a film in a frame turned once every 2 s.")
    gravity_rotation_axis: tuple[float, float, float] | np.ndarray = parameter(
        (0.0, 0.0, 1.0), unit="-", scene="forces.gravity_rotation_axis",
        description="Axis gravity turns about (any non-zero length).")
    air_added_mass: float = parameter(
        0.0, unit="kg/m^2", ge=0, scene="-",
        description="Air loading per film area on normal motion; for a bubble "
        "``lamella.physics.air.bubble_added_mass`` (rho_air R (1/(l+1) + 1/l)); scene files "
        "set it through the [air] table.")
    kernel: KernelKind | str = parameter(KernelKind.WENDLAND_C2, unit="", scene="solver.kernel",
                                         description="SPH kernel: 'wendland_c2' or "
                                         "'cubic_spline'.")
    support_factor: float = parameter(3.0, unit="spacings", gt=1, scene="solver.support_factor",
                                      description="Kernel support radius in particle spacings.")
    xsph: float = parameter(
        0.0, unit="-", ge=0, lt=1, scene="solver.xsph",
        description="XSPH velocity smoothing factor: positions move with "
        "v_i + xsph sum_j (2 V_j / (h_i + h_j)) W_ij (v_j - v_i) (a symmetric pair weight, "
        "momentum-conserving).")
    shifting: float = parameter(
        0.0, unit="-", ge=0, le=1, scene="solver.shifting",
        description="Particle shifting coefficient kappa per step (0: off): after the drift each "
        "particle moves by -kappa r_c^2 grad C (C the particle concentration; at most 0.05 "
        "spacings), with its volume, surfactant and momentum remapped conservatively "
        "(lamella.physics.shifting). A kinematic regulariser without the background pressure's "
        "shear rigidity.")
    thickness_blend_rate: float = parameter(
        10.0, unit="1/s", ge=0, scene="solver.thickness_blend_rate",
        description="Rate at which the advected thickness relaxes towards the thickness from "
        "the particle distribution.")
    hold_particles: bool = parameter(
        False, unit="", scene="solver.hold_particles",
        description="Hold every particle where it is (no forces, no motion, velocities 0): only "
        "transport runs (drainage, surfactant diffusion, the thickness) and the topology stage, "
        "at the transport's own stability bounds; for processes far slower than the film's "
        "mechanics, e.g. the drainage of a film held in a frame.")
    courant: float = parameter(0.8, unit="-", gt=0, le=1, scene="solver.courant",
                               description="dt = courant x the smallest stability bound.")
    max_dt: float = parameter(1.0e-3, unit="s", gt=0, scene="solver.max_dt",
                              description="Largest time step.")
    max_speed: float = parameter(100.0, unit="m/s", gt=0, scene="solver.max_speed",
                                 description="A particle faster than this stops the run as "
                                 "unstable.")

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "equation_of_state",
             parse_enum(EquationOfState, self.equation_of_state, "equation_of_state"))
        set_(self, "kernel", KernelKind.parse(self.kernel))
        gravity = np.asarray(self.gravity, dtype=np.float64)
        if gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
            raise ValueError(f"gravity: {self.gravity!r}; allowed: three finite numbers, m/s^2")
        set_(self, "gravity", tuple(float(g) for g in gravity))
        axis = np.asarray(self.gravity_rotation_axis, dtype=np.float64)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or not np.any(axis):
            raise ValueError(f"gravity_rotation_axis: {self.gravity_rotation_axis!r}; allowed: "
                             "three finite numbers, not all 0")
        set_(self, "gravity_rotation_axis", tuple(float(a) for a in axis))
        check(self)
        if not self.minimum_tension < self.tension_clean:
            raise ValueError(f"minimum_tension: {self.minimum_tension!r} N/m; allowed: >= 0 and "
                             f"below tension_clean = {self.tension_clean!r} N/m")
        if self.drainage and not self.viscosity > 0.0:
            raise ValueError(f"drainage: true needs viscosity > 0 Pa s (the Poiseuille "
                             f"mobility h^3 / (12 mu)); viscosity is {self.viscosity!r} Pa s")

    @property
    def collapse_concentration(self) -> float:
        """Gamma_c, mol/m^2: where the equation of state reaches ``minimum_tension`` (inf
        without one; ``lamella.physics.surfactant``)."""
        return collapse_concentration(self.equation_of_state, self.tension_clean,
                                      self.temperature, self.saturation_concentration,
                                      self.minimum_tension)

    def gravity_at(self, time: float) -> np.ndarray:
        """Gravity at ``time`` (s), (3,) m/s^2: ``gravity`` turned by gravity_rotation_rate x
        time about gravity_rotation_axis (Rodrigues' formula)."""
        g = np.asarray(self.gravity, dtype=np.float64)
        angle = self.gravity_rotation_rate * time
        if angle == 0.0:
            return g
        k = np.asarray(self.gravity_rotation_axis)
        k = k / np.linalg.norm(k)
        c, s = np.cos(angle), np.sin(angle)
        return g * c + np.cross(k, g) * s + k * (k @ g) * (1.0 - c)

    def replace(self, **changes: object) -> FilmParameters:
        """A copy with some fields changed (checked again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        values.update(changes)
        return FilmParameters(**values)  # type: ignore[arg-type]

