"""The energy line search finds the potential's minimum along a correction, where the residual norm does not.

A two-unknown problem with a known potential, ``Pi = log cosh(x) + y^2 / 2``
(residual ``(tanh x, y)``): from ``x = 2`` the tangent ``sech^2 2`` is soft,
as a plastic point's is, and the Newton correction overshoots the minimum at
``x = 0`` by a factor of seven, as a correction does at a change of the
plastic active set in a cut.
"""

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.sparse as sp

from pfemkit.fem.line_search import ENERGY_FRACTION, energy_search, line_search, residual_norm


@dataclass
class _Evaluation:
    force: np.ndarray
    tangent: object = None


class _LogCosh:
    """``R(z) = (tanh z_0, z_1)``, the gradient of ``log cosh z_0 + z_1^2 / 2``; both unknowns free."""

    n_u = 2
    free = np.arange(2)
    evaluations = 0

    def evaluate(self, z, tangent=True):
        self.evaluations += 1
        force = np.array([np.tanh(z[0]), z[1]])
        return _Evaluation(force, np.diag([1.0 / np.cosh(z[0]) ** 2, 1.0]) if tangent else None)

    def residual(self, ev, z):
        return ev.force


def _newton_correction(problem, z):
    ev = problem.evaluate(z)
    return -np.linalg.solve(ev.tangent, ev.force), ev.force


def test_the_energy_search_stops_near_the_minimum_along_the_correction():
    problem = _LogCosh()
    z = np.array([2.0, 1.0])
    dz, R = _newton_correction(problem, z)
    assert z[0] + dz[0] < -10.0  # the full correction overshoots x = 0 far
    z_new, ev, R_new, rnorm, s = energy_search(problem, z, dz, R)
    slope = lambda r: float(dz @ r)  # noqa: E731
    assert abs(slope(R_new)) <= ENERGY_FRACTION * abs(slope(R))
    assert ev.tangent is not None  # evaluated with the tangent the next correction needs
    assert rnorm == pytest.approx(np.linalg.norm(R_new))
    # the exact minimiser along the line: tanh(2 + s dz_0) dz_0 + (1 + s dz_1) dz_1 = 0
    exact = _bisect(lambda t: slope(problem.evaluate(z + t * dz, False).force), 0.0, 1.0)
    assert abs(s - exact) < 0.1 * exact
    # measured: s = 0.144, x = 0.039. The residual rule takes the full step, to x = -11.6, where |R| = 1
    # is below the start's 1.39 because y's part vanishes: the residual norm is no merit function here
    _, _, _, _, s_residual = line_search(problem, z, dz, R, np.linalg.norm(R), "residual")
    assert s_residual == 1.0
    assert abs(z[0] + s * dz[0]) < 0.1


def test_a_short_correction_is_taken_whole():
    problem = _LogCosh()
    z = np.array([0.3, 1.0])
    dz = -0.5 * np.array([np.tanh(0.3), 1.0])  # a descent direction that stops short of the minimum
    z_new, _, _, _, s = energy_search(problem, z, dz, problem.evaluate(z).force)
    assert s == 1.0
    assert np.allclose(z_new, z + dz)


def test_a_direction_that_climbs_is_left_to_the_residual_rule():
    problem = _LogCosh()
    z = np.array([0.3, 1.0])
    R = problem.evaluate(z).force
    assert energy_search(problem, z, R, R) is None  # along +R the potential rises
    z_new, ev, R_new, rnorm, s = line_search(problem, z, -0.5 * R, R, np.linalg.norm(R), "energy")
    assert rnorm < np.linalg.norm(R)
    assert residual_norm(problem, ev, z_new)[1] == pytest.approx(rnorm)


def _bisect(f, a, b):
    fa = f(a)
    for _ in range(80):
        m = 0.5 * (a + b)
        if np.sign(f(m)) == np.sign(fa):
            a, fa = m, f(m)
        else:
            b = m
    return 0.5 * (a + b)


