"""Node-to-surface contact between boundary particles and the rigid tool.

For a candidate particle at ``x`` with signed distance ``d(x)`` to the tool
outline and outward normal ``n``, the normal force is
``f_N = max(0, lambda + k (-d))`` along ``n``, where ``k = penalty * E``
(a nodal stiffness: ``penalty * E / h`` per unit contact length times the
tributary length ``h``) and ``lambda`` the node's multiplier (zero for pure
penalty). The augmented Lagrangian method repeats the step's Newton solve
with ``lambda <- f_N`` until the largest penetration is below
``penetration_tolerance * h`` or ``max_augmentations`` is reached.

Friction (Coulomb coefficient ``friction``, default 0 as in the paper) is
regularised: with ``s = (x - x_n) . t`` the slip in the step along the
tangent ``t``, the tangential force is ``-friction f_N s / sqrt(s^2 +
delta^2)`` along ``t``, ``delta = slip_regularization * h``. It reaches full
Coulomb sliding once the slip exceeds a few ``delta``; below that it acts as
a stiff viscous stick. The tool is fixed, so the slip is the particle's own
tangential motion.

The force tangent ``df/dx`` is exact for a particle on a face; at a vertex
of the outline the change of normal is neglected.
"""

import numpy as np

from .base import ContactModel, ContactStep
from .options import finite_number, positive_integer


class NodeToSurface(ContactModel):
    """Penalty or augmented-Lagrangian normal contact, optional Coulomb friction (``node-to-surface``).

    Options: ``method`` (``"penalty"`` or ``"augmented-lagrangian"``),
    ``penalty`` (multiple of E, default 10), ``friction`` (default 0),
    ``penetration_tolerance`` (fraction of the spacing, default 0.01),
    ``max_augmentations`` (default 10), ``slip_regularization`` (fraction of
    the spacing, default 1e-3).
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
    ):
        if method not in self.METHODS:
            raise ValueError(f"method must be one of {', '.join(self.METHODS)}, got {method!r}")
        self.method = method
        self.penalty = finite_number("penalty", penalty, gt=0.0)
        self.friction = finite_number("friction", friction, ge=0.0)
        self.penetration_tolerance = finite_number("penetration_tolerance", penetration_tolerance, gt=0.0)
        self.max_augmentations = positive_integer("max_augmentations", max_augmentations, allow_zero=True)
        self.slip_regularization = finite_number("slip_regularization", slip_regularization, gt=0.0)

    def begin_step(self, tool, x_n, candidates, *, spacing, modulus):
        """The contact of one step for the particles ``candidates`` (indices into ``x_n``)."""
        c = np.asarray(candidates, dtype=np.int64)
        return _NodeToSurfaceStep(
            model=self,
            tool=tool,
            x_n=x_n,
            nodes=c,
            multipliers=np.zeros(len(c)),
            stiffness=self.penalty * modulus,
            spacing=spacing,
            round=0,
        )


class _NodeToSurfaceStep(ContactStep):
    def __init__(self, *, model, tool, x_n, nodes, multipliers, stiffness, spacing, round):
        self.model, self.tool, self.x_n, self.nodes = model, tool, x_n, nodes
        self.multipliers, self.k, self.spacing, self.round = multipliers, stiffness, spacing, round
        self.n_dofs = 2 * len(x_n)

    def _normal_force(self, x):
        xc = x[self.nodes]
        near = self.tool.closest(xc)
        fn = self.multipliers + self.k * (-near.signed_distance)
        return near, fn

    def forces(self, x):
        """Forces on the candidates' dofs at positions ``x`` and their ``df/dx`` triplets."""
        f = np.zeros(self.n_dofs)
        if len(self.nodes) == 0:
            return f, (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
        near, fn = self._normal_force(x)
        active = fn > 0.0
        nodes, n, fn = self.nodes[active], near.normal[active], fn[active]
        force = fn[:, None] * n
        # d f / d x = -k n (x) n for the normal part
        jac = -self.k * np.einsum("ni,nj->nij", n, n)
        mu = self.model.friction
        if mu > 0.0:
            t = np.column_stack([-n[:, 1], n[:, 0]])
            slip = np.einsum("ni,ni->n", x[nodes] - self.x_n[nodes], t)
            delta = self.model.slip_regularization * self.spacing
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

    @property
    def stiffness(self):
        """The nodal penalty stiffness ``k``."""
        return self.k

    def penetration(self, x):
        """Largest penetration ``max(-d)`` of a candidate (0 if none penetrates)."""
        if len(self.nodes) == 0:
            return 0.0
        return float(max(0.0, -self.tool.closest(x[self.nodes]).signed_distance.min()))

    def augmented(self, x):
        """Uzawa update ``lambda <- max(0, lambda + k g)``, or ``None`` when penetration is within tolerance."""
        m = self.model
        if m.method != "augmented-lagrangian" or self.round >= m.max_augmentations:
            return None
        if self.penetration(x) <= m.penetration_tolerance * self.spacing:
            return None
        _, fn = self._normal_force(x)
        return _NodeToSurfaceStep(
            model=m,
            tool=self.tool,
            x_n=self.x_n,
            nodes=self.nodes,
            multipliers=np.maximum(fn, 0.0),
            stiffness=self.k,
            spacing=self.spacing,
            round=self.round + 1,
        )
