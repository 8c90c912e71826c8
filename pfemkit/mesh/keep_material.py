"""The bad-element rule that keeps the material: move the element's free node onto the tool.

The paper's rule (§2.2) deletes an element that has two nodes on the tool and
its centroid inside it. Under a rounded edge such an element is a sliver
whose third node ``C`` lies just outside the tool, and deleting it deletes
the part of it that lies outside the tool too: material, about ``h^2`` per
event, so an area lost in proportion to the length of cut
(docs/machining.md, "Where the area goes").

Here ``C`` moves onto the tool outline instead: to its closest point there,
``clearance`` outside along the normal (the loop uses 0.01 h, as the
refiner's tool points: a node exactly on a corner of the edge's chords,
where the normal jumps, stopped a perfectly plastic cut).
Let ``A``, ``B`` be the element's nodes on the tool. The elements round
``C`` other than ``ABC`` cover the polygon bounded by their outer chain
and ``A C B``; moving ``C`` to ``C'`` inside ``ABC`` changes their area by
``|ABC| - |ABC'|``, and ``ABC'``, three points on the boundary of a convex
tool, lies inside the tool. So the material outside the tool is kept (up to
the clearance's sliver, ``clearance |AB| / 2``), and
only what lay inside the tool (never material) goes with the deleted
element. A move that would invert or flatten an element round ``C`` is
halved until it does not (and left out after three halvings); prescribed
particles do not move. The particle keeps its state: the move is a remap of
the boundary by less than an element size, like the remeshing itself.

Where all three nodes count as on the tool (within the loop's tolerance,
0.1 of the cloud's mean spacing, which is the size of the elements a size
field puts at the edge), ``C`` is the one farthest outside.
"""

from __future__ import annotations

import logging

import numpy as np

from .topology import signed_areas

log = logging.getLogger(__name__)

MIN_AREA_FRACTION = 0.05  # a moved element keeps at least this share of its area (no slivers)
HALVINGS = 3


def moved_onto_tool(tool, points, triangles, bad, on_tool, fixed, clearance=0.0, distance=None):
    """``(points, moved)``: ``points`` with the free node of each bad element moved onto ``tool``.

    ``triangles`` is the remesh (counter-clockwise), ``bad`` the mask of its
    bad elements, ``on_tool`` the mask of the particles that count as on the
    tool, ``fixed`` that of the particles that must not move; a node goes
    ``clearance`` outside the outline, along its normal. With ``distance``
    (the particles' signed distance to the tool), a bad element whose three
    nodes all count as on the tool has its farthest one moved, if it is more
    than ``clearance`` outside: where the cloud is refined to the tolerance's
    size (the size field at the edge) every bad element is of that kind, and
    the part of it outside the tool is material. Returns a new array and the
    indices of the particles moved.
    """
    x = np.array(points, dtype=float)
    corners = triangles[bad]
    free = corners[~on_tool[corners]]
    if distance is not None and len(corners):
        all_on = on_tool[corners].all(axis=1)
        farthest = corners[all_on, np.argmax(distance[corners[all_on]], axis=1)]
        free = np.concatenate([free, farthest[distance[farthest] > clearance]])
    candidates = np.unique(free)
    candidates = candidates[~fixed[candidates]]
    if len(candidates) == 0:
        return x, candidates
    kept = triangles[~bad]
    near = tool.contact_closest(x[candidates])[0]
    target = near.point + clearance * near.normal
    moved = []
    for node, goal in zip(candidates, target):
        star = kept[np.any(kept == node, axis=1)]
        before = signed_areas(x, star)
        orientation = np.sign(before)  # the remesh's triangles are counter-clockwise; do not rely on it
        start = x[node].copy()
        step = goal - start
        for _ in range(HALVINGS + 1):
            x[node] = start + step
            if np.all(orientation * signed_areas(x, star) > MIN_AREA_FRACTION * np.abs(before)):
                moved.append(node)
                break
            step = 0.5 * step
        else:
            x[node] = start
    if len(moved) < len(candidates):
        log.debug("%d of %d free nodes of bad elements kept in place", len(candidates) - len(moved), len(candidates))
    return x, np.asarray(moved, dtype=np.int64)
