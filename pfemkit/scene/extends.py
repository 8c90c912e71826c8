"""``extends``: a scene file that starts from another one and changes some keys.

A scene file with a top-level ``extends = "other.toml"`` (a path relative
to the file) is the other scene with this file's keys laid over it:

* a table is merged key by key, recursively;
* a table with a ``kind`` (a strategy with its options) replaces the other
  scene's value whole, so options of one implementation never leak into
  another;
* anything else (numbers, strings, arrays, arrays of tables such as
  ``[[boundary]]``) replaces the other scene's value.

Chains are allowed, cycles are refused. A relative ``domain.mesh`` path of
the other scene keeps pointing at the same file. The result, without
``extends``, is the scene's source (what ``scene.json`` and the scene
hash see), so an extending file and the full file it spells out are the
same scene.
"""

import os

from ..errors import PfemkitError, SceneError

MAX_CHAIN = 16
"""How many scene files an ``extends`` chain may hold."""


def merge(base, changes):
    """``base`` with ``changes`` laid over it (new dicts; the inputs are not modified)."""
    out = dict(base)
    for key, value in changes.items():
        old = out.get(key)
        if isinstance(value, dict) and isinstance(old, dict) and "kind" not in value:
            out[key] = merge(old, value)
        else:
            out[key] = value
    return out


def resolve(data, path, read, _chain=()):
    """The scene dict ``data`` read from ``path``, with its ``extends`` chain resolved.

    ``read(path) -> dict`` parses one scene file.
    """
    parent = data.get("extends")
    if parent is None:
        return data
    data = {k: v for k, v in data.items() if k != "extends"}
    if not isinstance(parent, str) or not parent:
        raise SceneError("extends", f"must be the path of a scene file, got {parent!r}")
    here = os.path.dirname(os.fspath(path)) or "."
    full = parent if os.path.isabs(parent) else os.path.join(here, parent)
    chain = _chain + (os.path.realpath(path),)
    if len(chain) >= MAX_CHAIN:
        raise SceneError("extends", f"a chain of more than {MAX_CHAIN} scene files")
    if os.path.realpath(full) in chain:
        names = " -> ".join(os.path.basename(p) for p in (*chain, full))
        raise SceneError("extends", f"scene files extend each other in a cycle: {names}")
    try:
        parent_data = read(full)
    except SceneError:
        raise
    except PfemkitError as exc:  # not a readable regular file
        raise SceneError("extends", str(exc)) from None
    base = resolve(parent_data, full, read, chain)
    return merge(_rebased(base, os.path.dirname(full) or ".", here), data)


def _rebased(scene, origin, target):
    """``scene`` with a relative ``domain.mesh`` path made relative to ``target`` instead of ``origin``."""
    domain = scene.get("domain")
    mesh = domain.get("mesh") if isinstance(domain, dict) else None
    if not isinstance(mesh, str) or os.path.isabs(mesh):
        return scene
    moved = os.path.relpath(os.path.join(origin, mesh), target)
    return {**scene, "domain": {**domain, "mesh": moved}}
