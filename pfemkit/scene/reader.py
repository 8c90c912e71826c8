"""Typed, path-aware access to a scene's nested tables.

A :class:`TableReader` wraps one table of the scene. Each accessor checks the
type and range of a key and raises :class:`pfemkit.errors.SceneError` naming
the key's full path (``boundary[1].select.x``). :meth:`TableReader.done`
rejects every key that no accessor asked for, so typos never pass silently.
"""

import math
import numbers

from ..errors import SceneError
from ..options import suggestion, violated_bound

MISSING = object()


def _kind(value):
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, numbers.Number):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "an array"
    return type(value).__name__


class TableReader:
    """Reader over the table ``data`` found at key path ``path``."""

    def __init__(self, data, path=""):
        if not isinstance(data, dict):
            raise SceneError(path, f"must be a table, got {_kind(data)}")
        self.data = data
        self.path = path
        self._used = set()
        self._asked = set()  # every key an accessor looked for, present or not: the table's valid keys

    # -- helpers -------------------------------------------------------------
    def key_path(self, key):
        """Full dotted path of ``key`` in this table."""
        return f"{self.path}.{key}" if self.path else str(key)

    def fail(self, message):
        """Raise a :class:`SceneError` about this table."""
        raise SceneError(self.path or "<scene>", message)

    def fail_key(self, key, message):
        """Raise a :class:`SceneError` about ``key`` of this table."""
        raise SceneError(self.key_path(key), message)

    def has(self, key):
        """Whether ``key`` is present (marks it as known)."""
        self._asked.add(key)
        if key in self.data:
            self._used.add(key)
            return True
        return False

    def _get(self, key, default):
        self._asked.add(key)
        if key in self.data:
            self._used.add(key)
            return self.data[key]
        if default is MISSING:
            self.fail_key(key, "is required")
        return default

    # -- scalars -------------------------------------------------------------
    def number(self, key, *, default=MISSING, gt=None, ge=None, lt=None, le=None):
        """A finite real number within the given bounds."""
        value = self._get(key, default)
        if value is default and default is not MISSING:
            return value
        return check_number(value, self.key_path(key), gt=gt, ge=ge, lt=lt, le=le)

    def integer(self, key, *, default=MISSING, ge=None, le=None):
        """An integer within the given bounds."""
        value = self._get(key, default)
        if value is default and default is not MISSING:
            return value
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            self.fail_key(key, f"must be an integer, got {_kind(value)} {value!r}")
        if ge is not None and value < ge:
            self.fail_key(key, f"must be >= {ge}, got {value}")
        if le is not None and value > le:
            self.fail_key(key, f"must be <= {le}, got {value}")
        return int(value)

    def string(self, key, *, default=MISSING, choices=None):
        """A string, optionally one of ``choices``."""
        value = self._get(key, default)
        if value is default and default is not MISSING:
            return value
        if not isinstance(value, str):
            self.fail_key(key, f"must be a string, got {_kind(value)} {value!r}")
        if choices is not None and value not in choices:
            allowed = ", ".join(repr(c) for c in choices)
            self.fail_key(key, f"unknown value {value!r}; allowed: {allowed}")
        return value

    def boolean(self, key, *, default=MISSING):
        """A boolean."""
        value = self._get(key, default)
        if not isinstance(value, bool):
            self.fail_key(key, f"must be true or false, got {_kind(value)} {value!r}")
        return value

    def raw(self, key, *, default=MISSING):
        """The value unchecked (the caller validates it)."""
        return self._get(key, default)

    # -- structures ----------------------------------------------------------
    def table(self, key, *, default=MISSING):
        """A sub-table as a reader (an empty one when absent and ``default={}``)."""
        value = self._get(key, default)
        return TableReader(value, self.key_path(key))

    def tables(self, key):
        """An array of tables as a list of readers (empty when absent)."""
        value = self._get(key, [])
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list):
            self.fail_key(key, f"must be an array of tables, got {_kind(value)}")
        return [TableReader(item, f"{self.key_path(key)}[{i}]") for i, item in enumerate(value)]

    def vector(self, key, length, *, default=MISSING):
        """A list of ``length`` finite numbers."""
        value = self._get(key, default)
        if value is default and default is not MISSING:
            return value
        return check_vector(value, self.key_path(key), length)

    def points(self, key, *, min_count=1):
        """A list of 2D points ``[[x, y], ...]``."""
        value = self._get(key, MISSING)
        path = self.key_path(key)
        if not isinstance(value, list) or len(value) < min_count:
            raise SceneError(path, f"must be a list of at least {min_count} [x, y] points")
        return [check_vector(p, f"{path}[{i}]", 2) for i, p in enumerate(value)]

    def done(self):
        """Reject keys nobody read."""
        unknown = [k for k in self.data if k not in self._used]
        if unknown:
            self.fail_key(unknown[0], "unknown key" + suggestion(str(unknown[0]), self._asked))


def check_number(value, path, *, gt=None, ge=None, lt=None, le=None):
    """Validate a finite real number against bounds."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SceneError(path, f"must be a number, got {_kind(value)} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(path, f"must be a finite number, got {value!r}")
    broken = violated_bound(value, gt=gt, ge=ge, lt=lt, le=le)
    if broken:
        raise SceneError(path, f"must be {broken}, got {value:g}")
    return value


def check_vector(value, path, length):
    """Validate a list of ``length`` finite numbers."""
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise SceneError(path, f"must be an array of {length} numbers, got {value!r}")
    return [check_number(v, f"{path}[{i}]") for i, v in enumerate(value)]
