"""Air inertia as an added mass per film area on normal motion (potential flow).

For a bubble of radius R the air inside and outside moves with a shape mode of degree l; its
kinetic energy adds rho_air R (1/(l + 1) + 1/l) per unit film area (inside: 1/l, outside:
1/(l + 1)). For a 3 cm bubble and l = 2 that is 0.03 kg/m^2, 60 times a 500 nm film's 5e-4 kg/m^2:
the air, not the film, sets a bubble's ringing. A flat film's flexural wave of wavenumber k carries
2 rho_air / k (both sides). One constant is right for one mode scale only: choose the mode that
matters (PHYSICS.md 3b).
"""

from __future__ import annotations

import numbers

from lamella._validate import positive

__all__ = ["AIR_DENSITY", "bubble_added_mass", "flat_film_added_mass"]

AIR_DENSITY = 1.204  # kg/m^3 at 20 C, 1 atm


def bubble_added_mass(radius: float, degree: int = 2, air_density: float = AIR_DENSITY) -> float:
    """rho_air R (1/(l + 1) + 1/l), kg/m^2, for shape mode ``degree`` l >= 1 of a bubble of
    ``radius`` R (m)."""
    radius = positive("radius", radius, "m")
    if isinstance(degree, bool) or not (isinstance(degree, numbers.Integral) and degree >= 1):
        raise ValueError(f"degree: {degree!r}; allowed: an integer >= 1")
    degree = int(degree)
    return positive("air_density", air_density, "kg/m^3") * radius * (
        1.0 / (degree + 1) + 1.0 / degree)


def flat_film_added_mass(wavenumber: float, air_density: float = AIR_DENSITY) -> float:
    """2 rho_air / k, kg/m^2, for a flexural wave of ``wavenumber`` k (1/m) on a flat film."""
    return 2.0 * positive("air_density", air_density, "kg/m^3") / positive(
        "wavenumber", wavenumber, "1/m")
