"""The physical and numerical parameters of a film simulation, SI units, checked on construction.

One parameter set for every scene: the defaults are a soap film (PHYSICS.md 3b): water's density
and viscosity, gamma = 0.03 N/m per face at the default surfactant concentration, a film
elasticity E = 20 mN/m (linear equation of state), no air loading. Every factor that is not
physics (background pressure, regulariser, blend rate, Courant number) is named and documented.
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

from lamella._validate import parse_enum
from lamella.kernels import KernelKind
from lamella.physics.surfactant import EquationOfState

__all__ = ["FilmParameters", "MarangoniForm"]


class MarangoniForm(enum.Enum):
    """How the tangential (Marangoni) force is discretised."""

    SYMMETRIC = "symmetric"  # pair form of 2 (gamma0 - gamma) + p_b: conservative, regular
    CORRECTED = "corrected"  # 2 grad(gamma) / (rho h), corrected gradient: exact at rest, but
    # unstable on disordered flat films (docs/design/dynamics.md)


@dataclass(frozen=True)
class FilmParameters:
    """Parameters of the thin-film model.

    Physics:
        density: liquid density rho, kg/m^3 (> 0).
        viscosity: dynamic viscosity mu, Pa s (>= 0).
        tension_clean: gamma0 of the equation of state, N/m (> 0): the tension without
            surfactant of the linear law (its intercept at the working point, 0.04 N/m so that
            the default concentration gives 0.03 N/m), or of the Langmuir law (0.072 for water).
        equation_of_state: "linear" or "langmuir".
        temperature: T, K (> 0).
        saturation_concentration: Gamma_inf of the Langmuir law, mol/m^2 (> 0).
        surface_diffusivity: D_s of the surfactant, m^2/s (>= 0).
        gravity: (3,) acceleration, m/s^2.
        air_added_mass: air loading per film area on normal motion, kg/m^2 (>= 0); for a bubble
            use ``lamella.physics.air.bubble_added_mass`` (rho_air R (1/(l+1) + 1/l)).
        thickness_capillarity: include the in-film pressure of the thickness profile,
            a = (gamma / (2 rho)) grad_s(LB_s h) (the two interfaces' Laplace pressures of a
            thickness ripple).
        trouton_viscosity: include the in-plane extensional viscous term
            a = (4 mu / rho) grad_s(div_s u) (Trouton's 4 mu for a sheet).

    Numerics:
        kernel: "wendland_c2" or "cubic_spline".
        support_factor: kernel support radius in particle spacings (> 1).
        marangoni_form: "symmetric" (default; the pair form of the 2-D pressure
            2 (gamma0 - gamma) + p_b, momentum-conserving, keeps particles regular) or
            "corrected" (2 grad(gamma) / (rho h) with the corrected gradient: no spurious flow at
            rest, but unstable on disordered flat films).
        background_pressure: p_b, N/m (>= 0): a constant 2-D pressure added to the tangential
            pair force; its gradient is zero, it only keeps the particles regular.
        hyperviscosity: eps >= 0, the tangential regulariser: per step v -= eps (dx / pi)^4
            P L(L(P v)), which removes the fraction eps of a grid-scale tangential mode and
            (2 dx / lambda)^4 eps of a mode of wavelength lambda (0.3: PHYSICS.md 3d).
        xsph: XSPH velocity smoothing factor in [0, 1): positions move with
            v_i + xsph sum_j (A_j W_ij / sum_k A_k W_ik)(v_j - v_i), momentum-conserving.
        artificial_viscosity: extra kinematic viscosity, m^2/s (>= 0), off by default.
        thickness_blend_rate: rate at which the advected thickness relaxes towards the thickness
            from the particle distribution, 1/s (>= 0).
        courant: dt = courant x the smallest time-step bound (0 < courant <= 1).
        max_dt: upper bound of the time step, s (> 0).
        max_speed: a particle faster than this stops the run as unstable, m/s (> 0).
    """

    density: float = 1000.0
    viscosity: float = 1.0e-3
    tension_clean: float = 0.04
    equation_of_state: EquationOfState | str = EquationOfState.LINEAR
    temperature: float = 293.15
    saturation_concentration: float = 6.0e-6
    surface_diffusivity: float = 1.0e-9
    gravity: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0)
    air_added_mass: float = 0.0
    thickness_capillarity: bool = False
    trouton_viscosity: bool = False
    kernel: KernelKind | str = KernelKind.WENDLAND_C2
    support_factor: float = 3.0
    background_pressure: float = 0.01
    marangoni_form: MarangoniForm | str = MarangoniForm.SYMMETRIC
    hyperviscosity: float = 0.3
    xsph: float = 0.0
    artificial_viscosity: float = 0.0
    thickness_blend_rate: float = 10.0
    courant: float = 0.8
    max_dt: float = 1.0e-3
    max_speed: float = 100.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "equation_of_state",
             parse_enum(EquationOfState, self.equation_of_state, "equation_of_state"))
        set_(self, "kernel", KernelKind.parse(self.kernel))
        set_(self, "marangoni_form", parse_enum(MarangoniForm, self.marangoni_form,
                                                "marangoni_form"))
        gravity = np.asarray(self.gravity, dtype=np.float64)
        if gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
            raise ValueError(f"gravity: {self.gravity!r}; allowed: three finite numbers, m/s^2")
        set_(self, "gravity", tuple(float(g) for g in gravity))
        rules = {
            "density": (">", 0.0, "kg/m^3"), "viscosity": (">=", 0.0, "Pa s"),
            "tension_clean": (">", 0.0, "N/m"), "temperature": (">", 0.0, "K"),
            "saturation_concentration": (">", 0.0, "mol/m^2"),
            "surface_diffusivity": (">=", 0.0, "m^2/s"), "air_added_mass": (">=", 0.0, "kg/m^2"),
            "support_factor": (">", 1.0, "spacings"), "background_pressure": (">=", 0.0, "N/m"),
            "artificial_viscosity": (">=", 0.0, "m^2/s"), "hyperviscosity": (">=", 0.0, "-"),
            "thickness_blend_rate": (">=", 0.0, "1/s"), "max_dt": (">", 0.0, "s"),
            "max_speed": (">", 0.0, "m/s"),
        }
        for name, (op, bound, unit) in rules.items():
            value = getattr(self, name)
            ok = _is_real(value) and math.isfinite(value) and (
                value > bound if op == ">" else value >= bound)
            if not ok:
                raise ValueError(f"{name}: {value!r}; allowed: a finite value {op} {bound} {unit}")
        if not (_is_real(self.courant) and 0.0 < self.courant <= 1.0):
            raise ValueError(f"courant: {self.courant!r}; allowed: 0 < courant <= 1")
        if not (_is_real(self.xsph) and 0.0 <= self.xsph < 1.0):
            raise ValueError(f"xsph: {self.xsph!r}; allowed: 0 <= xsph < 1")

    def replace(self, **changes: object) -> FilmParameters:
        """A copy with some fields changed (checked again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.init}
        values.update(changes)
        return FilmParameters(**values)  # type: ignore[arg-type]


def _is_real(value: object) -> bool:
    """A real number (NumPy scalars included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)
