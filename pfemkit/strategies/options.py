"""Validation of strategy options: one line naming the option, as a ``ValueError``."""

import math


def finite_number(name, value, *, gt=None, ge=None):
    """``value`` as a float, or ``ValueError`` naming ``name`` (booleans are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if gt is not None and not value > gt:
        raise ValueError(f"{name} must be > {gt:g}, got {value!r}")
    if ge is not None and not value >= ge:
        raise ValueError(f"{name} must be >= {ge:g}, got {value!r}")
    return float(value)


def positive_integer(name, value, *, allow_zero=False):
    """``value`` as an int >= 1 (or >= 0), or ``ValueError`` naming ``name``."""
    low = 0 if allow_zero else 1
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a {kind} integer, got {value!r}")
    return value
