"""A registry of exchangeable parts of one kind, filled lazily from an entry-point group.

A registry is a plain dict of names to *unloaded* entries: nothing is
imported until a scene names it, so a broken plugin cannot break
``import pfemkit`` or a scene that does not use it. When a scene does name
a broken plugin, :class:`PluginError` says which plugin, which distribution,
and what went wrong. :meth:`Registry.register` adds an implementation at run
time (tests, notebooks); it is validated on the spot, as loaded entry points
are. The registries themselves are in :mod:`pfemkit.plugins`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from importlib import metadata
from typing import Any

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
    entry_point: Any = None
    loaded: Any = None


class Registry:
    """The implementations of one kind, e.g. boundary detectors.

    ``validate(obj)`` raises ``TypeError`` when a loaded object cannot serve
    as a constructor of this kind (for strategies: it is not a subclass of
    the interface).
    """

    def __init__(self, kind: str, group: str, validate: Callable[[Any], None]):
        self.kind = kind
        self.group = group
        self._validate = validate
        self._entries: dict[str, Entry] | None = None
        self._runtime: dict[str, Entry] = {}

    def _discover(self) -> dict[str, Entry]:
        if self._entries is None:
            entries: dict[str, Entry] = {}
            for ep in metadata.entry_points(group=self.group):
                dist = ep.dist.name if getattr(ep, "dist", None) is not None else "unknown distribution"
                if ep.name in entries and entries[ep.name].distribution != dist:
                    first = entries[ep.name].distribution
                    log.warning("%s %r is provided by both %s and %s; using %s", self.kind, ep.name, first, dist, first)
                    continue
                entries.setdefault(ep.name, Entry(ep.name, dist, ep.value, ep))
            self._entries = entries
        return {**self._entries, **self._runtime}

    def register(self, name: str, obj: Any, *, distribution: str = "<runtime>") -> None:
        """Register ``obj`` under ``name`` now (validated immediately)."""
        try:
            self._validate(obj)
        except TypeError as exc:
            raise PluginError(f"cannot register {self.kind} {name!r}: {exc}") from None
        self._runtime[name] = Entry(name, distribution, "<runtime>", None, obj)

    def names(self) -> list[str]:
        """Registered names, sorted (nothing is imported)."""
        return sorted(self._discover())

    def entries(self) -> list[Entry]:
        """All entries, sorted by name (nothing is imported)."""
        found = self._discover()
        return [found[n] for n in sorted(found)]

    def entry(self, name: str) -> Entry:
        """The entry registered as ``name`` (``KeyError`` if there is none; nothing is imported)."""
        return self._discover()[name]

    def __contains__(self, name: object) -> bool:
        return name in self._discover()

    def load(self, name: str) -> Any:
        """The object registered as ``name``; :class:`PluginError` if it cannot be used."""
        entry = self.entry(name)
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
        loaded = replace(entry, loaded=obj)
        if name in self._runtime:
            self._runtime[name] = loaded
        else:
            assert self._entries is not None
            self._entries[name] = loaded
        return obj
