"""Newton-Raphson with the consistent tangent, backtracking line search and logging.

Convergence requires both

* ``|R_free| <= residual_tolerance * max(F_ref, F_floor)``, with ``F_ref`` the
  norm of the internal force over all displacement unknowns (so it measures
  applied loads and reactions alike) and ``F_floor = 1e-5 max(kappa, mu) L``
  (``L`` the domain size): round-off in the stresses of a nearly
  incompressible solid is about ``1e-16 kappa`` per element, which puts a
  floor of about ``1e-16 kappa L`` under any residual; and
* ``|du|_inf <= increment_tolerance * L`` for the last correction (not
  checked when the first residual already meets its tolerance).
"""

import logging
from dataclasses import dataclass, field

import numpy as np

from ..errors import InadmissibleState
from ..timing import phase, probe_matrix
from . import linear
from .contact_direction import condensed_direction
from .line_search import energy_search, line_search, residual_norm
from .shifted_correction import shifted_correction

log = logging.getLogger(__name__)

# the extrapolated start is kept unless its residual exceeds the plain start's this many times:
# its |R| is above the plain start's in about a third of the steps of a cut, yet Newton
# converges from it in fewer iterations, because its particles move as the body did and its
# contact is the last step's (README main job: 6.3 iterations a step against 9.7, docs/formulation.md)
EXTRAPOLATED_WITHIN = 10.0
# iterations over which a solve past its limit must halve its residual to go on
PROGRESS_SPAN = 10
# with the energy line search, the first attempt searches along the contact-exact correction where
# it differs from the plain one, and keeps the step where |R| falls: the plain correction drives a
# particle near the tool into it, and at the short steps of a fine cloud's crawl that one particle
# carries the whole slope of the potential (docs/formulation.md, "Searching along the contact-exact
# correction"). Until then the first attempt took the plain correction alone: taking the
# contact-exact full step wherever it lowered |R| had cost iterations on five of the six paper scenes.
SEARCH_ALONG_CONTACT_EXACT = True


@dataclass
class NewtonResult:
    """Outcome of one nonlinear solve."""

    z: np.ndarray
    evaluation: object
    converged: bool
    iterations: int
    residuals: list = field(default_factory=list)
    reason: str = ""


def predict(problem, guess, extrapolated=None, linear_kind="auto", project=None, *, classical=False):
    """Linearised predictor from the start of the step.

    Imposing the prescribed increments on the boundary particles alone puts
    the whole motion into one layer of elements, which can be driven far
    into the plastic range and make Newton cycle. Instead the first iterate
    solves ``K(0) dz = -R(0)`` with the prescribed increments as data, which
    spreads the motion over the body with the start-of-step (elastic)
    stiffness. Returns the iterate, or the plain start if that fails.

    With ``extrapolated`` (the increment at the particles' last velocity) it
    is returned when the particles move and its residual is below
    :data:`EXTRAPOLATED_WITHIN` times the plain start's, without the linear
    solve (``classical``: only when below it); otherwise the linearised predictor is computed. ``project(z)``,
    if given, maps an iterate to an admissible one (particles put back out of
    the tool): the linearised predictor knows nothing of a contact that
    starts within the step, so it is also tried projected, and the one with
    the smaller residual is returned.
    """
    plain = problem.start(guess)
    if not np.any(problem.fixed_values):
        return plain
    if extrapolated is not None:
        # in steady motion the last step's velocity is the better guess; the linear
        # predictor (one more factorisation) is only computed when it is not
        extrapolated = problem.start(extrapolated)
        r_plain, r_extrapolated = _start_residual(problem, plain), _start_residual(problem, extrapolated)
        moving = np.any(extrapolated != plain)  # (equal: no velocity yet)
        within = 1.0 if classical else EXTRAPOLATED_WITHIN
        if r_extrapolated < r_plain or (moving and r_extrapolated < within * r_plain):
            log.debug("predictor: extrapolated |R| %.3e (plain %.3e)", r_extrapolated, r_plain)
            return extrapolated
    # here the extrapolated start is no better than the plain one, and a small residual of the
    # plain start is misleading (all the motion sits in one layer of elements): not a candidate
    linear = _linear_predictor(problem, guess, plain, linear_kind)
    r_linear = _start_residual(problem, linear)  # also the admissibility check
    if not np.isfinite(r_linear):
        linear, r_linear = plain, _start_residual(problem, plain)
    if project is None:
        return linear
    projected = problem.start(project(linear))
    candidates = {"linear": linear, "linear, projected": projected}
    norms = {"linear": r_linear, "linear, projected": _start_residual(problem, projected)}
    log.debug("predictor |R|: %s", ", ".join(f"{k} {v:.3e}" for k, v in norms.items()))
    best = min(norms, key=norms.get)
    return candidates[best] if np.isfinite(norms[best]) else plain


