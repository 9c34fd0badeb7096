"""Thin-film interference colour: optics, colorimetry against colour-science, tables, errors."""

from __future__ import annotations

import json
import math

import colour
import numpy as np
import pytest

from lamella.render.interference import (
    DEFAULT_EXPOSURE,
    color_table,
    film_color,
    film_reflectance,
    film_xyz,
    lookup_color,
    write_paraview_colormap,
)

NM = 1e-9
D65_WHITE = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]


def _lch(thickness_m, angle_rad=0.0, exposure=DEFAULT_EXPOSURE):
    """CIE LCh(ab) of the exposed film XYZ (D65 white), hue in degrees."""
    lab = colour.XYZ_to_Lab(exposure * film_xyz(thickness_m, angle_rad), D65_WHITE)
    return colour.Lab_to_LCHab(lab)


# --- optics ------------------------------------------------------------------------------------

def test_normal_incidence_closed_form():
    h = np.linspace(0.0, 3e-6, 301)[:, None]
    lam = np.linspace(360e-9, 830e-9, 95)[None, :]
    for n in (1.33, 1.5, 2.4):
        r = (n - 1.0) / (n + 1.0)
        d = 4.0 * math.pi * n * h / lam
        expected = 2 * r**2 * (1 - np.cos(d)) / (1 + r**4 - 2 * r**2 * np.cos(d))
        np.testing.assert_allclose(film_reflectance(h, lam, 0.0, n), expected, rtol=0, atol=1e-12)


def _transfer_matrix_reflectance(h, lam, theta, n, polarisation):
    """Characteristic-matrix (Abelès) reflectance of one layer between two air half-spaces."""
    cos_t = np.sqrt(1 - (np.sin(theta) / n) ** 2)
    if polarisation == "s":
        eta_air, eta_film = np.cos(theta), n * cos_t
    else:
        eta_air, eta_film = 1 / np.cos(theta), n / cos_t
    delta = 2 * math.pi * n * h * cos_t / lam
    m11, m12 = np.cos(delta), 1j * np.sin(delta) / eta_film
    m21, m22 = 1j * eta_film * np.sin(delta), np.cos(delta)
    b = m11 + m12 * eta_air
    c = m21 + m22 * eta_air
    r = (eta_air * b - c) / (eta_air * b + c)
    return np.abs(r) ** 2


@pytest.mark.parametrize("angle_deg", [0.0, 20.0, 45.0, 60.0, 85.0])
def test_oblique_incidence_matches_transfer_matrix(angle_deg):
    theta = math.radians(angle_deg)
    h = np.linspace(0.0, 2e-6, 201)[:, None]
    lam = np.linspace(380e-9, 780e-9, 81)[None, :]
    for n in (1.33, 1.7):
        rs = _transfer_matrix_reflectance(h, lam, theta, n, "s")
        rp = _transfer_matrix_reflectance(h, lam, theta, n, "p")
        got = film_reflectance(h, lam, theta, n)
        np.testing.assert_allclose(got, 0.5 * (rs + rp), rtol=0, atol=1e-12)


def test_thin_limit_and_energy_bounds():
    lam = np.linspace(360e-9, 830e-9, 48)
    angles = np.radians([0, 30, 60, 89])[:, None]
    assert np.all(film_reflectance(0.0, lam, angles) == 0.0)
    thin = film_reflectance(np.array([1e-9, 1e-10, 1e-11, 1e-12])[:, None, None], lam, angles)
    assert np.all(np.diff(thin, axis=0) < 0) and thin[-1].max() < 1e-4
    # R ~ h^2 once the phase is small against 1 - r^2 (everywhere but near grazing):
    assert thin[0, :3].max() < 1e-3
    np.testing.assert_allclose(thin[2, :3] / thin[1, :3], 1e-2, rtol=1e-3)
    h = np.linspace(0, 5e-6, 501)[:, None, None]
    r = film_reflectance(h, lam, angles, np.array([1.0, 1.33, 3.5])[:, None, None, None])
    assert np.all(r >= 0.0) and np.all(r <= 1.0)
    assert np.all(r[0] < 1e-15)  # n = 1: no interfaces, nothing reflected


# --- colorimetry against colour-science ----------------------------------------------------

