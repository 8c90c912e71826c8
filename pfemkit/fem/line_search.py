"""The step length along a Newton correction: the line-search rules of ``solver.line_search``."""

import logging

import numpy as np

from ..errors import InadmissibleState

log = logging.getLogger(__name__)


def residual_norm(problem, ev, z):
    """``(R, |R_free|)`` of the evaluation ``ev`` at ``z``."""
    r = problem.residual(ev, z)
    return r, float(np.linalg.norm(r[problem.free]))


def line_search(problem, z, dz, rnorm, options, first=1.0, full_first=True):
    """Choose the step length along the Newton direction ``dz``.

    ``admissible``: take the full step, halving it only while the trial is
    inadmissible (inverted element, NaN). The residual norm is not used as
    a merit function: for nearly incompressible solids a good Newton step can
    raise ``|R|`` by orders of magnitude (the ``kappa det(grad du)`` term)
    before quadratic convergence sets in, and a monotone backtracking would
    crawl. Genuine divergence is caught by the iteration limit and handled by
    cutting the step.

    ``residual``: halve (up to 10 times) until ``|R|`` decreases; if no
    length decreases it, take the admissible one with the smallest ``|R|``.
    Contact with plastic flow needs this: an active-set change can throw the
    full step far off, and the admissible rule then cycles.

    ``none``: always the full step.

    With ``residual`` the search tries the full step, then continues from
    ``first``: four times the last accepted length (capped at 1). An
    active-set change (a particle reaching the tool, an element yielding)
    typically admits only a short step, and the next few iterations lengthen
    it by about a factor of two each; continuing near there saves the
    halvings from 1 each time. The full step is tried first all the same:
    once the active sets have settled it is accepted at once, where
    lengthening from a short step would cost four or five iterations
    (measured on the README main job: 7.1 against 6.3 iterations a step).

    The full step is evaluated with its tangent, since near the solution it
    is the one taken; shorter trials are evaluated without (a complex-step
    tangent costs four stress updates) and the accepted one is evaluated
    again with it.
    """
    kind = options.line_search
    steps = [first * 0.5**k for k in range(11 if kind != "none" else 1)]
    if first < 1.0:
        steps += [first * 0.5**k for k in range(11, 14)]  # as short as a search from 1 reaches
        if full_first:  # once the active sets settle the full step is the one taken
            steps = [1.0] + steps
    best = None
    for s in steps:
        trial = z + s * dz
        try:
            ev = problem.evaluate(trial, tangent=s == steps[0])
        except InadmissibleState as exc:
            log.debug("line search s=%.3g inadmissible: %s", s, exc)
            continue
        R, rn = residual_norm(problem, ev, trial)
        if not np.isfinite(rn):
            continue
        if kind != "residual" or rn < rnorm:
            if s < 1.0:
                log.debug("line search accepted s=%.3g", s)
            return _with_tangent(problem, trial, ev, R, rn, s)
        if best is None or rn < best[3]:
            best = (trial, ev, R, rn, s)
    if best is not None:
        log.debug("line search: no length decreases |R|; taking s=%.3g", best[4])
        return _with_tangent(problem, *best)
    return z, None, None, np.inf, 0.0


def _with_tangent(problem, trial, ev, R, rn, s):
    if ev.tangent is None:
        ev = problem.evaluate(trial, tangent=True)
    return trial, ev, R, rn, s
