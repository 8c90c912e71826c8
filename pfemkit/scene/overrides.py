"""``--set KEY=VALUE`` overrides applied to a raw scene dict before validation."""

import copy

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from ..errors import SceneError


def parse_value(text):
    """Parse ``text`` as a TOML value; a bare word that is not TOML is a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data, assignments):
    """Return a copy of ``data`` with each ``"a.b.c=value"`` applied.

    Array-of-table entries are addressed by index or by their ``name``:
    ``boundary.1.traction``, ``boundary[1].traction`` (the form errors print)
    or ``boundary.load.traction``.
    """
    pairs = []
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SceneError("--set", f"expected KEY=VALUE, got {assignment!r}")
        pairs.append((key, parse_value(text.strip())))
    return _assigned(data, pairs)


def set_keys(data, changes):
    """Return a copy of ``data`` with ``changes`` ``{"a.b.c": value}`` applied (Python values, not TOML text)."""
    for key in changes:
        if not isinstance(key, str) or not key.strip():
            raise SceneError("", f"a change's key is a key path like 'material.nu', got {key!r}")
    return _assigned(data, [(key.strip(), copy.deepcopy(value)) for key, value in changes.items()])


def _assigned(data, pairs):
    data = copy.deepcopy(data)
    for key, value in pairs:
        parts = _key_parts(key)
        node = data
        for depth, part in enumerate(parts[:-1]):
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                node = _list_item(node, part, where)
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, (dict, list)):
                raise SceneError(where, f"is a value, cannot set {key!r} inside it")
        last = parts[-1]
        if isinstance(node, list):
            index = _list_index(node, last, key)
            node[index] = value
        else:
            node[last] = value
    return data


def _key_parts(key):
    """``"boundary[1].traction"`` and ``"boundary.1.traction"`` alike as ``["boundary", "1", "traction"]``."""
    parts = []
    for piece in key.split("."):
        while "[" in piece and piece.endswith("]"):
            head, _, index = piece.partition("[")
            parts.append(head)
            piece = index[:-1]
        parts.append(piece)
    if any(not p for p in parts):
        raise SceneError(key, "is not a key path like material.nu or boundary[0].traction")
    return parts


def _list_index(items, part, where):
    if part.isdigit():
        index = int(part)
        if index >= len(items):
            raise SceneError(where, f"index {index} out of range (there are {len(items)})")
        return index
    for i, item in enumerate(items):
        if isinstance(item, dict) and item.get("name") == part:
            return i
    raise SceneError(where, f"no entry named {part!r}")


def _list_item(items, part, where):
    return items[_list_index(items, part, where)]
