"""Physically based thin-film interference colour of a free soap film, in SI units.

A film of thickness h (m) and refractive index n (air, n = 1, on both sides, no absorption) lit
by CIE D65 at incidence angle theta (rad) reflects the Airy two-interface multiple-beam spectrum

    R = (r1^2 + r2^2 + 2 r1 r2 cos d) / (1 + r1^2 r2^2 + 2 r1 r2 cos d),
    d = 4 pi n h cos(theta_t) / lambda,    sin(theta_t) = sin(theta) / n,

with r1, r2 the Fresnel amplitude coefficients of the air-film and film-air interfaces (s and p,
averaged: unpolarised light). The spectrum is integrated against the CIE 1931 2-degree
colour-matching functions (360-780 nm, 1 nm steps; D65 linearly interpolated from the CIE 5 nm
table, as CIE 015 recommends) into XYZ (perfect reflector: Y = 1), then exposed and encoded as
sRGB (IEC 61966-2-1). Tables: ``data/`` (see ``data/README.md``).
"""

from __future__ import annotations

import json
import math
import os
from functools import cache
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lamella.io.atomic import atomic_write_text

__all__ = [
    "DEFAULT_EXPOSURE",
    "color_table",
    "display_color",
    "film_color",
    "film_reflectance",
    "film_reflectance_rgb",
    "film_xyz",
    "linear_to_srgb",
    "lookup_color",
    "srgb_to_linear",
    "thickness_rows",
    "thickness_table",
    "write_paraview_colormap",
]

DEFAULT_EXPOSURE = 10.0
"""Default factor on XYZ before sRGB encoding (dimensionless). A water film reflects at most
4 r^2 / (1 + r^2)^2 ~ 7.7 % at normal incidence (n = 1.33), so unexposed colours would be near
black. With 10.0 the brightest colours at normal incidence (first-order white and yellow at
100-160 nm: peak linear channel 0.94; the brightest of all, second order near 570 nm: 0.99) stay
unclipped; oblique views reflect more (s light) and get gamut-mapped (see ``film_color``)."""

_WAVELENGTHS_NM = np.arange(360.0, 781.0, 1.0)
_CHUNK = 4096  # films per block in film_xyz: bounds the (block, wavelength) temporaries
# IEC 61966-2-1 XYZ (D65) -> linear sRGB.
_XYZ_TO_SRGB = np.array([[3.2406, -1.5372, -0.4986],
                         [-0.9689, 1.8758, 0.0415],
                         [0.0557, -0.2040, 1.0570]])


def _read_table(name: str) -> NDArray[np.float64]:
    """Numeric rows of a packaged CSV ('#' comment lines, one column-name line)."""
    text = resources.files("lamella.render").joinpath("data", name).read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    return np.array([[float(v) for v in row.split(",")] for row in rows[1:]])


@cache
def _xyz_weights() -> NDArray[np.float64]:
    """(W, 3) weights: XYZ = R @ weights for a reflectance R sampled on ``_WAVELENGTHS_NM``."""
    cmf = _read_table("cie1931_2deg_cmf.csv")
    d65 = _read_table("cie_d65_spd.csv")
    rows = np.searchsorted(cmf[:, 0], _WAVELENGTHS_NM)
    if not np.array_equal(cmf[rows, 0], _WAVELENGTHS_NM):
        raise RuntimeError("CIE 1931 table does not cover 360-780 nm in 1 nm steps")
    power = np.interp(_WAVELENGTHS_NM, d65[:, 0], d65[:, 1])
    weights = power[:, None] * cmf[rows, 1:4]
    weights /= weights[:, 1].sum()
    weights.setflags(write=False)
    return weights


def _checked(value: ArrayLike, name: str, low: float, high: float = math.inf, *,
             low_open: bool = False, high_open: bool = False, unit: str = "") -> NDArray:
    """``value`` as a float array; ValueError naming ``name`` if any entry is outside range."""
    arr = np.asarray(value, dtype=float)
    bad = ~np.isfinite(arr) | (arr <= low if low_open else arr < low)
    bad |= arr >= high if high_open else arr > high
    if np.any(bad):
        shown = arr if arr.ndim == 0 else arr[bad].flat[0]
        lo, hi = "(" if low_open else "[", ")" if high_open or high == math.inf else "]"
        raise ValueError(f"{name} must be finite and in {lo}{low:g}, {high:g}{hi}{unit}, "
                         f"got {float(shown)!r}")
    return arr


