"""A contact model that lives outside pfemkit: penalty contact against the tool polygon, written anew.

It shares no code with pfemkit's ``node-to-surface``: its own closest
points on the tool outline (segment projection over every edge, inside
when left of every edge of the convex, counter-clockwise polygon), no broad
phase (every boundary particle is a candidate), and the normal penalty
``f = k max(0, -d) n`` with ``k = penalty * E`` and ``df/dx = -k n (x) n``.
It also owns its share of the residual floor and its penetration check,
as a ContactModel must. The test registers it through the entry-point group
``pfemkit.contact_models`` of a distribution of its own.
"""

import numpy as np

from pfemkit.errors import StepFailed
from pfemkit.options import finite_number
from pfemkit.strategies import ContactModel, ContactStep


def closest_on_polygon(vertices, points):
    """``(signed distance, closest point, outward unit normal)`` of ``points`` to a convex CCW polygon."""
    a = vertices
    d = np.roll(vertices, -1, axis=0) - a
    rel = points[:, None, :] - a[None, :, :]  # (n, V, 2)
    t = np.clip(np.einsum("nvi,vi->nv", rel, d) / np.einsum("vi,vi->v", d, d), 0.0, 1.0)
    foot = a[None] + t[..., None] * d[None]
    gap = np.linalg.norm(points[:, None, :] - foot, axis=2)
    nearest = np.argmin(gap, axis=1)
    rows = np.arange(len(points))
    point = foot[rows, nearest]
    cross = d[None, :, 0] * rel[..., 1] - d[None, :, 1] * rel[..., 0]
    inside = np.all(cross > 0.0, axis=1)
    distance = np.where(inside, -gap[rows, nearest], gap[rows, nearest])
    edge = d[nearest]
    face_normal = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.linalg.norm(edge, axis=1)[:, None]
    away = points - point
    length = np.linalg.norm(away, axis=1)
    use_face = inside | (length < 1e-14)
    normal = np.where(use_face[:, None], face_normal, away / np.where(use_face, 1.0, length)[:, None])
    return distance, point, normal


class WallPenalty(ContactModel):
    """Normal penalty contact with a rigid polygon (``wall-penalty``): options ``penalty`` (x E), ``max_penetration``."""

    def __init__(self, *, penalty=10.0, max_penetration=0.25):
        self.penalty = finite_number("penalty", penalty, gt=0.0)
        self.max_penetration = finite_number("max_penetration", max_penetration, gt=0.0)

    def begin_step(self, tool, x_n, boundary_nodes, *, motion, scale, modulus):
        return WallStep(tool.vertices, np.asarray(boundary_nodes), 2 * len(x_n), self.penalty * modulus,
                        self.max_penetration * scale.h_mean)  # fmt: skip


class WallStep(ContactStep):
    """The contact of one step."""

    def __init__(self, vertices, nodes, n_dofs, k, limit):
        self.vertices, self.nodes, self.n_dofs, self.k, self.limit = vertices, nodes, n_dofs, k, limit

    def forces(self, x):
        f = np.zeros(self.n_dofs)
        distance, _, normal = closest_on_polygon(self.vertices, x[self.nodes])
        active = distance < 0.0
        nodes, n = self.nodes[active], normal[active]
        f_node = (self.k * -distance[active])[:, None] * n
        dofs = np.column_stack([2 * nodes, 2 * nodes + 1])
        f[dofs.ravel()] = f_node.ravel()
        jac = -self.k * np.einsum("ni,nj->nij", n, n)
        return f, (np.repeat(dofs, 2, axis=1).ravel(), np.tile(dofs, (1, 2)).ravel(), jac.reshape(-1))

    def penetration(self, x):
        distance = closest_on_polygon(self.vertices, x[self.nodes])[0]
        return float(max(0.0, -distance.min(initial=0.0)))

    def residual_floor(self, length):
        return 1e-5 * self.k * length

    def finish(self, x):
        report = super().finish(x)
        if report.penetration > self.limit:
            raise StepFailed(f"wall-penalty: penetration {report.penetration:.3g} beyond {self.limit:.3g}")
        return report
