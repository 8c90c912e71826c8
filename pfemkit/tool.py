"""The rigid cutting tool: a fixed convex polygon with a rounded cutting edge.

Geometry (angles in degrees, lengths in the scene's unit). The material
arrives from the left (-x) and the chip flows up the rake face. From the
sharp tip ``P`` the rake face leaves along ``(sin g, cos g)`` (``g`` the
rake angle: positive leans the face away from the chip) and the flank face
along ``(cos c, sin c)`` (``c`` the clearance angle). The wedge angle is
``90 - g - c`` and must be positive. An edge radius ``r > 0`` replaces the
tip by a circular arc tangent to both faces, discretised into
``arc_segments`` straight pieces (plus a vertex at the arc's lowest point). The tool is placed by its *lowest point*:
at height ``top - depth_of_cut`` (``top`` the workpiece's highest initial
particle) and at abscissa ``edge_x``. ``height`` is the length of the rake
face above the lowest point and ``flank_length`` that of the flank.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mesh.clipping import area_inside_convex
from .mesh.quality import barycentric


@dataclass(frozen=True)
class Closest:
    """Closest points on the tool outline of a set of query points."""

    signed_distance: np.ndarray  # > 0 outside the tool, < 0 inside
    point: np.ndarray  # (n, 2)
    normal: np.ndarray  # (n, 2), unit, pointing out of the tool
    segment: np.ndarray | None = None  # (n,) the outline segment ``i`` (vertex i to i + 1) of the closest point


class RigidTool:
    """A fixed convex polygon (counter-clockwise ``vertices (V, 2)``)."""

    EDGE_CONTACTS = ("chords", "arc")
    BAD_ELEMENTS = ("drop", "move")  # the paper's deletion; deletion with the free node moved onto the tool

    def __init__(
        self, vertices, *, rake_angle, clearance_angle, edge_radius, depth_of_cut, edge_arc=None, edge_contact="chords",
        bad_elements="drop",
    ):  # fmt: skip
        v = np.asarray(vertices, dtype=float)
        # (centre (2,), radius, first vertex, last vertex) of the rounded edge in the outline, or None
        self.edge_arc = edge_arc
        if edge_contact not in self.EDGE_CONTACTS:
            raise ValueError(f"edge_contact must be one of {', '.join(self.EDGE_CONTACTS)}, got {edge_contact!r}")
        self.edge_contact = edge_contact
        if bad_elements not in self.BAD_ELEMENTS:
            raise ValueError(f"bad_elements must be one of {', '.join(self.BAD_ELEMENTS)}, got {bad_elements!r}")
        self.bad_elements = bad_elements
        self.vertices = v
        self.rake_angle = rake_angle
        self.clearance_angle = clearance_angle
        self.edge_radius = edge_radius
        self.depth_of_cut = depth_of_cut
        self._a = v
        self._d = np.roll(v, -1, axis=0) - v
        length = np.linalg.norm(self._d, axis=1)
        if np.any(length <= 0):
            raise ValueError("tool outline has a zero-length edge")
        self._normal = np.column_stack([self._d[:, 1], -self._d[:, 0]]) / length[:, None]
        self._length2 = self._d[:, 0] * self._d[:, 0] + self._d[:, 1] * self._d[:, 1]
        self._size = float(np.linalg.norm(np.ptp(v, axis=0)))
        cross = self._d[:, 0] * np.roll(self._d, -1, axis=0)[:, 1] - self._d[:, 1] * np.roll(self._d, -1, axis=0)[:, 0]
        if np.any(cross < -1e-12 * length.max() ** 2):
            raise ValueError("tool outline is not convex and counter-clockwise")

    @classmethod
    def from_geometry(
        cls,
        *,
        rake_angle,
        clearance_angle,
        edge_radius,
        depth_of_cut,
        edge_x,
        top,
        height,
        flank_length,
        arc_segments=8,
        **options,
    ):
        """Build the tool from its angles, edge radius and placement (see the module docstring).

        ``options`` (``edge_contact``, ``bad_elements``) go to the constructor.
        """
        g, c = math.radians(rake_angle), math.radians(clearance_angle)
        wedge = math.pi / 2 - g - c
        if wedge <= math.radians(5.0):
            raise ValueError(f"rake {rake_angle:g} + clearance {clearance_angle:g} leave a wedge under 5 degrees")
        d_rake = np.array([math.sin(g), math.cos(g)])
        d_flank = np.array([math.cos(c), math.sin(c)])
        tip = np.zeros(2)
        if edge_radius > 0:
            bis = (d_rake + d_flank) / np.linalg.norm(d_rake + d_flank)
            centre = tip + edge_radius / math.sin(wedge / 2) * bis
            t_r = tip + edge_radius / math.tan(wedge / 2) * d_rake
            t_f = tip + edge_radius / math.tan(wedge / 2) * d_flank
            a0 = math.atan2(*(t_r - centre)[::-1])
            a1 = math.atan2(*(t_f - centre)[::-1])
            while a1 <= a0:
                a1 += 2 * math.pi
            angles = np.linspace(a0, a1, arc_segments + 1)
            if a0 < 1.5 * math.pi < a1:  # the arc's lowest point is a vertex: the tool is placed by it
                angles = np.union1d(angles, [1.5 * math.pi])
            arc = centre + edge_radius * np.column_stack([np.cos(angles), np.sin(angles)])
        else:
            arc = tip[None, :]
        lowest = arc[np.argmin(arc[:, 1])]
        rake_length = (height + (lowest[1] - tip[1])) / math.cos(g)
        tangent = edge_radius / math.tan(wedge / 2)
        if edge_radius > 0 and tangent >= min(rake_length, flank_length):
            raise ValueError(
                f"edge_radius {edge_radius:g} meets the faces {tangent:.3g} from the sharp tip, beyond the rake face "
                f"({rake_length:.3g}) or the flank ({flank_length:.3g}): lower edge_radius or raise height / flank_length"
            )
        rake_top = tip + rake_length * d_rake
        flank_end = tip + flank_length * d_flank
        corner = np.array([max(flank_end[0], rake_top[0]), rake_top[1]])
        outline = [rake_top, *arc, flank_end]
        if np.linalg.norm(corner - flank_end) > 0 and np.linalg.norm(corner - rake_top) > 0:
            outline.append(corner)
        shift = np.array([edge_x, top - depth_of_cut]) - lowest
        vertices = np.array(outline) + shift
        edge_arc = (centre + shift, float(edge_radius), 1, len(arc)) if edge_radius > 0 else None
        return cls(
            vertices,
            rake_angle=rake_angle,
            clearance_angle=clearance_angle,
            edge_radius=edge_radius,
            depth_of_cut=depth_of_cut,
            edge_arc=edge_arc,
            **options,
        )

    @property
    def rake_face(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(segment, base, direction)``: the outline segment of the rake face, its lower end
        (where it meets the edge's arc) and its unit direction up the face, ``(sin g, cos g)``."""
        g = math.radians(self.rake_angle)
        up = np.array([math.sin(g), math.cos(g)])
        length = np.linalg.norm(self._d, axis=1)
        # the rake face runs down the outline (counter-clockwise): the longest segment along -up
        along = -(self._d @ up) / length
        candidates = np.flatnonzero(along > 1.0 - 1e-9)
        k = int(candidates[np.argmax(length[candidates])]) if len(candidates) else int(np.argmax(along))
        return k, self._a[k] + self._d[k], up

    @property
    def lowest_point(self) -> np.ndarray:
        """The tool's lowest point (on the cutting edge)."""
        return self.vertices[np.argmin(self.vertices[:, 1])]

    def closest(self, points: np.ndarray) -> Closest:
        """Signed distance, closest point and outward normal for ``points (n, 2)``."""
        p = np.asarray(points, dtype=float)
        return self.closest_on_segments(p, np.arange(len(self._a)), self.contains(p))

    def closest_on_segments(self, p, segments, inside):
        """:meth:`closest` against the outline segments ``segments`` (indices) only, with ``inside`` (a mask) given."""
        # (a few particles against a dozen segments, many times a Newton iteration: few array operations)
        ax, ay = self._a[segments, 0], self._a[segments, 1]
        dx, dy = self._d[segments, 0], self._d[segments, 1]
        rx, ry = p[:, :1] - ax, p[:, 1:] - ay  # (n, S)
        t = np.clip((rx * dx + ry * dy) / self._length2[segments], 0.0, 1.0)
        fx, fy = ax + t * dx, ay + t * dy  # the feet
        gx, gy = p[:, :1] - fx, p[:, 1:] - fy
        dist = np.sqrt(gx * gx + gy * gy)
        k = np.argmin(dist, axis=1)
        rows = np.arange(len(p))
        t, d = t[rows, k], dist[rows, k]
        foot = np.column_stack([fx[rows, k], fy[rows, k]])
        gap = np.column_stack([gx[rows, k], gy[rows, k]])
        with np.errstate(divide="ignore", invalid="ignore"):
            direction = gap / d[:, None]
        direction = np.where(inside[:, None], -direction, direction)
        # on a face (or exactly on the outline) the face normal is the exact gradient of the distance
        on_face = (t > 0.0) & (t < 1.0) | (d <= 1e-14 * self._size)
        normal = np.where(on_face[:, None], self._normal[segments[k]], direction)
        return Closest(np.where(inside, -d, d), foot, normal, segments[k])

    def contact_closest(self, points: np.ndarray) -> tuple[Closest, np.ndarray]:
        """``(closest, curvature)`` on the outline contact sees: :meth:`smooth_closest` with
        ``edge_contact = "arc"``, the polygon (curvature 0) with ``"chords"``."""
        if self.edge_contact == "arc":
            return self.smooth_closest(points)
        return self.closest(points), np.zeros(len(points))

    def smooth_closest(self, points: np.ndarray) -> tuple[Closest, np.ndarray]:
        """:meth:`closest` with the rounded edge as its true arc, and the outline's curvature there.

        The polygon's chords of the edge's arc give a normal that jumps where
        the closest chord changes, and so a contact force that jumps with it
        inside the tool, where a penalty acts. Here the chords are replaced by
        the circle they approximate: a point seen from the arc's centre within
        the arc's angle is at ``d = |x - c| - r`` along ``n = (x - c) / |x - c|``;
        every other point is measured against the outline's other segments,
        which meet the circle with a common tangent, so distance, normal and
        force are continuous round the edge. ``curvature`` is ``1 / |x - c|`` on
        the arc, ``1 / d`` off a vertex outside (the normal turns about it), 0
        on a flat face; the normal's derivative is ``curvature (1 - n n)``.
        """
        from .edge_arc import arc_closest

        return arc_closest(self, points)

    def pushed_out(self, points: np.ndarray, clearance: float = 0.0) -> np.ndarray:
        """``points`` with those inside the tool moved onto the outline contact sees (plus ``clearance`` outward)."""
        p = np.array(points, dtype=float)
        inside = self.contains(p)
        if self.edge_contact == "arc" and self.edge_arc is not None and len(p):
            # also the slivers between the edge's chords and its arc, which contact sees as inside
            inside |= np.linalg.norm(p - self.edge_arc[0], axis=1) < self.edge_arc[1]
        if np.any(inside):
            near = self.contact_closest(p[inside])[0]
            move = near.signed_distance < 0.0
            rows = np.flatnonzero(inside)[move]
            p[rows] = near.point[move] + clearance * near.normal[move]
        return p

    def held_at_depth(self, points: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """``points`` :meth:`pushed_out`, but those with ``depth > 0`` (mm, one per point) put at that depth.

        A point with ``depth > 0`` goes to ``depth`` under its closest point on
        the outline contact sees, along the outline's normal, wherever it lies
        (inside the tool, shallower or deeper, or outside): the Newton predictor's
        contact that persists at the force it had (:mod:`pfemkit.loop.solve_step`).
        """
        out = self.pushed_out(points)
        depth = np.broadcast_to(np.asarray(depth, dtype=float), (len(out),))
        pressed = np.flatnonzero(depth > 0.0)
        if len(pressed):
            near = self.contact_closest(out[pressed])[0]
            out[pressed] = near.point - depth[pressed, None] * near.normal
        return out

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies strictly inside the tool."""
        p = np.asarray(points, dtype=float)
        side = (p[:, :1] - self._a[:, 0]) * self._normal[:, 0] + (p[:, 1:] - self._a[:, 1]) * self._normal[:, 1]
        return np.all(side < 0.0, axis=1)

    @property
    def size(self) -> float:
        """Diagonal of the tool's bounding box."""
        return self._size

    def area_inside(self, points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        """The area of each triangle that lies inside the tool ``(M,)``: the triangle clipped by the outline."""
        return area_inside_convex(points, triangles, self._a, self._normal)

    def intruded_elements(self, points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        """Mask of the triangles that a vertex of the tool's outline lies strictly inside.

        With every node outside the (convex) tool, this is how the tool pokes
        into an element: its rounded edge, whose arc vertices are the
        outline's, sits inside a triangle whose nodes slide around it.
        """
        hit = np.zeros(len(triangles), dtype=bool)
        if len(triangles) == 0:
            return hit
        p = points[triangles]
        low, high = p.min(axis=1), p.max(axis=1)
        for v in self.vertices:
            near = np.flatnonzero(np.all((low < v) & (v < high), axis=1))
            if len(near) == 0:
                continue
            w = barycentric(p[near], np.broadcast_to(v, (len(near), 2)))  # nan for a degenerate one
            hit[near[np.all(w > 0.0, axis=1)]] = True
        return hit

    def overlapping_elements(self, points: np.ndarray, triangles: np.ndarray, tolerance: float) -> np.ndarray:
        """Mask of the paper's bad elements (§2.2).

        An element is bad when at least two of its nodes lie on the tool
        boundary (within ``tolerance`` of it, or inside) and its centroid
        lies inside the tool.
        """
        used, local = np.unique(triangles.ravel(), return_inverse=True)  # each node's distance once
        on = self.closest(points[used]).signed_distance <= tolerance
        nodes_on = on[local.reshape(triangles.shape)].sum(axis=1)
        return (nodes_on >= 2) & self.contains(points[triangles].mean(axis=1))
