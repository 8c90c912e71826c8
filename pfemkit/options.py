"""Validation of the keyword options a registered part receives from a scene.

Every registered part (strategy, contact model, material, formulation) is
built as ``constructor(**options)`` from its scene table and validates its
options there. These helpers raise ``ValueError`` with a message that starts
with the option's name; pfemkit turns it into a one-line scene error at the
option's key path (``strategies.refine.mu``). Plugins use them too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def finite_number(
    name: str,
    value: object,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> float:
    """``value`` as a float within the bounds, or ``ValueError`` naming ``name`` (booleans are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    broken = violated_bound(value, gt=gt, ge=ge, lt=lt, le=le)
    if broken:
        raise ValueError(f"{name} must be {broken}, got {value!r}")
    return float(value)


def violated_bound(
    value: float, *, gt: float | None = None, ge: float | None = None, lt: float | None = None, le: float | None = None
) -> str:
    """The first bound ``value`` breaks, as ``"> 0"`` (empty when it keeps them all)."""
    for bound, ok, word in (
        (gt, lambda b: value > b, ">"),
        (ge, lambda b: value >= b, ">="),
        (lt, lambda b: value < b, "<"),
        (le, lambda b: value <= b, "<="),
    ):
        if bound is not None and not ok(bound):
            return f"{word} {bound:g}"
    return ""


def positive_integer(name: str, value: object, *, allow_zero: bool = False) -> int:
    """``value`` as an int >= 1 (or >= 0), or ``ValueError`` naming ``name``."""
    low = 0 if allow_zero else 1
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a {kind} integer, got {value!r}")
    return value


def one_of(name: str, value: object, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``, or ``ValueError`` naming ``name`` and the choices."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return value


def boolean(name: str, value: object) -> bool:
    """``value`` if it is ``True`` or ``False``, or ``ValueError`` naming ``name``."""
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def suggestion(unknown: str, valid) -> str:
    """``"; did you mean 'x'? valid keys here: ..."`` for an unknown key among ``valid``."""
    import difflib

    valid = sorted(valid)
    close = difflib.get_close_matches(unknown, valid, n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return hint + (f" valid keys here: {', '.join(valid)}" if valid else " (this table takes no keys)")