def _start_residual(problem, z):
    try:
        return residual_norm(problem, problem.evaluate(z, tangent=False), z)[1]
    except InadmissibleState:
        return np.inf


def _linear_predictor(problem, guess, plain, linear_kind):
    z = guess.copy()
    z[problem.fixed] = 0.0
    try:
        ev = problem.evaluate(z, tangent=True)
        K = problem.jacobian(ev, z).tocsr()
        R = problem.residual(ev, z)
        free, fixed = problem.free, problem.fixed
        rhs = -R[free] - K[free][:, fixed] @ problem.fixed_values
        with phase("linear_solve"):
            z[free] += linear.spsolve(K[free][:, free].tocsc(), rhs, linear_kind)
        z[fixed] = problem.fixed_values
        if not np.all(np.isfinite(z)):
            return plain
    except (InadmissibleState, RuntimeError):
        return plain
    return z


def solve(problem, z0, options, *, classical=False):
    """Solve ``problem`` from ``z0`` (prescribed values already set in ``z0``).

    ``problem`` provides ``evaluate(z, tangent)``, ``residual(ev, z)``,
    ``jacobian(ev, z)``, ``free_jacobian(ev, z)`` (its free-free block),
    ``free`` (indices), ``reference(ev)``, ``n_u``, ``length`` and
    ``contact`` (a :class:`~pfemkit.strategies.ContactStep` or ``None``).

    The first attempt at a step takes the plain correction ``K dz = -R``
    with the scene's line search, which tries the full step first
    (:func:`pfemkit.fem.line_search.line_search`). With the energy search,
    where the contact step names its candidates and the contact is not
    linear along the plain correction, the search first runs along the
    correction with the contact solved exactly
    (:mod:`pfemkit.fem.contact_direction`), and its step is taken when it
    lowers ``|R|`` (:data:`SEARCH_ALONG_CONTACT_EXACT`); otherwise a plain
    correction that climbs the potential or whose full step inverts an
    element is replaced by the correction of a shifted tangent
    (:func:`pfemkit.fem.shifted_correction.shifted_correction`).

    ``classical``: the substep controller's second attempt. Its line search
    is the residual rule from the last accepted length alone, and each
    correction is computed twice from one factorisation of ``K``: the plain
    one and, when the contact step names its candidates, the correction with
    the contact solved exactly on the linearised body
    (:mod:`pfemkit.fem.contact_direction`). The contact-exact full step is
    taken when it lowers ``|R|``; otherwise the line search runs along the
    plain correction (a descent direction for ``|R|``, which the other need
    not be), and the contact-exact step is still taken if its ``|R|`` is
    below the one the search found.
    """
    z = z0.copy()
    history = []
    try:
        ev = problem.evaluate(z, tangent=True)
    except InadmissibleState as exc:
        return NewtonResult(z, None, False, 0, history, f"initial state inadmissible: {exc}")
    R, rnorm = residual_norm(problem, ev, z)
    last_du, first = np.inf, 1.0
    limit = options.max_iterations
    small = options.increment_tolerance * problem.length
    it = -1
    while it < limit:
        it += 1
        tol = options.residual_tolerance * problem.reference(ev)
        history.append(rnorm)
        log.debug("newton it %d |R| = %.3e (tol %.3e) |du| = %.3e", it, rnorm, tol, last_du)
        if not np.isfinite(rnorm):
            return NewtonResult(z, ev, False, it, history, "residual is NaN or Inf")
        if rnorm <= tol and (it == 0 or last_du <= small or _next_correction(history, last_du) <= small):
            return NewtonResult(z, ev, True, it, history)
        if it == limit:
            # an iteration that is converging fast, or still halving its residual every ten
            # iterations, is not cut off at the limit (up to twice it): halving the step there would
            # throw away the work that is about to succeed, and where the residual to remove is the
            # remeshing's (it does not shrink with the step) a shorter step needs as many iterations
            fast = len(history) >= 2 and history[-1] < 0.1 * history[-2]
            steady = len(history) > PROGRESS_SPAN and history[-1] < 0.5 * history[-1 - PROGRESS_SPAN]
            if (fast or steady) and limit < 2 * options.max_iterations:
                limit += 1
            else:
                break
        free = problem.free
        with phase("assemble"):
            K = problem.free_jacobian(ev, z)
        probe_matrix(K, -R[free])
        try:
            with phase("linear_solve"):
                factorised = linear.factorize(K, options.linear)
                along_exact = SEARCH_ALONG_CONTACT_EXACT and not classical and options.line_search == "energy"
                if classical or along_exact:
                    exact, plain = condensed_direction(problem, z, -R[free], factorised)
                else:
                    exact = plain = factorised(-R[free])
                del factorised  # the factors are not kept through the line search (peak memory)
        except RuntimeError as exc:  # singular factorisation
            return NewtonResult(z, ev, False, it, history, f"linear solve failed: {exc}")
        dz = np.zeros_like(z)
        dz[free] = plain
        if not np.all(np.isfinite(dz)):
            return NewtonResult(z, ev, False, it, history, "singular tangent (NaN correction)")
        if along_exact and exact is not plain:
            searched = _search_along(problem, z, free, exact, R, rnorm)
            if searched is not None:
                z, ev, R, rnorm, last_du = searched
                continue
        if options.line_search == "energy" and not classical:
            dz = shifted_correction(problem, z, K, R, dz, options.linear)
        contact_exact = None if exact is plain or not classical else _full_step(problem, z, free, exact)
        if contact_exact is not None and contact_exact[3] < rnorm:
            log.debug("contact-exact step: |R| %.3e", contact_exact[3])
            z_new, ev, R, rnorm = contact_exact
            z, last_du, first = z_new, _max_displacement(problem, z_new - z), 1.0
            continue
        # the classical attempt keeps the residual rule: it is the fallback for the steps the other fails
        kind = "residual" if classical and options.line_search == "energy" else options.line_search
        z_new, ev, R, rnorm, step = line_search(problem, z, dz, R, rnorm, kind, first, full_first=not classical)
        if contact_exact is not None and (ev is None or contact_exact[3] < rnorm):
            log.debug("contact-exact step, below the line search's |R| %.3e: |R| %.3e", rnorm, contact_exact[3])
            z_new, ev, R, rnorm = contact_exact
            z, last_du, first = z_new, _max_displacement(problem, z_new - z), 1.0
            continue
        if ev is None:
            return NewtonResult(z, None, False, it + 1, history, "no admissible step along the Newton direction")
        z, last_du = z_new, step * _max_displacement(problem, dz)
        if options.line_search in ("residual", "energy"):
            first = min(1.0, 4.0 * step)
    return NewtonResult(z, ev, False, limit, history, f"no convergence in {limit} iterations")


