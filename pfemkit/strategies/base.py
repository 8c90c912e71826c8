"""The four exchangeable steps of the PFEM loop and the data they exchange.

Each interface has one main method. Implementations are classes whose
constructor takes the scene's options as keyword-only arguments and
validates them (raising ``ValueError`` with a message naming the option);
the loop builds each named strategy once per run (:func:`pfemkit.plugins.build`). A strategy must
not mutate its arguments: everything it returns is new. Indices refer to
the particle cloud's row order. The initial cloud's rows never change
during a run: refiners append, and may remove only particles they
inserted (:meth:`Refiner.coarsen`), so the scene's boundaries and probes
keep their particles.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..mesh.topology import boundary_edges

if TYPE_CHECKING:  # the interfaces name the cloud; nothing here imports it at run time
    from ..particles import Particles


@dataclass(frozen=True)
class CloudScale:
    """Length scales of the initial particle cloud, measured once at the first step.

    ``h_min`` is the smallest distance between two particles (alpha-1 keeps
    it for the whole run, paper §2.1); ``h_mean`` the mean nearest-neighbour
    distance, the length every tolerance of the loop is a fraction of.
    """

    h_min: float
    h_mean: float

    @classmethod
    def of(cls, points: np.ndarray) -> CloudScale:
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
    def boundary_edges(self) -> np.ndarray:
        """Edges ``(B, 2)`` used by exactly one triangle, oriented as in their triangle."""
        return boundary_edges(self.triangles)

    @property
    def boundary_nodes(self) -> np.ndarray:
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
    tool: Any = None


@dataclass(frozen=True)
class CloudMesh:
    """The previous step's mesh at the particles' positions, as :meth:`Refiner.coarsen` sees it.

    ``points`` (N, 2) the positions, ``triangles`` (M, 3) the mesh,
    ``boundary_nodes`` its boundary particles, ``n_initial`` the size of the
    initial cloud (its rows are never removed), ``tool`` the scene's tool or
    ``None``.
    """

    points: np.ndarray
    triangles: np.ndarray
    boundary_nodes: np.ndarray
    scale: CloudScale
    n_initial: int
    tool: Any = None


class BoundaryDetector(ABC):
    """Finds the body's shape in a particle cloud (step 1 of the loop).

    Contract: :meth:`detect` receives the current positions ``(N, 2)`` and
    the initial cloud's :class:`CloudScale`; it returns a :class:`Shape`.
    Particles outside every triangle of the shape are *free*: the driver
    counts them and keeps them. It must not modify ``points``.

    A detector whose ``keep_body`` attribute is true is also given ``body``:
    the previous step's mesh at the particles' current positions, a pair
    ``(points, triangles)`` whose nodes may differ from ``points`` (in the
    first step the scene's initial mesh). Others are called with the two
    arguments alone.
    """

    keep_body = False

    @abstractmethod
    def detect(self, points: np.ndarray, scale: CloudScale) -> Shape:
        """Return the :class:`Shape` of the cloud ``points``."""


class Remesher(ABC):
    """Builds the finite-element mesh of the detected shape (step 2).

    Contract: :meth:`remesh` receives the positions ``(N, 2)`` and the
    :class:`Shape`; it returns triangles ``(M, 3)`` (counter-clockwise,
    indices into ``points``) that cover the shape and use only existing
    particles as nodes. It must not modify its arguments.
    """

    #: True when the mesh always covers exactly the shape's own triangles (its diagonals may differ),
    #: so that a caller who needs only the meshed area may measure the shape instead of remeshing it
    covers_the_shape: bool = False

    @abstractmethod
    def remesh(self, points: np.ndarray, shape: Shape) -> np.ndarray:
        """Return the mesh triangles of ``shape``."""


class Refiner(ABC):
    """Adapts the particle cloud after a step (step 7): inserts or relocates particles.

    Contract: :meth:`refine` receives the updated
    :class:`~pfemkit.particles.Particles` and the step's :class:`StepMesh`
    and returns a new cloud whose first ``N``
    rows are the old particles, in order, with their ids (positions may
    move; state is carried by the particle), followed by any inserted
    particles with fresh ids (see :meth:`~pfemkit.particles.Particles.appended`).
    :meth:`refine` must not remove particles (:meth:`coarsen` may) or modify
    its arguments.
    """

    @abstractmethod
    def refine(self, particles: Particles, mesh: StepMesh) -> Particles:
        """Return the new cloud (the driver counts inserted and relocated particles)."""

    def coarsen(self, particles: Particles, mesh: CloudMesh) -> Particles:
        """Return the cloud without the inserted particles this refiner no longer needs (default: all kept).

        Called at the start of a step, before the boundary detection, with
        the previous step's mesh. Contract: the first ``mesh.n_initial``
        rows are kept, the others returned in order or left out
        (:meth:`~pfemkit.particles.Particles.without`); nothing is added.
        The loop puts back a removal on or next to the outline that would open
        the body (:func:`pfemkit.loop.refine_step.coarsen`).
        """
        return particles


@dataclass(frozen=True)
class ContactReport:
    """The converged contact of a step, as the history records it."""

    tool_force: np.ndarray  # (2,) the force the workpiece exerts on the tool
    n_active: int  # particles carrying a contact force
    penetration: float  # largest penetration of a particle into the tool
    particle_forces: np.ndarray | None = None  # (n, 2) the tool's force on each particle of the step


class ContactModel(ABC):
    """Contact between the workpiece's boundary particles and a rigid tool (inside step 4).

    The model owns all of contact: which particles can touch the tool in a
    step (the broad phase), the forces and their tangent, repeated solves
    (e.g. augmented-Lagrangian updates), its share of the residual's
    round-off floor, the penetration check and the force on the tool.

    Contract: :meth:`begin_step` receives the tool, the positions at the
    start of the step ``x_n (n, 2)`` of the solve's particles, the indices of
    the mesh's boundary particles among them, ``motion`` (the largest
    displacement the step can impose or continue, a length), the initial
    cloud's :class:`CloudScale` and the material's Young's ``modulus`` (the
    scales of gaps and stiffness); it returns a :class:`ContactStep`, which
    the Newton solver queries for forces and tangents. It must not modify
    its arguments.
    """

    @abstractmethod
    def begin_step(
        self,
        tool: Any,
        x_n: np.ndarray,
        boundary_nodes: np.ndarray,
        *,
        motion: float,
        scale: CloudScale,
        modulus: float,
    ) -> ContactStep:
        """Return the :class:`ContactStep` for one (sub)step."""


class ContactStep(ABC):
    """Contact forces of one step as a function of the current positions.

    ``candidates`` (optional): indices of the step's particles that can carry
    a contact force in it. When a step provides them, Newton solves the
    contact exactly on the linearised body in each correction
    (:mod:`pfemkit.fem.contact_direction`); ``None`` (the default) gives the
    plain linearised correction.
    """

    candidates: np.ndarray | None = None

    @abstractmethod
    def forces(self, x: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """``(f, (rows, cols, values))``: forces on the workpiece dofs ``(2n,)`` and ``df/dx`` triplets."""

    def restricted(self, particles: np.ndarray) -> ContactStep:
        """This contact on the ``particles`` (some of :attr:`candidates`) alone, for the exact correction's small system.

        Its forces must equal this step's at those particles' dofs whatever the
        others' positions, so only a contact whose particles do not interact may
        return less than ``self`` (the default, always correct).
        """
        return self

    def augmented(self, x: np.ndarray) -> ContactStep | None:
        """A new :class:`ContactStep` with updated multipliers, or ``None`` when satisfied.

        Called after Newton converged; penalty contact is always satisfied.
        """
        return None

    def penetration(self, x: np.ndarray) -> float:
        """Largest penetration of a particle into the tool at ``x``."""
        return 0.0

    def residual_floor(self, length: float) -> float:
        """This contact's share of the residual's round-off floor for a body of size ``length`` (a force)."""
        return 0.0

    def converge(self, solve: Callable[[ContactStep, Any], tuple[Any, np.ndarray]]) -> tuple[ContactStep, list]:
        """Solve the step until the contact is satisfied; return the last contact and every round's result.

        ``solve(contact, previous) -> (result, x)`` runs Newton with
        ``contact``, starting from the previous round's result (``None`` in
        the first round: the solver's own predictor), and returns its result
        and the converged positions. Each round after the first follows
        :meth:`augmented`.
        """
        contact, results = self, []
        while True:
            result, x = solve(contact, results[-1] if results else None)
            results.append(result)
            following = contact.augmented(x)
            if following is None:
                return contact, results
            contact = following

    def finish(self, x: np.ndarray) -> ContactReport:
        """The converged contact at ``x``; raise :class:`~pfemkit.errors.StepFailed` if it is not acceptable."""
        f = self.forces(x)[0].reshape(-1, 2)
        return ContactReport(
            tool_force=-f.sum(axis=0),
            n_active=int(np.count_nonzero(np.any(f != 0.0, axis=1))),
            penetration=self.penetration(x),
            particle_forces=f,
        )
