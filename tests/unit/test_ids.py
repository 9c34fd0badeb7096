"""Particle ids (``FilmState.ids``): kept through every step and topology change, fresh for new
particles and never reused, saved in checkpoints, written to frames and to USD ``ids``; and
the rest of what DCC tools read from the USD file: a display colour and a preview material."""

import numpy as np
import pytest

from lamella import sample
from lamella.io.vtk import read_vtp
from lamella.runner import run
from lamella.scene import load_scene
from lamella.state import FilmState
from lamella.topology.resample import resample


def test_default_ids_copies_and_bad_counters():
    film = sample.disk(0.01, 1e-3)
    np.testing.assert_array_equal(film.ids, np.arange(film.count))
    assert film.next_id == film.count
    twin = film.copy()
    twin.ids[0] = 99
    assert film.ids[0] == 0 and twin.next_id == film.next_id
    fields = {name: getattr(film, name) for name in ("positions", "velocities", "normals",
                                                     "tangent1", "volumes", "thickness",
                                                     "surfactant_amount", "flags")}
    with pytest.raises(ValueError, match="next_id: 3; allowed: > max"):
        FilmState(**fields, next_id=3)
    with pytest.raises(ValueError, match="ids: shape"):
        FilmState(**fields, ids=np.arange(3))


def test_resampling_keeps_ids_and_gives_fresh_ones():
    film = sample.disk(0.01, 1e-3, jitter=0.3, seed=2)
    film = FilmState(**{name: getattr(film, name) for name in (
        "positions", "velocities", "normals", "tangent1", "volumes", "thickness",
        "surfactant_amount", "flags")}, rims=film.rims, spacing=film.spacing,
        ids=np.arange(film.count) * 3 + 7)  # any ids: not indices
    areas = film.areas.copy()
    areas[::17] *= 4.0  # stretched: these split
    result = resample(film, areas, 1e-3, merge_factor=0.9)  # jittered pairs closer than that
    new = result.state
    assert result.inserted > 0 and result.merged > 0
    assert len(np.unique(new.ids)) == new.count
    fresh = new.ids[~np.isin(new.ids, film.ids)]
    print(f"{result.inserted} split, {result.merged} merged; fresh ids {fresh.min()}-"
          f"{fresh.max()}, next {new.next_id}")
    assert len(fresh) == result.inserted
    assert fresh.min() >= film.next_id and new.next_id == film.next_id + result.inserted
    merged = result.merged_pairs
    assert np.all(np.isin(film.ids[merged[:, 0]], new.ids))  # a pair keeps its first id
    assert not np.any(np.isin(film.ids[merged[:, 1]], new.ids))


def test_a_burst_keeps_ids_unique_and_never_reuses_one(tmp_path):
    scene = load_scene("bubble_burst", {"geometry.spacing": 1e-3, "output.frames": 6})
    run(scene, tmp_path / "burst")
    seen: set[int] = set()
    previous = None
    for k in range(7):
        _, data, _ = read_vtp(tmp_path / "burst" / "frames" / f"frame_{k:05d}.vtp")
        ids = data["id"].astype(np.int64)
        assert len(np.unique(ids)) == len(ids), k
        if previous is not None:
            reborn = set(ids.tolist()) & (seen - previous)  # gone before, back now
            assert not reborn, (k, sorted(reborn)[:5])
        seen |= set(ids.tolist())
        previous = set(ids.tolist())
    print(f"{len(seen)} ids over 7 frames; {len(previous)} particles in the last")
    assert len(seen) > len(previous)  # particles left the film (droplets) on the way


def test_usd_points_carry_ids_a_display_colour_and_the_soap_film_material(tmp_path):
    pytest.importorskip("pxr")
    from pxr import Sdf, Usd, UsdGeom, UsdShade

    from lamella.io.usd import MATERIAL_PATH, PARTICLES_PATH, SURFACE_PATH
    from lamella.render.interference import display_color, film_color

    scene = load_scene("bubble_burst", {"geometry.spacing": 1e-3, "output.frames": 3})
    run(scene, tmp_path / "run")
    stage = Usd.Stage.Open(str(tmp_path / "run" / "film.usdc"))
    points = UsdGeom.Points(stage.GetPrimAtPath(PARTICLES_PATH))
    colour = UsdGeom.PrimvarsAPI(points).GetPrimvar("displayColor")
    assert colour.GetTypeName() == Sdf.ValueTypeNames.Color3fArray
    for k in (0, 3):
        _, data, _ = read_vtp(tmp_path / "run" / "frames" / f"frame_{k:05d}.vtp")
        np.testing.assert_array_equal(np.asarray(points.GetIdsAttr().Get(k)),
                                      data["id"].astype(np.int64))
        np.testing.assert_allclose(np.asarray(colour.Get(k)),
                                   display_color(data["thickness"].astype(np.float64)),
                                   rtol=0, atol=1e-6)
    # linear: film_color's sRGB, decoded
    srgb = film_color(5e-7, 0.0)
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(display_color(5e-7), linear, atol=1e-9)
    for path in (PARTICLES_PATH, SURFACE_PATH):
        bound, _ = UsdShade.MaterialBindingAPI(stage.GetPrimAtPath(path)).ComputeBoundMaterial()
        assert bound.GetPath() == MATERIAL_PATH, path
    shader = UsdShade.Shader(stage.GetPrimAtPath(f"{MATERIAL_PATH}/surface"))
    assert shader.GetIdAttr().Get() == "UsdPreviewSurface"
    source = shader.GetInput("diffuseColor").GetConnectedSources()[0][0].source
    reader = UsdShade.Shader(source.GetPrim())
    assert reader.GetInput("varname").Get() == "displayColor"