def _search_along(problem, z, free, correction, R, rnorm):
    """``(z, evaluation, R, |R|, |du|)`` of the energy search along the contact-exact ``correction``, or ``None``.

    ``None`` when it is no descent direction of the potential, no length is
    admissible, or the length found does not lower ``|R|``: a direction that
    settles the contact on the linearised body can still lead the iteration
    to a point where it no longer descends (A-PFEM alpha-1, t = 0.69: ``|R|``
    rose from 1.5e2 to 4.1e2 over 25 accepted steps), and the plain
    correction then takes over for the iteration.
    """
    dz = np.zeros_like(z)
    dz[free] = correction
    found = energy_search(problem, z, dz, R)
    if found is None or not found[3] < rnorm:
        return None
    z_new, ev, R_new, rn, step = found
    log.debug("energy search along the contact-exact correction: s=%.3g, |R| %.3e", step, rn)
    return z_new, ev, R_new, rn, step * _max_displacement(problem, dz)


def _next_correction(history, last_du):
    """The size the next correction would have: the last one times the residual's contraction.

    Only while the residual contracts fast (by 10 or more in the last
    iteration), where Newton converges quadratically and this estimate is an
    upper bound; ``inf`` otherwise.
    """
    if len(history) >= 2 and history[-1] < 0.1 * history[-2]:
        return last_du * history[-1] / history[-2]
    return np.inf


def _max_displacement(problem, dz):
    return float(np.max(np.abs(dz[: problem.n_u]), initial=0.0))


def _full_step(problem, z, free, correction):
    """``(z, evaluation, R, |R|)`` after the full ``correction`` of the free dofs, or ``None`` if inadmissible."""
    trial = z.copy()
    trial[free] += correction
    try:
        ev = problem.evaluate(trial, tangent=True)
    except InadmissibleState:
        return None
    R, rn = residual_norm(problem, ev, trial)
    return (trial, ev, R, rn) if np.isfinite(rn) else None
