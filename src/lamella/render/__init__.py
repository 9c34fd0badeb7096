"""Rendering helpers: physically based thin-film interference colour (``interference``)."""

from lamella.render.interference import (
    DEFAULT_EXPOSURE,
    color_table,
    display_color,
    film_color,
    film_reflectance,
    film_reflectance_rgb,
    film_xyz,
    lookup_color,
    write_paraview_colormap,
)

__all__ = [
    "DEFAULT_EXPOSURE",
    "color_table",
    "display_color",
    "film_color",
    "film_reflectance",
    "film_reflectance_rgb",
    "film_xyz",
    "lookup_color",
    "write_paraview_colormap",
]
