"""The preview's soap-film look (``render_film``): properties a soap film has in a photograph,
measured on images of a bubble and a flat film: a black film is invisible, what lies behind
shows through, the colour is the film's physical reflectance of the light it mirrors (no
exposure boost: its saturation and brightness are the film's), and a thickness pattern shows as
colour variation where a uniform film shows none."""

import numpy as np
import pytest

from lamella import initial, sample
from lamella.render.interference import film_reflectance_rgb
from lamella.render.preview import Camera, render_film, studio_radiance

SIZE = (240, 160)
RADIUS = 0.01


@pytest.fixture(scope="module")
def bubble():
    film = sample.sphere(RADIUS, RADIUS / 15, 5e-7)
    areas = np.full(film.count, 4 * np.pi * RADIUS**2 / film.count)
    camera = Camera.fit(film.positions)
    return film, areas, camera


def _render(bubble, thickness, droplets=None, shift=0.0):
    film, areas, camera = bubble
    return render_film(film.positions + shift, film.normals, areas, thickness, camera, *SIZE,
                       droplets=droplets)


def _background(bubble):
    image, hits = _render(bubble, np.full(bubble[0].count, 5e-7), shift=-1.0e3)  # out of view
    assert hits == 0
    return image


@pytest.fixture(scope="module")
def disk():
    """A flat 1 cm film seen face on from 5 cm: it mirrors the studio's soft box behind the
    camera."""
    film = sample.disk(RADIUS, RADIUS / 20, 5e-7)
    areas = np.full(film.count, np.pi * RADIUS**2 / film.count)
    return film, areas, Camera((0.0, 0.0, 0.05), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def _linear(image):
    """The linear radiance behind ``render_film``'s tone map (exposure 1)."""
    srgb = np.where(image <= 0.04045, image / 12.92, ((image + 0.055) / 1.055) ** 2.4)
    return -np.log1p(-np.minimum(srgb, 1.0 - 1e-12))


def test_a_black_film_is_invisible(bubble):
    black, hits = _render(bubble, np.zeros(bubble[0].count))
    background = _background(bubble)
    print(f"black film: {hits} pixels covered, largest difference from the bare studio "
          f"{np.abs(black - background).max():.2e}")
    assert hits > 0.1 * SIZE[0] * SIZE[1]
    assert np.abs(black - background).max() < 1e-12


def test_what_lies_behind_shows_through_the_film(bubble):
    film = bubble[0]
    h = np.full(film.count, 5e-7)
    drop = (np.array([[0.0, 0.0, 0.0]]), np.array([0.25 * RADIUS]))  # inside the bubble
    with_drop, _ = _render(bubble, h, droplets=drop)
    without, _ = _render(bubble, h)
    bare_drop, _ = render_film(film.positions - 1e3, film.normals, bubble[1], h, bubble[2],
                               *SIZE, droplets=drop)
    background = _background(bubble)
    seen = np.abs(bare_drop - background).sum(axis=2) > 0.05
    contrast = np.abs(with_drop - without).sum(axis=2)[seen].mean()
    bare = np.abs(bare_drop - background).sum(axis=2)[seen].mean()
    print(f"a drop inside the bubble: contrast through the film {contrast:.3f}, bare "
          f"{bare:.3f} (ratio {contrast / bare:.2f})")
    assert seen.sum() > 50
    # the front film lets through 1 - R > 0.9; the drop also hides the far side's reflection
    assert contrast > 0.7 * bare


@pytest.mark.parametrize("thickness", [1.2e-7, 5e-7, 9e-7])
def test_the_film_shows_its_physical_reflectance_of_the_light_it_mirrors(disk, thickness):
    film, areas, camera = disk
    seen, _ = render_film(film.positions, film.normals, areas, np.full(film.count, thickness),
                          camera, *SIZE)
    black, _ = render_film(film.positions, film.normals, areas, np.zeros(film.count), camera,
                           *SIZE)
    mirrored = studio_radiance(-np.asarray([[0.0, 0.0, -1.0]]), camera)[0]  # back to the camera
    centre = (SIZE[1] // 2, SIZE[0] // 2)
    behind = _linear(black[centre])
    measured = (_linear(seen[centre]) - behind) / (mirrored - behind)
    expected = film_reflectance_rgb(thickness, 0.0)
    print(f"{thickness * 1e9:.0f} nm face on: reflectance {np.round(measured, 4)}, Airy "
          f"{np.round(expected, 4)}")
    np.testing.assert_allclose(measured, expected, atol=2e-3)
    assert measured.max() < 0.1  # a water film reflects at most about 8 % face on


def test_a_thickness_pattern_shows_as_colour_variation(disk):
    film, areas, camera = disk
    field, _ = initial.noise_field(film.positions, 2e-3, seed=3)
    noisy = 5e-7 * initial.thickness_factor(field, np.ones(film.count), 0.3)
    spread = {}
    for name, h in (("uniform", np.full(film.count, 5e-7)), ("patterned", noisy)):
        image, _ = render_film(film.positions, film.normals, areas, h, camera, *SIZE)
        middle = image[SIZE[1] // 4: 3 * SIZE[1] // 4, SIZE[0] // 2 - SIZE[1] // 4:
                       SIZE[0] // 2 + SIZE[1] // 4].reshape(-1, 3)
        chromaticity = middle / np.maximum(middle.sum(axis=1), 1e-12)[:, None]
        spread[name] = float(chromaticity.std(axis=0).max())
    print(f"chromaticity spread over the film's middle: uniform {spread['uniform']:.4f}, "
          f"patterned {spread['patterned']:.4f}")
    assert spread["patterned"] > 3.0 * spread["uniform"]


def test_thick_films_show_their_incoherent_white(disk):
    """A wet film (tens of um) reflects white, the same at any thickness beyond the coherent
    limit (and the reflectance table is built once, whatever the thickness)."""
    film, areas, camera = disk
    images = [render_film(film.positions, film.normals, areas, np.full(film.count, h), camera,
                          *SIZE)[0] for h in (2e-5, 5e-5)]
    black, _ = render_film(film.positions, film.normals, areas, np.zeros(film.count), camera,
                           *SIZE)
    centre = (SIZE[1] // 2, SIZE[0] // 2)
    mirrored = studio_radiance(-np.asarray([[0.0, 0.0, -1.0]]), camera)[0]
    behind = _linear(black[centre])
    reflect = (_linear(images[0][centre]) - behind) / (mirrored - behind)
    r1 = ((1.33 - 1.0) / (1.33 + 1.0)) ** 2  # one face, normal incidence
    print(f"20 um face on: reflectance {np.round(reflect, 4)}; incoherent 2 R1 / (1 + R1) = "
          f"{2 * r1 / (1 + r1):.4f}")
    np.testing.assert_array_equal(images[0], images[1])
    np.testing.assert_allclose(reflect, 2 * r1 / (1 + r1), rtol=0.03)
