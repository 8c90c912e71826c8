"""pfemkit: the Particle Finite Element Method for 2D orthogonal metal cutting.

The public API mirrors the command line::

    scene = pfemkit.load_scene("examples/cook_membrane.toml")
    result = pfemkit.simulate(scene, out="results")
    result.history["probe_tip_uy"]
"""

__version__ = "0.1.0"

from .errors import PfemkitError, SceneError  # noqa: E402
from .loop import SimulationResult, simulate  # noqa: E402
from .scene import load_scene  # noqa: E402

__all__ = ["PfemkitError", "SceneError", "SimulationResult", "__version__", "load_scene", "simulate"]
