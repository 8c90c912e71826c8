"""One step's nonlinear problem: formulation system + constraints + external loads."""

import numpy as np
import scipy.sparse as sp

from ..timing import phase
from .assembly import FreeBlock
from .kinematics import det2
from .loads import follower_pressure


class StepProblem:
    """``R(z) = f_int(z) - f_ext(z)`` with prescribed displacement increments.

    ``dead`` is the vector of dead nodal forces at the end of the step;
    ``pressures`` a list of ``(edges, magnitude)`` follower loads acting on
    the deformed configuration ``x_n + du``; ``contact`` a
    :class:`~pfemkit.strategies.ContactStep` (or ``None``) whose forces
    depend on the current positions too; it may raise the residual's
    round-off floor ``force_floor`` (:meth:`~pfemkit.strategies.ContactStep.residual_floor`).
    """

    def __init__(self, system, x_n, fixed_dofs, fixed_values, dead, pressures, length, force_floor, contact=None):
        self.system = system
        self.x_n = x_n
        self.n_u = system.n_u
        self.length = length
        self.force_floor = max(force_floor, contact.residual_floor(length)) if contact is not None else force_floor
        self.fixed = np.asarray(fixed_dofs, dtype=np.int64)
        self.fixed_values = np.asarray(fixed_values, dtype=float)
        mask = np.ones(system.n_dofs, dtype=bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)
        self.dead = dead
        self.pressures = pressures
        self.contact = contact
        self._loads = None
        self._free_block = None

    def start(self, guess):
        """Initial iterate: ``guess`` with the prescribed increments imposed."""
        z = guess.copy()
        z[self.fixed] = self.fixed_values
        return z

    def _external(self, z):
        # residual and jacobian of one iterate share it; compared by value, as callers may
        # modify an iterate in place between the two
        if self._loads is not None and np.array_equal(self._loads[0], z):
            return self._loads[1]
        loads = self._compute_external(z)
        self._loads = (z.copy(), loads)
        return loads

    def _compute_external(self, z):
        n = self.x_n.shape[0]
        f = np.zeros(self.system.n_dofs)
        f[: self.n_u] = self.dead
        triplets = []
        x = self.x_n + z[: self.n_u].reshape(-1, 2)
        if self.contact is not None:
            with phase("contact"):
                fc, t = self.contact.forces(x)
            f[: self.n_u] += fc
            triplets.append(t)
        if self.pressures:
            for edges, magnitude in self.pressures:
                fp, t = follower_pressure(x, edges, magnitude, n)
                f[: self.n_u] += fp
                triplets.append(t)
        return f, triplets

    def evaluate(self, z, tangent=True):
        """Formulation evaluation at ``z`` (external loads are added in :meth:`residual`)."""
        return self.system.evaluate(z, tangent=tangent)

    def inverts(self, z):
        """Whether ``z`` inverts an element (``det F <= 0``): the geometric check alone, no material update."""
        assembler = getattr(self.system, "assembler", None)
        if assembler is None:
            return False
        return bool(np.any(det2(assembler.deformation_gradient(z[: self.n_u])) <= 0.0))

    def residual(self, ev, z):
        """``f_int - f_ext`` at ``z``."""
        f_ext, _ = self._external(z)
        return ev.force - f_ext

    def jacobian(self, ev, z):
        """Tangent of the residual, including the follower-load and contact stiffness."""
        _, triplets = self._external(z)
        K = ev.tangent
        if triplets:  # (timed as assembly by the caller)
            r = np.concatenate([t[0] for t in triplets])
            c = np.concatenate([t[1] for t in triplets])
            v = np.concatenate([t[2] for t in triplets])
            K = K - sp.coo_matrix((v, (r, c)), shape=K.shape).tocsr()
        return K

    def free_jacobian(self, ev, z):
        """``jacobian(ev, z)[free][:, free]`` (CSR), by a gather when the tangent's pattern allows."""
        _, triplets = self._external(z)
        K = ev.tangent.tocsr()
        K.sum_duplicates()  # canonical (sorted) storage, which the gather relies on
        block = self._free_block
        if block is None or not block.matches(K):
            block = FreeBlock(K, self.free)
            self._free_block = block  # the step's pattern: reused by every iteration
        if triplets:
            r = np.concatenate([t[0] for t in triplets])
            c = np.concatenate([t[1] for t in triplets])
            v = np.concatenate([t[2] for t in triplets])
            reduced = block(K, r, c, -v)
        else:
            reduced = block(K)
        if reduced is None:  # an extra entry outside the pattern: the general route
            reduced = self.jacobian(ev, z)[self.free][:, self.free].tocsr()
        return reduced

    def reference(self, ev):
        """Force scale for the residual tolerance."""
        return max(float(np.linalg.norm(ev.force[: self.n_u])), float(np.linalg.norm(self.dead)), self.force_floor)