def _check_common(angle_rad: ArrayLike, n_film: ArrayLike) -> tuple[NDArray, NDArray]:
    angle = _checked(angle_rad, "angle_rad", 0.0, math.pi / 2, high_open=True, unit=" rad")
    n = _checked(n_film, "n_film", 1.0)
    return angle, n


def _airy(r1: NDArray, r2: NDArray, cos_d: NDArray) -> NDArray:
    """Reflectance of two interfaces with real amplitude coefficients r1, r2 and phase d."""
    c = 2.0 * r1 * r2 * cos_d
    return (r1 * r1 + r2 * r2 + c) / (1.0 + (r1 * r2) ** 2 + c)


def _reflectance(h: NDArray, lam: NDArray, theta: NDArray, n: NDArray) -> NDArray:
    cos_i = np.cos(theta)
    cos_t = np.sqrt(1.0 - (np.sin(theta) / n) ** 2)  # n >= 1: no total internal reflection
    rs1 = (cos_i - n * cos_t) / (cos_i + n * cos_t)  # air -> film, s
    rs2 = (n * cos_t - cos_i) / (n * cos_t + cos_i)  # film -> air, s
    rp1 = (n * cos_i - cos_t) / (n * cos_i + cos_t)  # air -> film, p
    rp2 = (cos_t - n * cos_i) / (cos_t + n * cos_i)  # film -> air, p
    cos_d = np.cos(4.0 * math.pi * n * h * cos_t / lam)
    return 0.5 * (_airy(rs1, rs2, cos_d) + _airy(rp1, rp2, cos_d))


def film_reflectance(thickness_m: ArrayLike, wavelength_m: ArrayLike, angle_rad: ArrayLike = 0.0,
                     n_film: ArrayLike = 1.33) -> NDArray[np.float64]:
    """Unpolarised reflectance (0..1) of a free, absorption-free film in air.

    Args (all broadcast together):
        thickness_m: film thickness h, m, finite and >= 0.
        wavelength_m: vacuum wavelength lambda, m, finite and > 0.
        angle_rad: incidence angle in air, rad, in [0, pi/2).
        n_film: refractive index of the film, >= 1 (n < 1 would allow total internal
            reflection, which this real-coefficient formula does not cover).

    Returns:
        The mean of the s and p Airy reflectances (exact multiple-beam sum), broadcast shape.
    """
    h = _checked(thickness_m, "thickness_m", 0.0, unit=" m")
    lam = _checked(wavelength_m, "wavelength_m", 0.0, low_open=True, unit=" m")
    theta, n = _check_common(angle_rad, n_film)
    return _reflectance(h, lam, theta, n)


def film_xyz(thickness_m: ArrayLike, angle_rad: ArrayLike = 0.0,
             n_film: ArrayLike = 1.33) -> NDArray[np.float64]:
    """CIE 1931 XYZ of D65 light reflected by the film, shape (..., 3); perfect reflector Y = 1.

    Args (broadcast together to the shape ``...``): thickness_m (m, >= 0), angle_rad (rad, in
    [0, pi/2)), n_film (>= 1), as in ``film_reflectance``.
    """
    h = _checked(thickness_m, "thickness_m", 0.0, unit=" m")
    theta, n = _check_common(angle_rad, n_film)
    h, theta, n = np.broadcast_arrays(h, theta, n)
    shape = h.shape
    h, theta, n = (a.reshape(-1, 1) for a in (h, theta, n))
    weights = _xyz_weights()
    lam = _WAVELENGTHS_NM * 1e-9
    out = np.empty((h.shape[0], 3))
    for s in range(0, h.shape[0], _CHUNK):
        block = slice(s, s + _CHUNK)
        out[block] = _reflectance(h[block], lam, theta[block], n[block]) @ weights
    return out.reshape(*shape, 3)


