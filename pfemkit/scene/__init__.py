"""Scene files: loading, validation and the validated scene objects."""

from .load import derive, load_scene, read_scene_file
from .model import Scene

__all__ = ["Scene", "derive", "load_scene", "read_scene_file"]