@pytest.mark.parametrize("angle_deg", [0, 30, 60])
def test_xyz_matches_colour_science(angle_deg):
    """Same spectra through colour.sd_to_XYZ (full 360-830 nm CMFs, colour's D65 handling)."""
    theta = math.radians(angle_deg)
    h = np.arange(0.0, 1500.1, 5.0) * NM
    shape = colour.SpectralShape(360, 830, 1)
    lam = shape.wavelengths * NM
    spectra = film_reflectance(h[:, None], lam[None, :], theta)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    d65 = colour.SDS_ILLUMINANTS["D65"]
    with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
        ref = colour.sd_to_XYZ(spectra, cmfs, d65, method="Integration", shape=shape) / 100.0
    ours = film_xyz(h, theta)
    lab_ours = colour.XYZ_to_Lab(DEFAULT_EXPOSURE * ours, D65_WHITE)
    lab_ref = colour.XYZ_to_Lab(DEFAULT_EXPOSURE * ref, D65_WHITE)
    delta_e = colour.delta_E(lab_ours, lab_ref, method="CIE 2000")
    print(f"angle {angle_deg} deg: max Delta E 2000 = {delta_e.max():.3g}")
    assert delta_e.max() < 0.5
    # sRGB: colour's exact-primaries matrix vs the 4-digit IEC matrix, where nothing is clipped.
    linear = colour.XYZ_to_sRGB(DEFAULT_EXPOSURE * ref, apply_cctf_encoding=False)
    inside = np.all((linear >= 0) & (linear <= 1), axis=-1)
    assert inside.sum() >= 10  # 60 deg: mostly brighter than the exposure's white
    np.testing.assert_allclose(film_color(h[inside], theta),
                               colour.XYZ_to_sRGB(DEFAULT_EXPOSURE * ref[inside]), atol=2e-3)


def test_perfect_reflector_normalisation():
    from lamella.render.interference import _xyz_weights

    white = _xyz_weights().sum(axis=0)  # XYZ of R = 1 at every wavelength
    assert white[1] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(white, colour.xy_to_XYZ(D65_WHITE), atol=2e-3)
    shape = colour.SpectralShape(360, 780, 1)
    with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
        ref = colour.sd_to_XYZ(np.ones(len(shape.wavelengths)), illuminant=colour.SDS_ILLUMINANTS[
            "D65"], method="Integration", shape=shape) / 100.0
    np.testing.assert_allclose(white, ref, atol=1e-9)
    for angle in (0.0, 1.2, 1.5):  # film_color is always a valid sRGB triple
        rgb = film_color(np.linspace(0, 3e-6, 300), angle)
        assert np.all((rgb >= 0) & (rgb <= 1))


def test_interference_order():
    # Black: R ~ h^2. At the default exposure L* is 0 / 15 / 33 / 47 at 0 / 10 / 20 / 30 nm
    # (silver at 100 nm: 90), Y below 10 % of the silver's for h <= 20 nm.
    y_silver = film_xyz(100 * NM)[1]
    thin = np.array([0.0, 5.0, 10.0, 20.0]) * NM
    assert np.all(film_xyz(thin)[:, 1] < 0.1 * y_silver)
    assert np.all(_lch(thin)[:, 0] < 35.0) and _lch(30 * NM)[0] < 50.0
    # Silver/white at 100 nm: the brightest film (max Y near 104 nm), L* 90, C* 5.
    silver = _lch(100 * NM)
    assert silver[0] > 85.0 and silver[1] < 10.0
    hh = np.arange(0.0, 1500.1, 1.0) * NM
    assert abs(hh[np.argmax(film_xyz(hh)[:, 1])] - 104 * NM) < 10 * NM
    # First order, hue angles h_ab (deg) at the default exposure:
    #   150 nm yellow 85.6 (C* 55), 205 nm purple/magenta 317.9 (C* 92), 245 nm blue 258.3 (C* 54);
    # second order: 340 nm yellow 89.8, 400 nm magenta 326.3.
    cases = {150: (70, 100), 205: (290, 340), 245: (240, 280), 340: (70, 100), 400: (300, 345)}
    for h_nm, (low, high) in cases.items():
        light, chroma, hue = _lch(h_nm * NM)
        assert low < hue < high and chroma > 30, (h_nm, light, chroma, hue)
    # The same order found by scanning: first yellow, then magenta, then blue, all below 300 nm.
    lch = _lch(np.arange(100.0, 500.0, 1.0) * NM)
    scan = np.arange(100.0, 500.0, 1.0)
    vivid = lch[:, 1] > 30

    def first(low, high, after):
        hits = scan[vivid & (lch[:, 2] > low) & (lch[:, 2] < high) & (scan > after)]
        return hits[0]

    yellow = first(70, 100, 0)
    magenta = first(290, 345, yellow)
    blue = first(240, 280, magenta)
    assert yellow < magenta < blue < 300
    # Washing out: above 1.5 um chroma stays below a tenth of the first order's.
    first_order = _lch(np.arange(0.0, 400.0, 2.0) * NM)[:, 1].max()
    thick = _lch(np.arange(1500.0, 3000.0, 2.0) * NM)[:, 1].max()
    assert thick < 0.1 * first_order