def film_reflectance_rgb(thickness_m: ArrayLike, angle_rad: ArrayLike = 0.0,
                         n_film: ArrayLike = 1.33) -> NDArray[np.float64]:
    """The film's reflectance of D65 light in linear sRGB, shape (..., 3), in [0, 1]: the
    reflected XYZ (``film_xyz``, perfect reflector Y = 1) through the IEC 61966-2-1 matrix, so a
    perfect reflector is (1, 1, 1); channels outside [0, 1] (saturated colours out of the sRGB
    gamut) are clipped. Arguments as in ``film_xyz``. Its complement 1 - R is the light the film
    lets through (no absorption)."""
    return np.clip(film_xyz(thickness_m, angle_rad, n_film) @ _XYZ_TO_SRGB.T, 0.0, 1.0)


def linear_to_srgb(linear: NDArray) -> NDArray[np.float64]:
    """The sRGB transfer function (IEC 61966-2-1) of linear values in [0, 1]."""
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def srgb_to_linear(srgb: NDArray) -> NDArray[np.float64]:
    """The inverse of ``linear_to_srgb``."""
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _xyz_to_srgb(xyz: NDArray, exposure: float) -> NDArray[np.float64]:
    rgb = (exposure * xyz) @ _XYZ_TO_SRGB.T
    rgb = np.maximum(rgb, 0.0)
    peak = rgb.max(axis=-1, keepdims=True)
    return linear_to_srgb(rgb / np.maximum(peak, 1.0))


def film_color(thickness_m: ArrayLike, angle_rad: ArrayLike = 0.0, n_film: ArrayLike = 1.33,
               exposure: float = DEFAULT_EXPOSURE) -> NDArray[np.float64]:
    """sRGB colour (..., 3), in [0, 1], of the film under D65 (see ``film_xyz`` for arguments).

    Pipeline: XYZ (perfect reflector Y = 1) times ``exposure`` (dimensionless, > 0; default
    ``DEFAULT_EXPOSURE``), IEC 61966-2-1 matrix to linear sRGB, gamut mapping, sRGB transfer
    function. Gamut mapping: negative linear channels are clipped to 0 (out-of-gamut saturated
    colours), then a pixel whose largest channel exceeds 1 is divided by that channel, which keeps
    its chromaticity (hue and saturation) and lowers only its brightness.
    """
    exposure = float(_checked(exposure, "exposure", 0.0, low_open=True))
    return _xyz_to_srgb(film_xyz(thickness_m, angle_rad, n_film), exposure)


TABLE_STEP = 2e-9
"""Thickness step of ``thickness_table``, m."""
COHERENT_LIMIT = 4e-6
"""Films thicker than this (m) take their incoherent colour (white) in ``thickness_table``: at
4 um about ten interference fringes cross the visible spectrum, which the eye averages; the
colour is the mean over the 0.6 um above the limit."""


def thickness_table(colour) -> NDArray[np.float64]:
    """The rows ``colour(h)`` (an array (S, ...) for S thicknesses h, m) at 0 to
    ``COHERENT_LIMIT`` in ``TABLE_STEP`` steps, and one last row for thicker films: the mean of
    ``colour`` over the 0.6 um above the limit (301 samples)."""
    grid = np.arange(0.0, COHERENT_LIMIT + 0.5 * TABLE_STEP, TABLE_STEP)
    thick = np.linspace(COHERENT_LIMIT, COHERENT_LIMIT + 6e-7, 301)
    return np.concatenate([colour(grid), colour(thick).mean(axis=0)[None]])


def thickness_rows(table: NDArray, thickness: NDArray
                   ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]]:
    """(i, f, beyond) for a linear lookup of ``thickness`` (m) in a ``thickness_table``: rows i
    and i + 1 with weight f (...,) on row i + 1, and where the film is thicker than
    ``COHERENT_LIMIT`` (those take the table's last row)."""
    x = np.clip(thickness / TABLE_STEP, 0.0, table.shape[0] - 2 - 1e-6)
    i = x.astype(int)
    return i, x - i, thickness > COHERENT_LIMIT


