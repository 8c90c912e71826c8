"""Registries of exchangeable parts, filled from entry points.

One entry-point group per kind (``pfemkit.boundary_detectors``,
``pfemkit.remeshers``, ``pfemkit.refiners``, ``pfemkit.contact_models``,
``pfemkit.materials``, ``pfemkit.formulations``). pfemkit's own
implementations are declared in its ``pyproject.toml`` in exactly the
groups a third-party package uses. A registry is a plain dict of names to
*unloaded* entries: nothing is imported until a scene names it, so a broken
plugin cannot break ``import pfemkit`` or a scene that does not use it.
When a scene does name a broken plugin, :class:`PluginError` says which
plugin, which distribution, and what went wrong.

:meth:`Registry.register` adds an implementation at run time (tests,
notebooks); it is validated on the spot, as loaded entry points are.
"""

import logging
from dataclasses import dataclass
from importlib import metadata

from .errors import PfemkitError

log = logging.getLogger(__name__)


class PluginError(PfemkitError):
    """A registered implementation could not be loaded or is not valid."""

    exit_code = 2


@dataclass(frozen=True)
class Entry:
    """One registered implementation, loaded on first use."""

    name: str
    distribution: str
    target: str  # "module:attribute", or "<runtime>"
    entry_point: object = None
    loaded: object = None


class Registry:
    """The implementations of one kind, e.g. boundary detectors.

    ``validate(obj)`` raises ``TypeError`` when a loaded object cannot serve
    (for strategies: it is not a subclass of the interface).
    """

    def __init__(self, kind, group, validate):
        self.kind = kind
        self.group = group
        self._validate = validate
        self._entries = None
        self._runtime = {}

    def _discover(self):
        if self._entries is None:
            entries = {}
            for ep in metadata.entry_points(group=self.group):
                dist = ep.dist.name if getattr(ep, "dist", None) is not None else "unknown distribution"
                if ep.name in entries and entries[ep.name].distribution != dist:
                    log.warning(
                        "%s %r is provided by both %s and %s; using %s",
                        self.kind,
                        ep.name,
                        entries[ep.name].distribution,
                        dist,
                        entries[ep.name].distribution,
                    )
                    continue
                entries.setdefault(ep.name, Entry(ep.name, dist, ep.value, ep))
            self._entries = entries
        return {**self._entries, **self._runtime}

    def register(self, name, obj, *, distribution="<runtime>"):
        """Register ``obj`` under ``name`` now (validated immediately)."""
        try:
            self._validate(obj)
        except TypeError as exc:
            raise PluginError(f"cannot register {self.kind} {name!r}: {exc}") from None
        self._runtime[name] = Entry(name, distribution, "<runtime>", None, obj)

    def unregister(self, name):
        """Remove a run-time registration (entry points stay)."""
        self._runtime.pop(name, None)

    def names(self):
        """Registered names, sorted (nothing is imported)."""
        return sorted(self._discover())

    def entries(self):
        """All entries, sorted by name (nothing is imported)."""
        found = self._discover()
        return [found[n] for n in sorted(found)]

    def __contains__(self, name):
        return name in self._discover()

    def load(self, name):
        """The object registered as ``name``; :class:`PluginError` if it cannot be used."""
        found = self._discover()
        if name not in found:
            raise KeyError(name)
        entry = found[name]
        if entry.loaded is not None:
            return entry.loaded
        where = f"{self.kind} {name!r} from distribution {entry.distribution!r} ({entry.target})"
        try:
            obj = entry.entry_point.load()
        except Exception as exc:  # any import-time failure of third-party code
            raise PluginError(f"cannot load {where}: {type(exc).__name__}: {exc}") from None
        try:
            self._validate(obj)
        except TypeError as exc:
            raise PluginError(f"invalid {where}: {exc}") from None
        loaded = Entry(entry.name, entry.distribution, entry.target, entry.entry_point, obj)
        if name in self._runtime:
            self._runtime[name] = loaded
        else:
            self._entries[name] = loaded
        return obj


def _callable(obj):
    if not callable(obj):
        raise TypeError(f"{obj!r} is not callable")


MATERIALS = Registry("material", "pfemkit.materials", _callable)
FORMULATIONS = Registry("formulation", "pfemkit.formulations", _callable)


def all_registries():
    """Every registry, strategies included, in display order."""
    from . import strategies

    return [*strategies.REGISTRIES.values(), MATERIALS, FORMULATIONS]
