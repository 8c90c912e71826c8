"""The six kinds of exchangeable parts, their entry-point groups, and the one place parts are built.

=================  ===============================  ================================================
scene key          entry-point group                built-in names
=================  ===============================  ================================================
``boundary``       ``pfemkit.boundary_detectors``   ``alpha-1``, ``alpha-2``
``remesh``         ``pfemkit.remeshers``            ``delaunay``
``refine``         ``pfemkit.refiners``             ``none``, ``gauss-point``, ``size-field``
``contact``        ``pfemkit.contact_models``       ``node-to-surface``
``material``       ``pfemkit.materials``            ``neo-hookean``, ``j2``
``formulation``    ``pfemkit.formulations``         ``displacement``, ``mixed-up``, ``nodal-pressure``
=================  ===============================  ================================================

Every part is built the same way: the registered object is a *constructor*
called with the scene table's options as keyword arguments,
``constructor(**options)``, which validates them (raising ``ValueError``
whose message starts with the option's name, see :mod:`pfemkit.options`).
pfemkit's built-ins are declared in its ``pyproject.toml`` in exactly the
groups a third-party package uses. A scene names a part by a
:class:`PartSpec` (plain data); :func:`build` turns a spec into the live
object, and is the only place that does.
"""

from __future__ import annotations

import inspect
import math
import numbers
import re
from dataclasses import dataclass, field
from typing import Any

from .errors import SceneError
from .options import suggestion
from .registry import Entry, PluginError, Registry
from .strategies.base import BoundaryDetector, ContactModel, Refiner, Remesher

__all__ = ["REGISTRIES", "Entry", "PartSpec", "PluginError", "Registry", "all_registries", "build", "register", "spec"]


def _subclass_of(interface: type):
    def validate(obj: Any) -> None:
        if not (inspect.isclass(obj) and issubclass(obj, interface)):
            raise TypeError(f"{obj!r} is not a subclass of pfemkit.strategies.{interface.__name__}")
        if inspect.isabstract(obj):
            missing = ", ".join(sorted(obj.__abstractmethods__))
            raise TypeError(f"{obj.__name__} does not implement {missing}")

    return validate


def _callable(obj: Any) -> None:
    if not callable(obj):
        raise TypeError(f"{obj!r} is not callable")


REGISTRIES: dict[str, Registry] = {
    "boundary": Registry("boundary detector", "pfemkit.boundary_detectors", _subclass_of(BoundaryDetector)),
    "remesh": Registry("remesher", "pfemkit.remeshers", _subclass_of(Remesher)),
    "refine": Registry("refiner", "pfemkit.refiners", _subclass_of(Refiner)),
    "contact": Registry("contact model", "pfemkit.contact_models", _subclass_of(ContactModel)),
    "material": Registry("material", "pfemkit.materials", _callable),
    "formulation": Registry("formulation", "pfemkit.formulations", _callable),
}

# what a built material or formulation must offer the solver
_REQUIRED = {
    "material": ("bulk_modulus", "shear_modulus", "update", "name"),
    "formulation": ("system", "has_pressure", "name"),
}


def all_registries() -> list[Registry]:
    """Every registry, in display order."""
    return list(REGISTRIES.values())


def register(kind: str, name: str, constructor: Any) -> None:
    """Register ``constructor`` as the ``kind`` part ``name`` at run time (validated now)."""
    if kind not in REGISTRIES:
        raise PluginError(f"unknown kind of part {kind!r}; kinds: {', '.join(REGISTRIES)}")
    REGISTRIES[kind].register(name, constructor)


@dataclass(frozen=True)
class PartSpec:
    """A registered part as a scene names it: plain data, built by :func:`build`.

    ``kind`` is the registry key (``"boundary"``, ..., ``"material"``), ``name``
    the registered name, ``options`` the keyword options, ``path`` the scene
    key the part was given at (for error messages), ``distribution`` the
    package that provides it.
    """

    kind: str
    name: str
    options: dict = field(default_factory=dict)
    path: str = ""
    distribution: str = ""

    @property
    def label(self) -> str:
        """``"name (distribution)"``, as the run's records show it."""
        return f"{self.name} ({self.distribution})"

    def option(self, key: str, default: Any = None) -> Any:
        """The option ``key`` as the scene gave it, or ``default``."""
        return self.options.get(key, default)


