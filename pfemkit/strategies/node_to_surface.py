"""Node-to-surface contact between boundary particles and the rigid tool.

For a candidate particle at ``x`` with signed distance ``d(x)`` to the tool
outline and outward normal ``n``, the normal force is
``f_N = max(0, lambda + k (-d))`` along ``n``, where ``k = penalty * E``
(a nodal stiffness: ``penalty * E / h`` per unit contact length times the
tributary length ``h``) and ``lambda`` the node's multiplier (zero for pure
penalty). The augmented Lagrangian method repeats the step's Newton solve
with ``lambda <- f_N`` until the largest penetration is below
``penetration_tolerance * h`` or ``max_augmentations`` is reached
(:meth:`ContactStep.converge`). ``h`` is the initial cloud's mean
nearest-neighbour distance (:class:`~pfemkit.strategies.CloudScale`).

Broad phase: a boundary particle is a candidate in a step unless it is
farther from the tool than two ``h`` plus twice the largest motion the step
can impose or continue, so the search in each Newton iteration covers the
few particles near the tool. A converged step whose penetration exceeds
``max_penetration * h`` fails (the loop then halves it): with the penalty
method that means the penalty is too soft for the load.

Friction (Coulomb coefficient ``friction``, default 0 as in the paper) is
regularised: with ``s = (x - x_n) . t`` the slip in the step along the
tangent ``t``, the tangential force is ``-friction f_N s / sqrt(s^2 +
delta^2)`` along ``t``, ``delta = slip_regularization * h``. It reaches full
Coulomb sliding once the slip exceeds a few ``delta``; below that it acts as
a stiff viscous stick. The tool is fixed, so the slip is the particle's own
tangential motion.

The force tangent ``df/dx`` is exact for a particle on a face; at a vertex
of the polygon the change of normal is neglected. With the tool's
``edge_contact = "arc"`` the rounded edge is measured as its circle
(:meth:`~pfemkit.tool.RigidTool.smooth_closest`) and the tangent includes the
normal's turning, ``f_N kappa (1 - n n)``.
"""

from __future__ import annotations

import numpy as np

from ..errors import StepFailed
from ..options import finite_number, one_of, positive_integer
from .base import CloudScale, ContactModel, ContactReport, ContactStep

# a gap below this fraction of h counts as contact in the tangent (not in the force)
ZERO_GAP = 1e-9


class NodeToSurface(ContactModel):
    """Penalty or augmented-Lagrangian normal contact, optional Coulomb friction (``node-to-surface``).

    Options: ``method`` (``"penalty"`` or ``"augmented-lagrangian"``),
    ``penalty`` (multiple of E, default 10), ``friction`` (default 0),
    ``penetration_tolerance`` (the augmented-Lagrangian target, a fraction
    of ``h``, default 0.01), ``max_augmentations`` (default 10),
    ``slip_regularization`` (fraction of ``h``, default 1e-3),
    ``max_penetration`` (the largest penetration a converged step may keep,
    a fraction of ``h``, default 0.25).
    """

    METHODS = ("penalty", "augmented-lagrangian")

    def __init__(
        self,
        *,
        method="penalty",
        penalty=10.0,
        friction=0.0,
        penetration_tolerance=0.01,
        max_augmentations=10,
        slip_regularization=1e-3,
        max_penetration=0.25,
    ):
        self.method = one_of("method", method, self.METHODS)
        self.penalty = finite_number("penalty", penalty, gt=0.0)
        self.friction = finite_number("friction", friction, ge=0.0)
        self.penetration_tolerance = finite_number("penetration_tolerance", penetration_tolerance, gt=0.0)
        self.max_augmentations = positive_integer("max_augmentations", max_augmentations, allow_zero=True)
        self.slip_regularization = finite_number("slip_regularization", slip_regularization, gt=0.0)
        self.max_penetration = finite_number("max_penetration", max_penetration, gt=0.0)

    def begin_step(self, tool, x_n, boundary_nodes, *, motion, scale: CloudScale, modulus):
        """The contact of one step for the boundary particles that can reach the tool in it."""
        h = scale.h_mean
        nodes = np.asarray(boundary_nodes, dtype=np.int64)
        reach = 2.0 * h + 2.0 * motion
        distance = tool.closest(x_n[nodes]).signed_distance if len(nodes) else np.zeros(0)
        c = nodes[distance < reach]
        return _NodeToSurfaceStep(
            model=self,
            tool=tool,
            x_n=x_n,
            nodes=c,
            multipliers=np.zeros(len(c)),
            stiffness=self.penalty * modulus,
            length=h,
            round=0,
        )


