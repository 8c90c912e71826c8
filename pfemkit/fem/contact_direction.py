"""The Newton direction with the contact solved exactly on the linearised body.

A Newton correction ``K dz = -R`` linearises everything, the contact too.
But contact is the stiffest and least smooth part of a cutting step: a
penalty of ``10 E`` per node turns a particle that the full correction moves
``1e-4 mm`` into the tool into a ``2e2 N/mm`` residual, and a particle that
enters or leaves contact, or slides onto the next face of the rounded edge,
is not in the tangent at all. The line search then shortens the step to a
few per cent for iteration after iteration while the contact settles.

Here the correction solves instead the problem in which the *material* is
linearised and the contact is kept exact::

    R(z) + K dz + q(dz) = 0 ,    q(dz) = -(f_c(x + dz) - f_c(x) - J_c dz)

(``f_c`` the contact forces, ``J_c`` their tangent at ``x``, already in
``K``). ``q`` acts only on the dofs ``c`` of the step's contact candidates,
so with one factorisation of ``K``, ``dz0 = -K^-1 R`` and the flexibility
``W = (K^-1)_cc`` at those dofs, the correction is ``dz = dz0 - K^-1 E q``
and ``dz_c`` solves the small dense system

    g(dz_c) = dz_c - dz0_c + W q(dz_c) = 0

by a semi-smooth Newton iteration (its Jacobian ``I + W dq/dz_c``, with the
contact tangent at the trial positions): the active set, the face each
particle presses on and the friction's stick or slip are settled there, at
the cost of a few dense solves of the size of the contact zone. The material
stays linearised, so the outer Newton keeps its quadratic convergence; the
direction is the same as ``K dz = -R`` whenever the contact is linear along
it, and this falls back to that one if the small system does not converge.
"""

import logging

import numpy as np

log = logging.getLogger(__name__)

MAX_ITERATIONS = 30
MAX_ROUNDS = 6
MAX_HALVINGS = 10
# contact evaluations one small system may take (each a closest-point search at the working
# particles): on the adaptive rake study's coarsest cloud, first 100 steps, 457 of 472 systems
# settled, in 9 evaluations on average and 99 % in fewer than 70, and the 15 that did not took
# 170 to 311 each; Newton then took 5.51 iterations a step without a limit, 5.54 with 100 and
# 6.10 (and a cutback) with 60
MAX_EVALUATIONS = 100
EPS = np.finfo(float).eps