# --- table, lookup, ParaView ---------------------------------------------------------------

def test_table_and_lookup():
    thickness, rgb = table = color_table()
    assert thickness.shape == (1501,) and rgb.shape == (1501, 3)
    assert thickness[0] == 0.0 and thickness[-1] == pytest.approx(1.5e-6)
    np.testing.assert_allclose(lookup_color(thickness, table), rgb, atol=1e-12)
    h = np.random.default_rng(1).uniform(0.0, 1.5e-6, 20000)
    err = np.abs(lookup_color(h, table) - film_color(h)).max(axis=-1)
    assert err.max() < 0.05 and np.percentile(err, 99) < 0.005  # documented tolerance
    assert lookup_color(h.reshape(100, 200), table).shape == (100, 200, 3)
    np.testing.assert_allclose(lookup_color(5e-6, table), rgb[-1])  # clamped beyond the table


def test_paraview_colormap(tmp_path):
    path = tmp_path / "film.json"
    write_paraview_colormap(path, max_thickness_m=1e-6, samples=64)
    data = json.loads(path.read_text(encoding="utf-8"))
    assert isinstance(data, list) and len(data) == 1
    preset = data[0]
    assert isinstance(preset["Name"], str) and preset["ColorSpace"] == "RGB"
    points = np.array(preset["RGBPoints"]).reshape(-1, 4)
    assert points.shape == (64, 4)
    np.testing.assert_allclose(points[:, 0], np.linspace(0.0, 1000.0, 64), atol=1e-5)
    assert np.all(np.diff(points[:, 0]) > 0)
    assert np.all((points[:, 1:] >= 0) & (points[:, 1:] <= 1))
    np.testing.assert_allclose(points[:, 1:], film_color(points[:, 0] * NM, 0.0), atol=1e-6)
    assert [p.name for p in tmp_path.iterdir()] == ["film.json"]  # no temporary left


# --- errors --------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: film_reflectance(-1e-9, 500e-9), "thickness_m"),
        (lambda: film_reflectance(np.array([1e-7, np.nan]), 500e-9), "thickness_m"),
        (lambda: film_reflectance(1e-7, 0.0), "wavelength_m"),
        (lambda: film_reflectance(1e-7, -5e-7), "wavelength_m"),
        (lambda: film_reflectance(1e-7, 5e-7, n_film=0.9), "n_film"),
        (lambda: film_reflectance(1e-7, 5e-7, angle_rad=math.pi / 2), "angle_rad"),
        (lambda: film_xyz(np.inf), "thickness_m"),
        (lambda: film_xyz(1e-7, angle_rad=-0.1), "angle_rad"),
        (lambda: film_color(1e-7, exposure=0.0), "exposure"),
        (lambda: film_color(1e-7, n_film=np.nan), "n_film"),
        (lambda: color_table(max_thickness_m=0.0), "max_thickness_m"),
        (lambda: color_table(samples=1), "samples"),
        (lambda: lookup_color(-1.0, color_table(samples=3)), "thickness_m"),
        (lambda: lookup_color(1e-7, (np.zeros(3), np.zeros((4, 3)))), "table"),
    ],
)
def test_bad_inputs_raise(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_error_message_names_value_and_range():
    with pytest.raises(ValueError, match=r"angle_rad .*\[0, 1\.5708\) rad, got 2\.0"):
        film_color(1e-7, angle_rad=2.0)
    with pytest.raises(ValueError, match=r"thickness_m .*\[0, inf\) m, got -3e-09"):
        film_xyz(np.array([1e-7, -3e-9]))
