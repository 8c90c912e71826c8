"""Grid convergence: observed order, Richardson extrapolation and Roache's grid convergence index.

The procedure of Celik et al. (2008), "Procedure for estimation and
reporting of uncertainty due to discretization in CFD applications",
J. Fluids Eng. 130, 078001, after Roache (1994), J. Fluids Eng. 116, 405.
For three resolutions ``h1 < h2 < h3`` with values ``f1, f2, f3``, ratios
``r21 = h2 / h1``, ``r32 = h3 / h2`` and differences ``e21 = f2 - f1``,
``e32 = f3 - f2``, the observed order ``p`` solves

    p = | ln |e32 / e21| + q(p) | / ln r21,    q(p) = ln((r21^p - s) / (r32^p - s)),  s = sign(e32 / e21)

(``q = 0`` for a constant ratio), the extrapolated value is
``f_ext = (r21^p f1 - f2) / (r21^p - 1)`` and the fine-grid convergence
index ``GCI21 = Fs |(f1 - f2) / f1| / (r21^p - 1)`` with ``Fs = 1.25``.
With a fourth resolution the next triplet gives ``GCI32``, and
``GCI32 / (r21^p GCI21)`` near 1 says the three finest are in the
asymptotic range. A sign change of the differences (``s < 0``) is
oscillatory convergence, differences that grow as the spacing shrinks (the
bracket ``ln |e32 / e21| + q(p)`` negative, which the absolute value would
hide) are divergence, and equal values are already converged; none of
these gives an order, and the result says so instead of extrapolating. For
oscillatory convergence the result bounds the error by the oscillation
instead: half the range of the three finest values, ``U = (max - min) / 2``,
relative to the finest (Stern, Wilson, Coleman and Paterson (2001),
"Comprehensive approach to verification and validation of CFD simulations
- Part 1", J. Fluids Eng. 123, 793, as in the ITTC's recommended procedure
7.5-03-01-01). A monotone
sequence whose observed order lies outside ``PLAUSIBLE_ORDERS`` (0.5 to 4,
about the formal orders of P1 and P2 elements) is extrapolated but flagged
(:attr:`GridConvergence.plausible`): such an order says the runs are not
yet in the asymptotic range, and its extrapolation can be far off.

With four or more resolutions the result also carries the least-squares
uncertainty of :mod:`pfemkit.studies.uncertainty` (Eça and Hoekstra 2014),
which uses every resolution and counts their scatter, whatever the finest
triplet does.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

from .uncertainty import LeastSquaresUncertainty, least_squares_uncertainty

SAFETY_FACTOR = 1.25  # Roache's Fs for a three-grid study
PLAUSIBLE_ORDERS = (0.5, 4.0)  # an observed order outside this says the runs are not in the asymptotic range


class Behaviour(enum.Enum):
    """How a quantity behaves over the three finest resolutions."""

    MONOTONE = "monotone"
    OSCILLATORY = "oscillatory"
    DIVERGENT = "divergent"  # the differences grow as the spacing shrinks
    CONVERGED = "converged"  # the differences vanish: nothing to extrapolate
    TOO_FEW = "too few resolutions"


@dataclass(frozen=True)
class GridConvergence:
    """The result for one quantity (relative indices as fractions: 0.03 is 3 %)."""

    behaviour: Behaviour
    spacings: tuple  # finest first
    values: tuple
    order: float = math.nan
    extrapolated: float = math.nan
    gci_fine: float = math.nan  # GCI21, of the finest value
    gci_coarse: float = math.nan  # GCI32 from the next triplet (four or more resolutions)
    asymptotic_ratio: float = math.nan  # GCI32 / (r21^p GCI21): near 1 in the asymptotic range
    oscillation: float = math.nan  # oscillatory only: (max - min) / 2 of the three finest, over |finest|
    least_squares: LeastSquaresUncertainty | None = None  # four or more resolutions

    @property
    def plausible(self) -> bool:
        """Whether the observed order lies in :data:`PLAUSIBLE_ORDERS`: outside it, extrapolation is not to be trusted."""
        low, high = PLAUSIBLE_ORDERS
        return self.behaviour is Behaviour.MONOTONE and low <= self.order <= high

    def describe(self) -> str:
        """One line for the terminal: the order, the extrapolation and the index, or why there are none; then the least-squares uncertainty."""
        line = self._describe_triplet()
        return line if self.least_squares is None else f"{line}; {self.least_squares.describe()}"

    def _describe_triplet(self) -> str:
        if self.behaviour is Behaviour.OSCILLATORY:
            return f"oscillatory: within +-{100 * self.oscillation:.2f} % over the three finest (half their range)"
        if self.behaviour is not Behaviour.MONOTONE:
            return self.behaviour.value
        line = f"order {self.order:.2f}, extrapolated {self.extrapolated:.2f}, GCI {100 * self.gci_fine:.2f} %"
        low, high = PLAUSIBLE_ORDERS
        return line if self.plausible else line + f" (order outside {low:g}-{high:g}: not in the asymptotic range)"

    def as_dict(self) -> dict:
        """Plain data (``None`` for what is undefined) for JSON."""
        clean = lambda v: None if isinstance(v, float) and not math.isfinite(v) else v  # noqa: E731
        return {
            "behaviour": self.behaviour.value,
            "spacings": list(self.spacings),
            "values": list(self.values),
            "order": clean(self.order),
            "extrapolated": clean(self.extrapolated),
            "gci_fine_percent": clean(100.0 * self.gci_fine),
            "gci_coarse_percent": clean(100.0 * self.gci_coarse),
            "asymptotic_ratio": clean(self.asymptotic_ratio),
            "oscillation_percent": clean(100.0 * self.oscillation),
            "order_plausible": self.plausible,
            "least_squares": None if self.least_squares is None else self.least_squares.as_dict(),
        }


def observed_order(f1, f2, f3, r21, r32, *, iterations=100, tolerance=1e-12):
    """``(p, s)`` for the triplet (finest first); ``p`` is nan when the differences vanish.

    ``p`` is negative when the differences grow as the spacing shrinks (divergence).
    """
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 or e32 == 0.0:
        return math.nan, 0.0
    s = math.copysign(1.0, e32 / e21)
    p = abs(math.log(abs(e32 / e21))) / math.log(r21)
    bracket = math.log(abs(e32 / e21))
    for _ in range(iterations):  # fixed point; q = 0 and one pass for a constant ratio
        q = math.log((r21**p - s) / (r32**p - s)) if abs(r21 - r32) > 1e-12 * r21 else 0.0
        bracket = math.log(abs(e32 / e21)) + q
        new = abs(bracket) / math.log(r21)
        if abs(new - p) <= tolerance * max(1.0, p):
            p = new
            break
        p = new
    return math.copysign(p, bracket), s


def _triplet(h, f):
    """``(p, s, f_ext, gci21)`` of three resolutions (finest first)."""
    r21, r32 = h[1] / h[0], h[2] / h[1]
    p, s = observed_order(f[0], f[1], f[2], r21, r32)
    if not math.isfinite(p) or s < 0 or p <= 0.0:
        return p, s, math.nan, math.nan
    grow = r21**p
    extrapolated = (grow * f[0] - f[1]) / (grow - 1.0)
    gci = SAFETY_FACTOR * abs((f[0] - f[1]) / f[0]) / (grow - 1.0)
    return p, s, extrapolated, gci


def grid_convergence(spacings, values) -> GridConvergence:
    """Observed order, extrapolated value and GCI of ``values`` at ``spacings`` (any order, at least three).

    With four or more, :attr:`GridConvergence.least_squares` holds the least-squares uncertainty too.
    """
    pairs = sorted(zip(spacings, values))
    h = tuple(float(a) for a, _ in pairs)
    f = tuple(float(b) for _, b in pairs)
    if len(set(h)) != len(h):
        raise ValueError(f"spacings must differ, got {sorted(spacings)}")
    result = _finest_triplet(h, f)
    return replace(result, least_squares=least_squares_uncertainty(h, f)) if len(h) >= 4 else result


def _finest_triplet(h, f) -> GridConvergence:
    if len(h) < 3:
        return GridConvergence(Behaviour.TOO_FEW, h, f)
    p, s, extrapolated, gci = _triplet(h[:3], f[:3])
    if not math.isfinite(p) or p == 0.0:
        return GridConvergence(Behaviour.CONVERGED, h, f)
    if s < 0:
        bound = 0.5 * (max(f[:3]) - min(f[:3])) / abs(f[0]) if f[0] != 0.0 else math.inf
        return GridConvergence(Behaviour.OSCILLATORY, h, f, order=abs(p), oscillation=bound)
    if p < 0:
        return GridConvergence(Behaviour.DIVERGENT, h, f, order=p)
    coarse, ratio = math.nan, math.nan
    if len(h) >= 4:
        _, s2, _, gci32 = _triplet(h[1:4], f[1:4])
        if s2 > 0 and math.isfinite(gci32):
            coarse = gci32
            ratio = gci32 / ((h[1] / h[0]) ** p * gci)
    return GridConvergence(Behaviour.MONOTONE, h, f, p, extrapolated, gci, coarse, ratio)
