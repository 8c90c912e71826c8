"""The numerical uncertainty of a quantity from four or more resolutions, by least-squares fits.

After Eça and Hoekstra (2014), "A procedure for the estimation of the
numerical uncertainty of CFD calculations based on grid refinement
studies", J. Comput. Phys. 262, 104-130. Where Roache's three-grid index
(:mod:`pfemkit.studies.convergence`) needs a monotone triplet in the
asymptotic range, this uses every resolution and lets their scatter into
the uncertainty:

* the error ``phi_i - phi_0`` is fitted in the least-squares sense by four
  expansions in the spacing ``h``: ``alpha h^p`` (the observed order ``p``
  fitted too), ``alpha h``, ``alpha h^2`` and ``alpha_1 h + alpha_2 h^2``;
  each fit is made with equal weights and with weights ``1/h`` (normalised),
  and the one with the smaller standard deviation is kept;
* the error estimate ``eps`` is the fitted error at the finest spacing:
  the ``h^p`` fit's when ``0.5 <= p <= 2``; otherwise that of the fixed-order
  fit with the smallest standard deviation (an order outside the range is
  not trusted: P1 elements converge at first or second order);
* the data range ``D = (max phi - min phi) / (n - 1)`` says how scattered
  the values are; the safety factor ``Fs`` is 1.25 when ``0.5 <= p < 2.1``
  and the fit's standard deviation ``sigma < D``, and 3 otherwise;
* the uncertainty of the finest value is ``U = Fs eps + sigma + |phi_1 -
  fit(h_1)|`` when ``sigma < D``, and ``U = 3 (sigma / D) (eps + sigma +
  |phi_1 - fit(h_1)|)`` otherwise.

Choices the paper leaves to its user, made here: the standard deviation is
``sqrt(n / (n - k) * sum w r^2 / sum w)`` with ``k`` the fit's number of
parameters (the unbiased weighted residual; for the ``h^p`` fit ``k = 3``,
so four resolutions leave one degree of freedom); ``p`` is searched in
``ORDER_RANGE``; the safety factor takes the observed order of the ``h^p``
fit even where a fixed-order fit gives the error, so a fallback always has
``Fs = 3``. For exact power-law data the procedure reduces to Roache's GCI
with ``Fs = 1.25``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TRUSTED_ORDERS = (0.5, 2.0)  # the h^p fit gives the error estimate inside this range
GOOD_ORDERS = (0.5, 2.1)  # and Fs = 1.25 needs the order inside this one (with sigma < D)
ORDER_RANGE = (0.01, 10.0)  # where the observed order is searched
EXPANSIONS = ("h^p", "h", "h^2", "h+h^2")


@dataclass(frozen=True)
class LeastSquaresUncertainty:
    """The uncertainty of the finest value (absolute, in the quantity's unit; :attr:`relative` as a fraction)."""

    spacings: tuple  # finest first
    values: tuple
    order: float  # observed order of the h^p fit
    expansion: str  # the fit that gives the error estimate, one of EXPANSIONS
    extrapolated: float  # phi_0 of that fit
    error: float  # eps: that fit's error at the finest spacing
    standard_deviation: float  # sigma of that fit
    data_range: float  # D
    safety_factor: float  # Fs
    uncertainty: float  # U of the finest value

    @property
    def relative(self) -> float:
        """``U / |phi_1|`` (inf for a zero finest value)."""
        return self.uncertainty / abs(self.values[0]) if self.values[0] != 0.0 else math.inf

    def describe(self) -> str:
        """One line: the uncertainty, the fit it rests on and the order."""
        return (
            f"least squares over {len(self.spacings)}: U {100 * self.relative:.2f} % "
            f"({self.expansion} fit, extrapolated {self.extrapolated:.4g}, observed order {self.order:.2f}, Fs {self.safety_factor:g})"
        )

    def as_dict(self) -> dict:
        """Plain data for JSON (``None`` for what is undefined)."""
        clean = lambda v: None if isinstance(v, float) and not math.isfinite(v) else v  # noqa: E731
        return {
            "expansion": self.expansion,
            "order": clean(self.order),
            "extrapolated": clean(self.extrapolated),
            "error": clean(self.error),
            "standard_deviation": clean(self.standard_deviation),
            "data_range": clean(self.data_range),
            "safety_factor": self.safety_factor,
            "uncertainty": clean(self.uncertainty),
            "uncertainty_percent": clean(100.0 * self.relative),
        }


@dataclass(frozen=True)
class _Fit:
    phi0: float
    fitted: np.ndarray  # the fit at every spacing
    sigma: float
    order: float = math.nan


def _linear_fit(h, phi, w, columns, order=math.nan):
    """Weighted least squares of phi = phi0 + sum_j c_j columns_j; its standard deviation with k parameters."""
    design = np.column_stack([np.ones_like(h), *columns])
    root = np.sqrt(w)
    coefficients, *_ = np.linalg.lstsq(design * root[:, None], phi * root, rcond=None)
    fitted = design @ coefficients
    n, k = len(h), design.shape[1]
    sigma = math.sqrt(n / (n - k) * float(np.sum(w * (phi - fitted) ** 2)) / float(np.sum(w))) if n > k else 0.0
    return _Fit(float(coefficients[0]), fitted, sigma, order)


def _power_fit(scale, phi, w):
    """The h^p fit on the normalised spacing ``scale``: for each p the fit is linear, so p minimises the residual."""
    from scipy.optimize import minimize_scalar

    residual = lambda p: float(np.sum(w * (phi - _linear_fit(scale, phi, w, [scale**p]).fitted) ** 2))  # noqa: E731
    grid = np.linspace(*ORDER_RANGE, 200)
    best = int(np.argmin([residual(p) for p in grid]))
    low, high = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    p = float(minimize_scalar(residual, bounds=(low, high), method="bounded", options={"xatol": 1e-10}).x)
    return _linear_fit(scale, phi, w, [scale**p], order=p)


def least_squares_uncertainty(spacings, values) -> LeastSquaresUncertainty:
    """The uncertainty of the finest of ``values`` (at ``spacings``, any order, at least four distinct)."""
    pairs = sorted(zip(spacings, values))
    h = np.array([float(a) for a, _ in pairs])
    phi = np.array([float(b) for _, b in pairs])
    if len(set(h.tolist())) != len(h) or len(h) < 4 or np.any(h <= 0.0):
        raise ValueError(f"need at least four distinct positive spacings, got {sorted(spacings)}")
    if not np.all(np.isfinite(phi)):
        raise ValueError(f"values must be finite, got {phi.tolist()}")
    weightings = (np.ones_like(h), (1.0 / h) / np.sum(1.0 / h))
    scale = h / h.max()  # h^p of the normalised spacing keeps the columns of order one at large p
    power = min((_power_fit(scale, phi, w) for w in weightings), key=lambda f: f.sigma)
    p = power.order
    low, high = TRUSTED_ORDERS
    if low <= p <= high:
        expansion, chosen = "h^p", power
    else:
        fixed = {"h": [scale], "h^2": [scale**2], "h+h^2": [scale, scale**2]}
        candidates = [
            (name, _linear_fit(scale, phi, w, columns)) for name, columns in fixed.items() for w in weightings
        ]
        expansion, chosen = min(candidates, key=lambda c: c[1].sigma)
    error = abs(float(chosen.fitted[0]) - chosen.phi0)
    data_range = float(phi.max() - phi.min()) / (len(h) - 1)
    sigma = chosen.sigma
    misfit = abs(float(phi[0] - chosen.fitted[0]))
    good_low, good_high = GOOD_ORDERS
    safety = 1.25 if good_low <= p < good_high and sigma < data_range else 3.0
    if sigma < data_range:
        uncertainty = safety * error + sigma + misfit
    else:
        uncertainty = 3.0 * sigma / data_range * (error + sigma + misfit) if data_range > 0.0 else 0.0
    return LeastSquaresUncertainty(
        tuple(h.tolist()), tuple(phi.tolist()), p, expansion, chosen.phi0, error, sigma, data_range, safety, uncertainty
    )
