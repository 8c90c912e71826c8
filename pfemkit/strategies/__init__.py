"""The PFEM loop's exchangeable steps: interfaces, registries, construction from a scene.

Each kind has an entry-point group; an entry point names a class that
subclasses the kind's interface. pfemkit's built-ins are declared in its
``pyproject.toml`` in these same groups:

=================  ===============================  =========================
scene key          entry-point group                built-in names
=================  ===============================  =========================
``boundary``       ``pfemkit.boundary_detectors``   ``alpha-1``, ``alpha-2``
``remesh``         ``pfemkit.remeshers``            ``delaunay``
``refine``         ``pfemkit.refiners``             ``none``
``contact``        ``pfemkit.contact_models``       ``node-to-surface``
=================  ===============================  =========================
"""

import inspect
import math
import numbers

from ..errors import SceneError
from ..plugins import PluginError, Registry
from .base import (
    BoundaryDetector,
    CloudScale,
    ContactModel,
    ContactStep,
    Refiner,
    Remesher,
    Shape,
    StepMesh,
)


def _subclass_of(interface):
    def validate(obj):
        if not (inspect.isclass(obj) and issubclass(obj, interface)):
            raise TypeError(f"{obj!r} is not a subclass of pfemkit.strategies.{interface.__name__}")
        if inspect.isabstract(obj):
            missing = ", ".join(sorted(obj.__abstractmethods__))
            raise TypeError(f"{obj.__name__} does not implement {missing}")

    return validate


REGISTRIES = {
    "boundary": Registry("boundary detector", "pfemkit.boundary_detectors", _subclass_of(BoundaryDetector)),
    "remesh": Registry("remesher", "pfemkit.remeshers", _subclass_of(Remesher)),
    "refine": Registry("refiner", "pfemkit.refiners", _subclass_of(Refiner)),
    "contact": Registry("contact model", "pfemkit.contact_models", _subclass_of(ContactModel)),
}


def _option_value(value, path):
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and not math.isfinite(value):
        raise SceneError(path, f"must be finite, got {value!r}")
    if isinstance(value, (dict, list)):
        raise SceneError(path, "strategy options are numbers, strings or booleans")
    return value


def build_strategy(key, spec, path):
    """Construct the strategy of ``key`` (``"boundary"``, ...) from a scene value.

    ``spec`` is a name, or a table with ``kind`` and the implementation's
    keyword options. Errors name ``path`` and the option.
    """
    registry = REGISTRIES[key]
    if isinstance(spec, str):
        name, options = spec, {}
        name_path = path
    elif isinstance(spec, dict):
        if "kind" not in spec:
            raise SceneError(f"{path}.kind", f"is required; registered {registry.kind}s: {', '.join(registry.names())}")
        name, options = spec["kind"], {k: v for k, v in spec.items() if k != "kind"}
        name_path = f"{path}.kind"
    else:
        raise SceneError(path, f"must be a {registry.kind} name or a table with kind, got {spec!r}")
    if not isinstance(name, str) or name not in registry:
        raise SceneError(name_path, f"unknown {registry.kind} {name!r}; registered: {', '.join(registry.names())}")
    cls = registry.load(name)
    options = {k: _option_value(v, f"{path}.{k}") for k, v in options.items()}
    accepted = _keyword_options(cls)
    for k in options:
        if accepted is not None and k not in accepted:
            allowed = ", ".join(sorted(accepted)) or "none"
            raise SceneError(f"{path}.{k}", f"unknown option of {registry.kind} {name!r}; allowed: {allowed}")
    try:
        return cls(**options)
    except (TypeError, ValueError) as exc:
        # constructors name the option first ("alpha must be ..."): point at its key
        option = next((k for k in options if str(exc).startswith(f"{k} ")), None)
        where = f"{path}.{option}" if option else path
        raise SceneError(where, f"{registry.kind} {name!r}: {exc}") from None


def _keyword_options(cls):
    try:
        params = inspect.signature(cls).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


__all__ = [
    "REGISTRIES",
    "BoundaryDetector",
    "CloudScale",
    "ContactModel",
    "ContactStep",
    "PluginError",
    "Refiner",
    "Remesher",
    "Shape",
    "StepMesh",
    "build_strategy",
]