class _NodeToSurfaceStep(ContactStep):
    def __init__(self, *, model, tool, x_n, nodes, multipliers, stiffness, length, round):
        self.model, self.tool, self.x_n, self.nodes = model, tool, x_n, nodes
        self.multipliers, self.k, self.h, self.round = multipliers, stiffness, length, round
        self.n_dofs = 2 * len(x_n)
        self.candidates = nodes  # the Newton correction solves their contact exactly (fem/contact_direction.py)

    def _normal_force(self, x):
        xc = x[self.nodes]
        near, curvature = self.tool.contact_closest(xc)
        fn = self.multipliers + self.k * (-near.signed_distance)
        return near, fn, curvature

    def forces(self, x):
        """Forces on the candidates' dofs at positions ``x`` and their ``df/dx`` triplets."""
        f = np.zeros(self.n_dofs)
        if len(self.nodes) == 0:
            return f, (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
        near, fn, curvature = self._normal_force(x)
        # a particle on the outline (put there by the predictor, d = 0 to round-off) is in the
        # tangent with the penalty's stiffness: at the kink of max(0, -k d) the active branch is a
        # valid generalised derivative, and without it the correction drives such a particle
        # freely into the tool (README main job: 5.9 against 6.3 iterations a step)
        active = fn > -ZERO_GAP * self.k * self.h
        fn = np.maximum(fn, 0.0)
        nodes, n, fn, kappa = self.nodes[active], near.normal[active], fn[active], curvature[active]
        force = fn[:, None] * n
        # d f / d x = -k n (x) n + f_N kappa (1 - n n): the normal turns with a curved outline
        t_ = np.column_stack([-n[:, 1], n[:, 0]])
        jac = -self.k * np.einsum("ni,nj->nij", n, n) + (fn * kappa)[:, None, None] * np.einsum("ni,nj->nij", t_, t_)
        mu = self.model.friction
        if mu > 0.0:
            t = np.column_stack([-n[:, 1], n[:, 0]])
            slip = np.einsum("ni,ni->n", x[nodes] - self.x_n[nodes], t)
            delta = self.model.slip_regularization * self.h
            root = np.sqrt(slip**2 + delta**2)
            phi = slip / root
            dphi = delta**2 / root**3
            force -= (mu * fn * phi)[:, None] * t
            # f_T = -mu f_N phi(s) t, with d f_N/dx = -k n and d s/dx = t
            jac += mu * self.k * phi[:, None, None] * np.einsum("ni,nj->nij", t, n)
            jac -= (mu * fn * dphi)[:, None, None] * np.einsum("ni,nj->nij", t, t)
        dofs = np.column_stack([2 * nodes, 2 * nodes + 1])
        f[dofs.ravel()] = force.ravel()
        rows = np.repeat(dofs, 2, axis=1).ravel()
        cols = np.tile(dofs, (1, 2)).ravel()
        return f, (rows, cols, jac.reshape(-1))

    def restricted(self, particles):
        """The same contact on ``particles`` (candidates) alone: each particle's force depends on its own position only."""
        keep = np.isin(self.nodes, particles)
        return _NodeToSurfaceStep(
            model=self.model,
            tool=self.tool,
            x_n=self.x_n,
            nodes=self.nodes[keep],
            multipliers=self.multipliers[keep],
            stiffness=self.k,
            length=self.h,
            round=self.round,
        )

    def residual_floor(self, length):
        """Round-off in ``k x`` of the stiff penalty: the same 1e-5 margin as for the moduli."""
        return 1e-5 * self.k * length

    def finish(self, x) -> ContactReport:
        """The force report at ``x``; :class:`StepFailed` if the penetration exceeds ``max_penetration * h``."""
        report = super().finish(x)
        limit = self.model.max_penetration * self.h
        if report.penetration > limit:
            deepest = x[np.argmin(self.tool.closest(x).signed_distance)]
            raise StepFailed(
                f"contact penetration {report.penetration:.3g} exceeds strategies.contact.max_penetration "
                f"({limit:.3g}) at ({deepest[0]:.6g}, {deepest[1]:.6g})"
            )
        return report

    def penetration(self, x):
        """Largest penetration ``max(-d)`` of a candidate (0 if none penetrates)."""
        if len(self.nodes) == 0:
            return 0.0
        return float(max(0.0, -self.tool.contact_closest(x[self.nodes])[0].signed_distance.min()))

    def augmented(self, x):
        """Uzawa update ``lambda <- max(0, lambda + k g)``, or ``None`` when penetration is within tolerance."""
        m = self.model
        if m.method != "augmented-lagrangian" or self.round >= m.max_augmentations:
            return None
        if self.penetration(x) <= m.penetration_tolerance * self.h:
            return None
        _, fn, _ = self._normal_force(x)
        return _NodeToSurfaceStep(
            model=m,
            tool=self.tool,
            x_n=self.x_n,
            nodes=self.nodes,
            multipliers=np.maximum(fn, 0.0),
            stiffness=self.k,
            length=self.h,
            round=self.round + 1,
        )
