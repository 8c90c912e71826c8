"""Alpha shape 2 (paper §2.1, eq. 1): a local distortion index per element.

Triangulate the particles (Delaunay), then for every element ``e`` let
``h_e`` be its shortest edge and ``r_e`` its circumradius; for every
particle ``n`` let ``h_n`` be the mean ``h_e`` of the elements around it;
``h_ave`` is the mean ``h_n`` over the three particles of ``e``. The
element is dropped when ``alpha_e = r_e / h_ave > alpha``. The measure is
local, so the cloud need not stay uniform. All Delaunay elements, the
ones later dropped included, enter ``h_n``, as in the paper.
"""

import numpy as np

from ..options import boolean, finite_number
from .base import BoundaryDetector, Shape
from .cavities import enclosed_cavities
from .delaunay import circumradii, delaunay, shortest_edges
from .keep_body import with_body


def distortion_indices(points, triangles):
    """``alpha_e = r_e / h_ave`` of every triangle (eq. 1)."""
    h_e = shortest_edges(points, triangles)
    n = len(points)
    total = np.bincount(triangles.ravel(), weights=np.repeat(h_e, 3), minlength=n)
    count = np.bincount(triangles.ravel(), minlength=n)
    h_n = total / np.maximum(count, 1)  # a particle in no triangle (a duplicate) is never read
    # h_ave > 0: a Delaunay triangle of distinct particles has no zero edge
    return circumradii(points, triangles) / h_n[triangles].mean(axis=1)


class AlphaShape2(BoundaryDetector):
    """Drop Delaunay elements with ``alpha_e > alpha`` (registered as ``alpha-2``).

    ``alpha`` default 1.3: a right isosceles element of a square grid has
    ``alpha_e = 0.71``, an equilateral one 0.58; slivers on a concave
    boundary or across a gap have several.

    ``fill_cavities`` (default 0, the paper's detection): keep the dropped
    elements of every cavity that kept elements enclose on all sides, when
    its area is at most ``fill_cavities`` times ``scale.h_mean`` squared
    (:mod:`pfemkit.strategies.cavities`). ``keep_body`` (default false):
    also keep the dropped elements that lie in the previous step's body
    (:mod:`pfemkit.strategies.keep_body`). Both are extensions, not in the paper.
    """

    def __init__(self, *, alpha=1.3, fill_cavities=0.0, keep_body=False):
        self.alpha = finite_number("alpha", alpha, gt=0.0)
        self.fill_cavities = finite_number("fill_cavities", fill_cavities, ge=0.0)
        self.keep_body = boolean("keep_body", keep_body)

    def detect(self, points, scale, body=None):
        """Shape of ``points``; ``scale.h_mean`` only sizes the cavities filled (the index is local).

        ``body``: the previous step's mesh ``(points, triangles)``, read with ``keep_body``.
        """
        tris = delaunay(points)
        keep = distortion_indices(points, tris) <= self.alpha
        if self.fill_cavities > 0.0:
            keep |= enclosed_cavities(points, tris, keep, max_area=self.fill_cavities * scale.h_mean**2)
        if self.keep_body:
            keep = with_body(points, tris, keep, body)
        return Shape(tris[keep])
