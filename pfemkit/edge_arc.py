"""The tool's rounded edge as its circle: the outline contact sees with ``edge_contact = "arc"``.

See :meth:`pfemkit.tool.RigidTool.smooth_closest` for what is measured and why.
"""

import numpy as np


def arc_closest(tool, points):
    """``(closest, curvature)`` of ``points (n, 2)`` on ``tool``'s outline with the edge's chords replaced by its arc."""
    from .tool import Closest

    p = np.asarray(points, dtype=float)
    curvature = np.zeros(len(p))
    if tool.edge_arc is None:
        near = tool.closest(p)
    else:
        centre, radius, first, last = tool.edge_arc
        rel = p - centre
        rho = np.linalg.norm(rel, axis=1)
        a, b = tool.vertices[first] - centre, tool.vertices[last] - centre
        in_sector = (a[0] * rel[:, 1] - a[1] * rel[:, 0] >= 0.0) & (rel[:, 0] * b[1] - rel[:, 1] * b[0] >= 0.0)
        inside = tool.contains(p) | (in_sector & (rho < radius))
        segments = np.arange(len(tool.vertices))
        others = segments[(segments < first) | (segments >= last)]  # all but the edge's chords
        near = tool.closest_on_segments(p, others, inside)
        arc_distance = np.where(in_sector, np.abs(rho - radius), np.inf)
        on_arc = arc_distance < np.abs(near.signed_distance)
        if np.any(on_arc):
            n = rel[on_arc] / rho[on_arc, None]
            distance, point, normal = near.signed_distance.copy(), near.point.copy(), near.normal.copy()
            distance[on_arc] = rho[on_arc] - radius
            point[on_arc] = centre + radius * n
            normal[on_arc] = n
            segment = near.segment.copy()
            segment[on_arc] = tool.closest_on_segments(p[on_arc], segments, inside[on_arc]).segment  # (the polygon's)
            curvature[on_arc] = 1.0 / rho[on_arc]
            near = Closest(distance, point, normal, segment)
    if len(p):
        at_vertex = np.min(np.linalg.norm(near.point[:, None, :] - tool.vertices[None], axis=2), axis=1)
        turning = (at_vertex <= 1e-12 * tool.size) & (near.signed_distance > 0) & (curvature == 0)
        curvature[turning] = 1.0 / near.signed_distance[turning]
    return near, curvature
