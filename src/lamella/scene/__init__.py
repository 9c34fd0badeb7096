"""Scene files: the schema (``schema.py``), loading with clear errors (``load.py``), presets
(``presets/*.toml``) and building a simulation from a scene (``builders.py``)."""

from lamella.scene.load import SceneError, load_scene, preset_names, preset_path
from lamella.scene.schema import SCHEMA_VERSION, Scene

__all__ = ["SCHEMA_VERSION", "Scene", "SceneError", "load_scene", "preset_names", "preset_path"]
