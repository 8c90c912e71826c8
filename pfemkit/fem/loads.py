"""External loads on the particle boundary: dead tractions and follower pressure."""

import numpy as np


def edges_within(edges, nodes):
    """Edges whose two end particles both belong to ``nodes``."""
    inside = np.zeros(edges.max(initial=0) + 1 if len(edges) else 0, dtype=bool)
    inside[nodes[nodes < len(inside)]] = True
    return edges[inside[edges[:, 0]] & inside[edges[:, 1]]]


def dead_traction(points, edges, traction, n_nodes):
    """Lumped nodal forces ``(2 n_nodes,)`` of a traction (force per length) on ``edges``."""
    f = np.zeros(2 * n_nodes)
    length = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
    for end in (0, 1):
        for c in (0, 1):
            np.add.at(f, 2 * edges[:, end] + c, 0.5 * length * traction[c])
    return f


def follower_pressure(x, edges, pressure, n_nodes):
    """Nodal forces of a normal pressure on the current boundary and their derivative.

    Returns ``(f (2N,), (rows, cols, vals))`` where the triplets give
    ``d f / d x``. Positive pressure pushes into the material.
    """
    a, b = edges[:, 0], edges[:, 1]
    d = x[b] - x[a]
    f = np.zeros(2 * n_nodes)
    # each end gets half of -p * (dy, -dx)
    for node in (a, b):
        np.add.at(f, 2 * node, -0.5 * pressure * d[:, 1])
        np.add.at(f, 2 * node + 1, 0.5 * pressure * d[:, 0])
    rows, cols, vals = [], [], []
    h = 0.5 * pressure
    for node in (a, b):
        # d f_x / d y_b = -h, d f_x / d y_a = +h, d f_y / d x_b = +h, d f_y / d x_a = -h
        rows += [2 * node, 2 * node, 2 * node + 1, 2 * node + 1]
        cols += [2 * b + 1, 2 * a + 1, 2 * b, 2 * a]
        vals += [np.full(len(a), -h), np.full(len(a), h), np.full(len(a), h), np.full(len(a), -h)]
    return f, (np.concatenate(rows), np.concatenate(cols), np.concatenate(vals))
