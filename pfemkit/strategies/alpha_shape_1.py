"""Alpha shape 1 (paper §2.1): circles of radius ``alpha * h_min``.

The paper: two particles form a boundary segment when a circle of radius
``R = alpha h_min`` through both is empty. As in the PFEM literature the
body those segments enclose is taken as the union of the Delaunay triangles
whose (empty) circumcircle has radius at most ``R``, the alpha complex;
pairs that pass the circle test but bound no such triangle enclose no
material and are not part of the shape. ``h_min`` is the smallest particle distance of the *initial*
cloud, measured once at the first step and kept (paper §2.1, after the
PFEM literature), because particles that come close during cutting would
otherwise drive it to zero.
"""

from ..options import boolean, finite_number
from .base import BoundaryDetector, Shape
from .cavities import enclosed_cavities
from .delaunay import circumradii, delaunay
from .keep_body import with_body


class AlphaShape1(BoundaryDetector):
    """Keep the Delaunay triangles with circumradius ``<= alpha * h_min`` (registered as ``alpha-1``).

    ``alpha``: the paper's 1.1 to 1.5 for uniform clouds; default 1.3.
    ``fill_cavities``, ``keep_body``: as for ``alpha-2`` (default 0 and
    false, the paper's detection).
    """

    def __init__(self, *, alpha=1.3, fill_cavities=0.0, keep_body=False):
        self.alpha = finite_number("alpha", alpha, gt=0.0)
        self.fill_cavities = finite_number("fill_cavities", fill_cavities, ge=0.0)
        self.keep_body = boolean("keep_body", keep_body)

    def detect(self, points, scale, body=None):
        """Shape of ``points`` with the first step's ``scale.h_min`` (``body``: see :class:`BoundaryDetector`)."""
        tris = delaunay(points)
        keep = circumradii(points, tris) <= self.alpha * scale.h_min
        if self.fill_cavities > 0.0:
            keep |= enclosed_cavities(points, tris, keep, max_area=self.fill_cavities * scale.h_mean**2)
        if self.keep_body:
            keep = with_body(points, tris, keep, body)
        return Shape(tris[keep])
