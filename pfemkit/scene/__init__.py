"""Scene files: loading, validation and the validated scene objects."""

from .load import load_scene, read_scene_file
from .model import Scene

__all__ = ["Scene", "load_scene", "read_scene_file"]
