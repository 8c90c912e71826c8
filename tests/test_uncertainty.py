"""The least-squares uncertainty (Eça and Hoekstra 2014) against closed forms and an independent fit."""

import math

import numpy as np
import pytest

from pfemkit.studies.convergence import grid_convergence
from pfemkit.studies.uncertainty import least_squares_uncertainty

SPACINGS = np.array([0.03, 0.045, 0.0675, 0.10125, 0.151875])  # ratio 1.5


@pytest.mark.parametrize("p", [0.8, 1.0, 1.5, 1.9])
def test_exact_power_law_reduces_to_roache_s_gci(p):
    values = 400.0 + 250.0 * SPACINGS**p
    u = least_squares_uncertainty(SPACINGS, values)
    assert u.expansion == "h^p"
    assert u.order == pytest.approx(p, abs=1e-6)
    assert u.extrapolated == pytest.approx(400.0, rel=1e-9)
    assert u.error == pytest.approx(250.0 * 0.03**p, rel=1e-6)
    assert u.standard_deviation < 1e-6 and u.safety_factor == 1.25
    # Roache's three-grid index of the finest triplet, computed by the other procedure
    assert u.relative == pytest.approx(grid_convergence(SPACINGS[:3], values[:3]).gci_fine, rel=1e-6)


def _independent(h, phi):
    """Fixed-order fits with unscaled spacings, each weighting, the smallest standard deviation."""
    best = None
    for w in (np.ones_like(h), 1.0 / h):
        for columns in ([h], [h**2], [h, h**2]):
            a = np.column_stack([np.ones_like(h), *columns])
            c = np.linalg.solve((a.T * w) @ a, (a.T * w) @ phi)  # the normal equations, not a QR
            r = phi - a @ c
            sigma = math.sqrt(len(h) / (len(h) - a.shape[1]) * np.sum(w * r**2) / np.sum(w))
            if best is None or sigma < best[0]:
                best = (sigma, c[0], a[0] @ c, r[0])
    return best


def test_an_order_outside_the_trusted_range_falls_back_on_the_fixed_order_fits():
    # a slowly converging quantity (p = 0.3) with a little scatter: the h^p fit is not trusted
    scatter = np.array([0.0, 0.002, -0.002, 0.001, 0.0])
    values = 1.0 + 0.4 * SPACINGS**0.3 + scatter
    u = least_squares_uncertainty(SPACINGS, values)
    assert u.order < 0.5 and u.expansion in ("h", "h^2", "h+h^2")
    sigma, phi0, fitted, misfit = _independent(SPACINGS, values)
    assert u.standard_deviation == pytest.approx(sigma, rel=1e-8)
    assert u.extrapolated == pytest.approx(phi0, rel=1e-10)
    assert u.error == pytest.approx(abs(fitted - phi0), rel=1e-8)
    data_range = (values.max() - values.min()) / 4
    assert u.data_range == pytest.approx(data_range, rel=1e-12)
    assert sigma < data_range and u.safety_factor == 3.0
    assert u.uncertainty == pytest.approx(3.0 * abs(fitted - phi0) + sigma + abs(misfit), rel=1e-8)


def test_scatter_larger_than_the_data_range_scales_the_uncertainty():
    values = np.array([1.0, 1.03, 0.97, 1.03, 0.97])  # no convergence at all: pure scatter
    u = least_squares_uncertainty(SPACINGS, values)
    assert u.standard_deviation >= u.data_range and u.safety_factor == 3.0
    assert u.order > 2.0 and u.expansion != "h^p"  # the h^p fit chases the scatter with a large order
    sigma, phi0, fitted, misfit = _independent(SPACINGS, values)
    expected = 3.0 * sigma / u.data_range * (abs(fitted - phi0) + sigma + abs(misfit))
    assert u.uncertainty == pytest.approx(expected, rel=1e-8)
    # more than the whole spread: the procedure does not claim what the data do not show
    assert u.uncertainty > values.max() - values.min()


def test_grid_convergence_carries_it_from_four_resolutions():
    values = 400.0 + 250.0 * SPACINGS
    assert grid_convergence(SPACINGS[:3], values[:3]).least_squares is None
    g = grid_convergence(SPACINGS[:4], values[:4])
    assert g.least_squares is not None and g.least_squares.order == pytest.approx(1.0, abs=1e-6)
    assert g.as_dict()["least_squares"]["uncertainty_percent"] == pytest.approx(100 * g.gci_fine, rel=1e-6)
    assert "least squares over 4" in g.describe()


def test_too_few_or_repeated_spacings_are_refused():
    with pytest.raises(ValueError, match="four distinct"):
        least_squares_uncertainty([0.1, 0.2, 0.3], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="four distinct"):
        least_squares_uncertainty([0.1, 0.1, 0.2, 0.3], [1.0, 1.0, 2.0, 3.0])