class _Indefinite:
    """Two displacement unknowns, both free; ``inverts`` says which trial positions invert an element."""

    n_u = 2
    free = np.arange(2)

    def __init__(self, inverts=lambda z: False):
        self.inverts = inverts


def test_a_correction_uphill_in_the_potential_is_replaced_by_the_shifted_one_that_descends():
    from pfemkit.fem.shifted_correction import DESCENT_SHIFTS, shifted_correction

    K = sp.csr_matrix(np.diag([1.0, -0.5]))  # negative curvature along the second unknown
    R = np.array([0.1, 1.0])
    dz = -np.array([0.1 / 1.0, 1.0 / -0.5])
    assert dz @ R > 0.0  # the plain correction climbs: slope -R.K^-1.R = 1.99
    shifted = shifted_correction(_Indefinite(), np.zeros(2), K, R, dz, "superlu")
    # the median of |diag K| is 0.75; the shifts 1e-3 .. 1e-1 leave K indefinite, 1.0 makes it
    # diag(1.75, 0.25), whose correction descends
    assert DESCENT_SHIFTS[-1] == 1.0
    np.testing.assert_allclose(shifted, [-0.1 / 1.75, -1.0 / 0.25], rtol=1e-12)
    assert shifted @ R < 0.0


def test_a_descending_correction_that_keeps_the_elements_is_kept_and_one_that_inverts_them_is_shortened():
    from pfemkit.fem.shifted_correction import shifted_correction

    K = sp.csr_matrix(np.diag([4.0, 1e-4]))  # a stiff unknown and a nearly free one
    R = np.array([1.0, 1e-3])
    dz = -R / K.diagonal()  # (-0.25, -10): descends
    assert shifted_correction(_Indefinite(), np.zeros(2), K, R, dz, "superlu") is dz
    # a move of the loose unknown beyond 1 inverts an element: the first shift of the median
    # diagonal (2.00005) that keeps it within, -1e-3 / (1e-4 + 2.00005e-3) = -0.476, is taken
    loose = _Indefinite(inverts=lambda z: abs(z[1]) > 1.0)
    shifted = shifted_correction(loose, np.zeros(2), K, R, dz, "superlu")
    scale = np.median(K.diagonal())
    np.testing.assert_allclose(shifted, -R / (K.diagonal() + 1e-3 * scale), rtol=1e-12)
    assert abs(shifted[1]) < 1.0 and shifted[0] == pytest.approx(-0.25, rel=1e-3)


class _Quadratic:
    """``R(z) = A z`` with ``A = diag(1, 100)``: the gradient of ``z . A z / 2``; both unknowns free."""

    n_u = 2
    free = np.arange(2)
    A = np.diag([1.0, 100.0])

    def evaluate(self, z, tangent=True):
        return _Evaluation(self.A @ z, sp.csr_matrix(self.A) if tangent else None)

    def residual(self, ev, z):
        return ev.force


def test_the_search_along_the_contact_exact_correction_is_kept_only_where_the_residual_falls():
    """Newton's first attempt takes the contact-exact correction's energy step only if it lowers ``|R|``.

    From ``z = (1, 0)`` (``|R| = 1``) along ``d = (-1, -0.1)`` the potential is least at
    ``s = 1/2``, where ``R = (0.5, -5)``: a descent of the potential that raises the residual
    fivefold, the kind of step that led A-PFEM alpha-1 away from its solution (docs/formulation.md).
    Along ``d = (-1, 0)`` the same search lands on the solution, and is kept.
    """
    from pfemkit.fem.newton import _search_along

    problem, z = _Quadratic(), np.array([1.0, 0.0])
    R = problem.residual(problem.evaluate(z), z)
    assert _search_along(problem, z, problem.free, np.array([-1.0, -0.1]), R, 1.0) is None
    found = _search_along(problem, z, problem.free, np.array([-1.0, 0.0]), R, 1.0)
    assert found is not None
    z_new, ev, R_new, rnorm, du = found
    np.testing.assert_allclose(z_new, [0.0, 0.0], atol=1e-12)
    assert rnorm < 1e-12 and du == pytest.approx(1.0)
