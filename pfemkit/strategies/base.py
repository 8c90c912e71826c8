"""The four exchangeable steps of the PFEM loop and the data they exchange.

Each interface has one main method. Implementations are classes whose
constructor takes the scene's options as keyword-only arguments and
validates them (raising ``ValueError`` with a message naming the option);
the driver constructs each named strategy once per run. A strategy must
not mutate its arguments: everything it returns is new. Indices refer to
the particle cloud's row order, which never changes during a run (refiners
append, never remove or reorder).
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CloudScale:
    """Length scales of the initial particle cloud, measured once at the first step.

    ``h_min`` is the smallest distance between two particles (alpha-1 keeps
    it for the whole run, paper §2.1); ``spacing`` the mean nearest-neighbour
    distance.
    """

    h_min: float
    spacing: float

    @classmethod
    def of(cls, points):
        """Measure ``points (N, 2)``."""
        from scipy.spatial import cKDTree

        dist, _ = cKDTree(points).query(points, k=2)
        nearest = dist[:, 1]
        return cls(float(nearest.min()), float(nearest.mean()))


@dataclass(frozen=True)
class Shape:
    """What a boundary detector found: the triangles that make up the body.

    ``triangles`` (M, 3) index the particle cloud, counter-clockwise; they
    are a subset of a Delaunay triangulation of the particles. The boundary
    is the set of edges that belong to exactly one of them.
    """

    triangles: np.ndarray

    @property
    def boundary_edges(self):
        """Edges ``(B, 2)`` used by exactly one triangle, oriented as in their triangle."""
        from ..fem.loads import boundary_edges

        return boundary_edges(self.triangles)

    @property
    def boundary_nodes(self):
        """Sorted indices of particles on the boundary."""
        return np.unique(self.boundary_edges)


@dataclass(frozen=True)
class StepMesh:
    """The mesh of one step as the refiner sees it, after the solve.

    ``points_start`` / ``points_end``: all particle positions (N, 2) at the
    start and end of the step. ``triangles`` (M, 3) the step's mesh;
    ``areas_start`` / ``areas_end`` its element areas before and after the
    solve; ``element_state`` (M, 6) the Gauss-point (centroid) material
    state at the end of the step, in :class:`~pfemkit.materials.state.MaterialState`
    column order; ``boundary_nodes`` the mesh's boundary particles;
    ``tool`` the scene's rigid tool (:class:`~pfemkit.tool.RigidTool`), or
    ``None`` without one.
    """

    points_start: np.ndarray
    points_end: np.ndarray
    triangles: np.ndarray
    areas_start: np.ndarray
    areas_end: np.ndarray
    element_state: np.ndarray
    boundary_nodes: np.ndarray
    scale: CloudScale
    tool: object = None


class BoundaryDetector(ABC):
    """Finds the body's shape in a particle cloud (step 1 of the loop).

    Contract: :meth:`detect` receives the current positions ``(N, 2)`` and
    the initial cloud's :class:`CloudScale`; it returns a :class:`Shape`.
    Particles outside every triangle of the shape are *free*: the driver
    counts them and keeps them. It must not modify ``points``.
    """

    @abstractmethod
    def detect(self, points, scale):
        """Return the :class:`Shape` of the cloud ``points``."""


class Remesher(ABC):
    """Builds the finite-element mesh of the detected shape (step 2).

    Contract: :meth:`remesh` receives the positions ``(N, 2)`` and the
    :class:`Shape`; it returns triangles ``(M, 3)`` (counter-clockwise,
    indices into ``points``) that cover the shape and use only existing
    particles as nodes. It must not modify its arguments.
    """

    @abstractmethod
    def remesh(self, points, shape):
        """Return the mesh triangles of ``shape``."""


class Refiner(ABC):
    """Adapts the particle cloud after a step (step 7): inserts or relocates particles.

    Contract: :meth:`refine` receives the updated
    :class:`~pfemkit.particles.Particles` and the step's :class:`StepMesh`
    and returns a new cloud whose first ``N``
    rows are the old particles, in order, with their ids (positions may
    move; state is carried by the particle), followed by any inserted
    particles with fresh ids (see :meth:`~pfemkit.particles.Particles.appended`).
    It must not remove particles or modify its arguments.
    """

    @abstractmethod
    def refine(self, particles, mesh):
        """Return the new cloud (the driver counts inserted and relocated particles)."""


class ContactModel(ABC):
    """Contact between the workpiece's boundary particles and a rigid tool (inside step 4).

    Contract: :meth:`begin_step` receives the tool, the positions at the
    start of the step ``x_n (n, 2)`` of the solve's particles, the indices of
    the candidate (boundary) particles among them, the particle ``spacing``
    and the material's Young's ``modulus`` (the scales of gaps and stiffness); it
    returns a :class:`ContactStep`, which the Newton solver queries for forces
    and tangents. It must not modify its arguments.
    """

    @abstractmethod
    def begin_step(self, tool, x_n, candidates, *, spacing, modulus):
        """Return the :class:`ContactStep` for one (sub)step."""


class ContactStep(ABC):
    """Contact forces of one step as a function of the current positions."""

    @abstractmethod
    def forces(self, x):
        """``(f, (rows, cols, values))``: forces on the workpiece dofs ``(2n,)`` and ``df/dx`` triplets."""

    def augmented(self, x):
        """A new :class:`ContactStep` with updated multipliers, or ``None`` when satisfied.

        Called after Newton converged; penalty contact is always satisfied.
        """
        return None

    def penetration(self, x):
        """Largest penetration of a candidate into the tool at ``x``."""
        return 0.0

    @property
    def stiffness(self):
        """Largest contact stiffness (force per length), which sets the round-off floor of the residual."""
        return 0.0
