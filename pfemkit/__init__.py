"""pfemkit: the Particle Finite Element Method for 2D orthogonal metal cutting.

The public API mirrors the command line::

    scene = pfemkit.load_scene("examples/cook_membrane.toml")
    result = pfemkit.simulate(scene, out="results")
    result.history["probe_tip_uy"]

    alpha2 = pfemkit.derive(pfem, {"name": "alpha2", "strategies.boundary": {"kind": "alpha-2"}})
    table = pfemkit.compare([pfem, alpha2], "out/compare")      # pfemkit compare
    errors = pfemkit.study(pfem, "domain.spacing", [0.15, 0.1])  # pfemkit study
    pfemkit.quick_look("results")                               # pfemkit plot
"""

__version__ = "0.1.0"

from .errors import PfemkitError, SceneError  # noqa: E402
from .loop import SimulationResult, simulate  # noqa: E402
from .scene import derive, load_scene  # noqa: E402


def compare(scenes, out, **options):
    """Run and compare scenes (``pfemkit compare``): see :func:`pfemkit.studies.compare.compare`."""
    from .studies.compare import compare as run

    return run(scenes, out, **options)


def study(scene, key, values, variants=("pfem", "apfem"), out="study", **options):
    """A work-precision study (``pfemkit study``): see :func:`pfemkit.studies.work_precision.study`."""
    from .studies.work_precision import study as run

    return run(scene, key, values, variants, out, **options)


def quick_look(directory, **options):
    """The quick-look figures of a run (``pfemkit plot``): see :func:`pfemkit.plots.quicklook.quick_look`."""
    from .plots.quicklook import quick_look as draw

    return draw(directory, **options)


__all__ = [
    "PfemkitError",
    "SceneError",
    "SimulationResult",
    "__version__",
    "compare",
    "derive",
    "load_scene",
    "quick_look",
    "simulate",
    "study",
]
