"""Turn the scene's boundary conditions into per-step constraints and loads.

Dirichlet data are prescribed on the total displacement ``u = x - X0`` of
the selected particles, so that the increment of a step is
``u(t_{n+1}) - (x_n - X0)`` and no drift accumulates. Velocities prescribe
``du = v dt`` with the mean amplitude over the step. A degree of freedom
constrained by several boundaries takes the value of the last one; its
reaction is reported for the first one only, so reactions sum correctly.
"""

from dataclasses import dataclass

import numpy as np

from ..fem.loads import dead_traction, edges_within
from ..mesh.topology import boundary_edges


@dataclass(frozen=True)
class _Constraint:
    name: str
    dofs: np.ndarray  # global displacement dofs (2*node + component)
    nodes: np.ndarray
    component: np.ndarray
    kind: str  # "value" | "affine" | "velocity"
    value: np.ndarray  # per dof: value, or the affine row's dot with X0
    amplitude: object


class BoundaryConditions:
    """Constraints, dead loads and follower pressures of a scene on its particles.

    ``X0`` and ``triangles`` describe the particles taking part in the solve.
    When that is a subset of the cloud (PFEM: particles outside every
    element are left out), ``local`` maps each cloud index to its index in
    the subset, or -1; conditions on left-out particles do not apply.
    """

    def __init__(self, scene, X0, triangles, local=None):
        self.scene = scene
        self.n = len(X0)
        self.constraints = []
        self.dead = []
        self.pressures = []
        edges0 = boundary_edges(triangles)
        for b in scene.boundaries:
            amp = b.amplitude or scene.time.amplitude
            nodes = b.nodes if local is None else local[b.nodes][local[b.nodes] >= 0]
            if b.kind in ("displacement", "velocity"):
                for c, comp in enumerate(b.components):
                    if comp.kind == "free":
                        continue
                    if comp.kind == "affine":
                        value = X0[nodes] @ np.asarray(comp.row)
                    else:
                        value = np.full(len(nodes), comp.value)
                    kind = "velocity" if b.kind == "velocity" else comp.kind
                    self.constraints.append(
                        _Constraint(b.name, 2 * nodes + c, nodes, np.full(len(nodes), c), kind, value, amp)
                    )
            elif b.kind == "traction":
                edges = edges_within(edges0, nodes)
                self.dead.append((dead_traction(X0, edges, b.traction, self.n), amp))
            else:
                self.pressures.append((nodes, b.pressure, amp))
        # each constrained dof reports its reaction under the first boundary naming it
        names = self.dirichlet_names
        dofs = [np.zeros(0, dtype=np.int64)] + [c.dofs for c in self.constraints]
        owner = [np.zeros(0, dtype=np.int64)] + [np.full(len(c.dofs), names.index(c.name)) for c in self.constraints]
        self._owner_dofs, first = np.unique(np.concatenate(dofs), return_index=True)
        self._owner = np.concatenate(owner)[first]

    @property
    def dirichlet_names(self):
        """Names of boundaries that prescribe motion (one reaction each)."""
        return [b.name for b in self.scene.boundaries if b.is_dirichlet]

    def prescribed(self, t0, t1, x_n, X0):
        """``(dofs, increments)`` of the displacement unknowns over ``[t0, t1]``."""
        values = {}
        u_n = (x_n - X0).ravel()
        for con in self.constraints:
            if con.kind == "velocity":
                inc = con.value * (t1 - t0) * 0.5 * (con.amplitude(t0) + con.amplitude(t1))
            else:
                inc = con.amplitude(t1) * con.value - u_n[con.dofs]
            values.update(zip(con.dofs.tolist(), inc.tolist()))
        dofs = np.fromiter(values.keys(), dtype=np.int64, count=len(values))
        return dofs, np.fromiter(values.values(), dtype=float, count=len(values))

    def dead_load(self, t):
        """Dead nodal forces at time ``t``."""
        f = np.zeros(2 * self.n)
        for vec, amp in self.dead:
            f += amp(t) * vec
        return f

    def follower_loads(self, t, triangles):
        """``[(edges, pressure)]`` on the current mesh's boundary at time ``t``."""
        if not self.pressures:
            return []
        edges = boundary_edges(triangles)
        return [(edges_within(edges, nodes), p * amp(t)) for nodes, p, amp in self.pressures]

    def reactions(self, residual_u):
        """Total reaction ``(Rx, Ry)`` per Dirichlet boundary from ``f_int - f_ext``."""
        totals = np.zeros((len(self.dirichlet_names), 2))
        np.add.at(totals, (self._owner, self._owner_dofs % 2), residual_u[self._owner_dofs])
        return {name: totals[i] for i, name in enumerate(self.dirichlet_names)}