def condensed_direction(problem, z, rhs, solve):
    """The corrections ``(dz, dz0)`` on the free dofs: with the contact exact, and plain ``K^-1 rhs``.

    ``rhs`` is the free dofs' right-hand side (``-R`` there); ``z`` the iterate
    the correction is added to; ``solve`` applies ``K^-1`` (free dofs) to a
    vector or a block of vectors. ``dz`` is ``dz0`` itself (the same object)
    when the contact is linear along ``dz0`` or the small system does not settle.

    Only the particles whose contact is not linear along the correction (one
    entering, leaving or turning round the edge) enter the small system, so
    ``K^-1`` is applied to two columns per such particle: the set starts with
    those that are not linear along ``dz0`` and grows with any the settled
    correction makes non-linear in turn.
    """
    free = problem.free
    dz0 = solve(rhs)
    contact = problem.contact
    candidates = getattr(contact, "candidates", None) if contact is not None else None
    if candidates is None or len(candidates) == 0:
        return dz0, dz0
    dofs = np.column_stack([2 * candidates, 2 * candidates + 1]).ravel()
    where = np.searchsorted(free, dofs)
    keep = (where < len(free)) & (free[np.minimum(where, len(free) - 1)] == dofs)
    dofs, where = dofs[keep], where[keep]
    if len(dofs) == 0:
        return dz0, dz0
    n_u, m = problem.n_u, len(dofs)
    x = problem.x_n + z[:n_u].reshape(-1, 2)
    f_x, jac_x = contact.forces(x)
    # the positions' own round-off: a mismatch below it is not seen by the contact forces
    resolution = 8.0 * EPS * float(np.max(np.abs(x), initial=0.0))
    index = np.full(n_u, -1)
    index[dofs] = np.arange(m)
    J_x = _dense(jac_x, index, m)
    start = dz0[where]
    # a nonlinearity below this changes the correction by a small fraction of the residual it removes
    negligible = 1e-4 * float(np.max(np.abs(rhs), initial=0.0))

    def q_and_slope(d, step=contact):
        # (with a restricted step, exact at the dofs of its particles only)
        trial = z[:n_u].copy()
        trial[dofs] += d
        f, jac = step.forces(problem.x_n + trial.reshape(-1, 2))
        return -(f[dofs] - f_x[dofs] - J_x @ d), -(_dense(jac, index, m) - J_x)

    q, _ = q_and_slope(start)
    working = _nodes_of(np.abs(q) > negligible)
    if not working.any():
        return dz0, dz0
    columns = np.zeros((len(free), 0))
    in_columns = np.zeros(m, dtype=bool)
    order = np.zeros(0, dtype=np.int64)  # candidate-dof position of each column
    for _ in range(MAX_ROUNDS):
        new = np.flatnonzero(working & ~in_columns)
        unit = np.zeros((len(free), len(new)))
        unit[where[new], np.arange(len(new))] = 1.0
        block = solve(unit)
        columns = np.hstack([columns, block.reshape(len(free), -1)])
        order = np.concatenate([order, new])
        in_columns[new] = True
        working_step = contact.restricted(np.unique(dofs[order] // 2))
        settled = _settle(start, columns[where], order, lambda d, step=working_step: q_and_slope(d, step), resolution)
        if settled is None:
            break
        d, q_s = settled
        q, _ = q_and_slope(d)
        outside = (np.abs(q) > negligible) & ~in_columns
        if not outside.any():
            log.debug("contact settled over %d particles", len(order) // 2)
            return dz0 - columns @ q_s, dz0
        working = working | _nodes_of(outside)
    log.debug("contact direction did not settle; plain Newton direction")
    return dz0, dz0


def _settle(start, W, order, q_and_slope, resolution=0.0):
    """Solve ``d_S = start_S - W_SS q_S(d)`` for the working dofs ``S = order`` by semi-smooth Newton.

    ``W (m, |S|)`` holds ``K^-1`` at all candidate dofs for the working
    columns. Returns ``(d, q_S)`` with ``d`` at all candidate dofs, or ``None``.

    A full semi-smooth step can cycle where a particle's force changes
    branch (contact on and off, or the face it presses on) between two
    iterates, so a step that does not lower ``max|g|`` is halved (up to
    ``MAX_HALVINGS`` times). ``resolution`` (mm) is the positions' round-off:
    a mismatch below it counts as solved. After :data:`MAX_EVALUATIONS`
    evaluations of ``q_and_slope`` it gives up (``None``).
    """
    W_SS = W[order]
    d_s = start[order].copy()
    scale = max(float(np.max(np.abs(d_s))), 1e-300)

    evaluations = [0]

    def mismatch(d_s):
        evaluations[0] += 1
        d = start.copy()  # q at the working dofs depends on their own positions only
        d[order] = d_s
        q, dq = q_and_slope(d)
        q_s = q[order]
        Wq = W_SS @ q_s
        return d, q_s, dq, Wq, d_s - start[order] + Wq

    d, q_s, dq, Wq, g = mismatch(d_s)
    for _ in range(MAX_ITERATIONS):
        size = float(np.max(np.abs(g)))
        # relative to the correction, above the round-off of the stiff penalty's W q and of the positions
        if size <= 1e-10 * max(scale, float(np.max(np.abs(d_s)))) + 64 * EPS * float(np.max(np.abs(Wq))) + resolution:
            return start - W @ q_s, q_s
        try:
            step = np.linalg.solve(np.eye(len(order)) + W_SS @ dq[np.ix_(order, order)], g)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)):
            return None
        for _ in range(MAX_HALVINGS + 1):
            if evaluations[0] >= MAX_EVALUATIONS:
                return None
            candidate = d_s - step
            trial = mismatch(candidate)  # (d, q_s, dq, Wq, g)
            if float(np.max(np.abs(trial[-1]))) < size:
                break
            step = 0.5 * step
        d_s = candidate
        d, q_s, dq, Wq, g = trial
    return None


def _nodes_of(dof_mask):
    """Both dofs of every particle with one dof in ``dof_mask`` (dofs come in pairs)."""
    pairs = dof_mask.reshape(-1, 2).any(axis=1)
    return np.repeat(pairs, 2)


def _dense(triplets, index, m):
    """The contact tangent's triplets as a dense ``(m, m)`` matrix on the candidate dofs."""
    rows, cols, values = triplets
    out = np.zeros((m, m))
    if len(values):
        r, c = index[rows], index[cols]
        ok = (r >= 0) & (c >= 0)
        np.add.at(out, (r[ok], c[ok]), values[ok])
    return out