@cache
def _display_table() -> NDArray[np.float64]:
    return thickness_table(lambda h: srgb_to_linear(film_color(h, 0.0)))


def display_color(thickness_m: ArrayLike) -> NDArray[np.float64]:
    """A display colour (..., 3) in LINEAR sRGB of films of ``thickness_m`` (m): ``film_color``
    face on at its default exposure, decoded from the sRGB transfer function (what USD's
    ``displayColor`` and DCC viewports expect), linear in a ``thickness_table`` (2 nm steps to
    ``COHERENT_LIMIT``, the incoherent white beyond)."""
    h = _checked(thickness_m, "thickness_m", 0.0, unit=" m")
    table = _display_table()
    i, f, beyond = thickness_rows(table, h)
    out = (1.0 - f[..., None]) * table[i] + f[..., None] * table[i + 1]
    return np.where(beyond[..., None], table[-1], out)


def color_table(max_thickness_m: float = 1.5e-6, samples: int = 1501, angle_rad: float = 0.0,
                n_film: float = 1.33, exposure: float = DEFAULT_EXPOSURE
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bake ``film_color`` on ``samples`` evenly spaced thicknesses from 0 to max_thickness_m (m).

    Returns:
        (thicknesses (S,) in m, rgb (S, 3) sRGB in [0, 1]), the ``table`` of ``lookup_color``.
    """
    top = float(_checked(max_thickness_m, "max_thickness_m", 0.0, low_open=True, unit=" m"))
    if int(samples) != samples or samples < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    thickness = np.linspace(0.0, top, int(samples))
    return thickness, film_color(thickness, angle_rad, n_film, exposure)


def lookup_color(thickness_m: ArrayLike,
                 table: tuple[NDArray[np.float64], NDArray[np.float64]]) -> NDArray[np.float64]:
    """sRGB (..., 3) by linear interpolation in a ``color_table`` (fast path for many particles).

    Thicknesses (m, finite, >= 0) beyond the table's last entry get its last colour. Error vs
    ``film_color`` with the default 1 nm table (measured at 0, 30, 60 degrees; tested): 99 % of
    thicknesses within 0.002 per channel, RMS ~4e-4, worst 0.04 (~10/255), reached only next to
    the kinks where a channel is gamut-clipped at 0 (the sRGB curve is steep there).
    """
    h = _checked(thickness_m, "thickness_m", 0.0, unit=" m")
    thickness, rgb = (np.asarray(a, dtype=float) for a in table)
    if thickness.ndim != 1 or rgb.shape != (thickness.size, 3) or thickness.size < 2:
        raise ValueError(f"table must be (thicknesses (S,), rgb (S, 3)), got shapes "
                         f"{thickness.shape} and {rgb.shape}")
    return np.stack([np.interp(h, thickness, rgb[:, c]) for c in range(3)], axis=-1)


def write_paraview_colormap(path: str | os.PathLike[str], max_thickness_m: float = 1.5e-6,
                            samples: int = 256, angle_rad: float = 0.0, n_film: float = 1.33,
                            exposure: float = DEFAULT_EXPOSURE,
                            name: str = "lamella thin-film interference") -> None:
    """Write a ParaView colour-map preset (JSON for "Import Presets") of ``film_color``.

    The file holds ``[{"Name": name, "ColorSpace": "RGB", "RGBPoints": [x0, r0, g0, b0, ...]}]``
    with x the thickness in nm from 0 to max_thickness_m (given in m) at ``samples`` points,
    written atomically. Apply it to a thickness array in nm with the range 0..max.
    """
    thickness, rgb = color_table(max_thickness_m, samples, angle_rad, n_film, exposure)
    points: list[float] = []
    for h, colour in zip(thickness * 1e9, rgb, strict=True):
        points += [round(float(h), 6), *(round(float(c), 6) for c in colour)]
    preset = [{"Name": name, "ColorSpace": "RGB", "NanColor": [0.0, 0.0, 0.0],
               "RGBPoints": points}]
    atomic_write_text(path, json.dumps(preset, indent=1) + "\n")