def _option_value(value: Any, path: str) -> Any:
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and not math.isfinite(value):
        raise SceneError(path, f"must be finite, got {value!r}")
    if isinstance(value, (dict, list)):
        raise SceneError(path, "options are numbers, strings or booleans")
    return value


def _keyword_options(constructor: Any) -> set[str] | None:
    try:
        params = inspect.signature(constructor).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


def spec(kind: str, value: Any, path: str, *, name_key: str = "kind") -> PartSpec:
    """The :class:`PartSpec` of a scene value: a registered name, or a table with ``name_key`` and options.

    The name must be registered and every option accepted by its
    constructor; errors name the key path. The constructor is loaded (to
    read its signature) but nothing is built.
    """
    registry = REGISTRIES[kind]
    if isinstance(value, str):
        name, options, name_path = value, {}, path
    elif isinstance(value, dict):
        if name_key not in value:
            raise SceneError(
                f"{path}.{name_key}", f"is required; registered {registry.kind}s: {', '.join(registry.names())}"
            )
        name, options = value[name_key], {k: v for k, v in value.items() if k != name_key}
        name_path = f"{path}.{name_key}"
    else:
        raise SceneError(path, f"must be a {registry.kind} name or a table with {name_key}, got {value!r}")
    if not isinstance(name, str) or name not in registry:
        raise SceneError(name_path, f"unknown {registry.kind} {name!r}; registered: {', '.join(registry.names())}")
    constructor = registry.load(name)
    options = {k: _option_value(v, f"{path}.{k}") for k, v in options.items()}
    accepted = _keyword_options(constructor)
    for k in options:
        if accepted is not None and k not in accepted:
            raise SceneError(f"{path}.{k}", f"unknown option of {registry.kind} {name!r}" + suggestion(k, accepted))
    return PartSpec(kind, name, options, path, registry.entry(name).distribution)


_MISSING = re.compile(r"missing \d+ required keyword-only arguments?: '([^']+)'")


def build(part: PartSpec) -> Any:
    """The live part of ``part``: ``constructor(**options)``; a :class:`SceneError` at its key path if refused."""
    registry = REGISTRIES[part.kind]
    constructor = registry.load(part.name)
    accepted = _keyword_options(constructor) or set(part.options)
    try:
        built = constructor(**part.options)
    except (TypeError, ValueError) as exc:
        missing = _MISSING.search(str(exc)) if isinstance(exc, TypeError) else None
        if missing:
            raise SceneError(f"{part.path}.{missing.group(1)}", "is required") from None
        raise SceneError(_option_path(part, accepted, exc), f"{registry.kind} {part.name!r}: {exc}") from None
    except Exception as exc:  # a plugin's own failure: name it, never a traceback of the host
        raise PluginError(
            f"{registry.kind} {part.name!r} from distribution {part.distribution!r} failed to build: "
            f"{type(exc).__name__}: {exc}"
        ) from None
    lacking = [a for a in _REQUIRED.get(part.kind, ()) if not hasattr(built, a)]
    if lacking:
        raise PluginError(
            f"{registry.kind} {part.name!r} from distribution {part.distribution!r} built an object "
            f"without {', '.join(lacking)}"
        )
    return built


def check_tool(part: PartSpec, built: Any, tool: Any) -> None:
    """Let a built part that has ``check_tool(tool)`` refuse the scene's ``tool`` (``None`` without one).

    A ``ValueError`` it raises is a :class:`SceneError` at the option it names, as in :func:`build`;
    any other failure is the plugin's own (:class:`PluginError`).
    """
    check = getattr(built, "check_tool", None)
    if not callable(check):
        return
    kind = REGISTRIES[part.kind].kind
    try:
        check(tool)
    except ValueError as exc:
        raise SceneError(_option_path(part, set(part.options), exc), f"{kind} {part.name!r}: {exc}") from None
    except Exception as exc:
        raise PluginError(
            f"{kind} {part.name!r} from distribution {part.distribution!r} failed its tool check: "
            f"{type(exc).__name__}: {exc}"
        ) from None


def _option_path(part: PartSpec, options, exc: Exception) -> str:
    """The key path of the option a message names first ("alpha must be ..."), or the part's own."""
    option = next((k for k in sorted(options, key=len, reverse=True) if str(exc).startswith(f"{k} ")), None)
    return f"{part.path}.{option}" if option else part.path
