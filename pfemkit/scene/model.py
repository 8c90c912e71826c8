"""The validated scene: immutable objects built by :func:`pfemkit.scene.load_scene`."""

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..geometry import distance_to_segment
from ..plugins import PartSpec
from ..tool import RigidTool


@dataclass(frozen=True)
class Amplitude:
    """Piecewise-linear load factor ``a(t)``; the default ramps from 0 at t=0 to 1 at t_end."""

    times: tuple
    values: tuple

    def __call__(self, t):
        return float(np.interp(t, self.times, self.values))


@dataclass(frozen=True)
class Selector:
    """Which particles a boundary condition acts on, judged on the initial positions."""

    kind: str  # "x" | "y" | "box" | "circle" | "segment"
    params: tuple
    tolerance: float

    def mask(self, points):
        """Boolean mask over ``points`` ``(n, 2)``."""
        x, y, tol = points[:, 0], points[:, 1], self.tolerance
        p = self.params
        if self.kind == "x":
            return np.abs(x - p[0]) <= tol
        if self.kind == "y":
            return np.abs(y - p[0]) <= tol
        if self.kind == "box":
            x0, y0, x1, y1 = p
            return (x >= x0 - tol) & (x <= x1 + tol) & (y >= y0 - tol) & (y <= y1 + tol)
        if self.kind == "circle":
            cx, cy, r = p
            return np.hypot(x - cx, y - cy) <= r + tol
        if self.kind == "segment":
            return distance_to_segment(points, p[0], p[1]) <= tol
        raise AssertionError(self.kind)


@dataclass(frozen=True)
class Component:
    """One prescribed component: a number, ``free``, or an affine map row ``u_i = A_i . X``."""

    kind: str  # "value" | "free" | "affine"
    value: float = 0.0
    row: tuple = (0.0, 0.0)


@dataclass(frozen=True)
class Boundary:
    """A named boundary condition on the particles picked by ``selector``.

    ``kind`` is ``displacement`` or ``velocity`` (Dirichlet, per component),
    ``traction`` (dead force per unit length on the initial boundary) or
    ``pressure`` (follower normal pressure on the current boundary).
    """

    name: str
    selector: Selector
    kind: str
    components: tuple = ()
    traction: tuple = (0.0, 0.0)
    pressure: float = 0.0
    amplitude: Amplitude | None = None
    nodes: np.ndarray = field(default=None, compare=False, repr=False)

    @property
    def is_dirichlet(self):
        """Whether the condition prescribes motion (and so has a reaction)."""
        return self.kind in ("displacement", "velocity")


@dataclass(frozen=True)
class Probe:
    """A tracked material point; pfemkit follows the particle nearest to ``point``."""

    name: str
    point: tuple
    particle: int


@dataclass(frozen=True)
class Domain:
    """The initial particle cloud and mesh, plus what produced them."""

    points: np.ndarray
    triangles: np.ndarray
    spacing: float
    source: str

    @property
    def size(self):
        """Diagonal of the bounding box (the length scale of tolerances)."""
        return float(np.linalg.norm(self.points.max(axis=0) - self.points.min(axis=0)))


class StepControl(str, Enum):
    """How the step length is chosen (``[time] control``)."""

    FIXED = "fixed"
    """Every step is ``t_end / steps`` long."""
    ADAPTIVE = "adaptive"
    """From ``t_end / steps``, longer after easy steps, up to ``max_dt`` (:mod:`pfemkit.loop.step_control`)."""


@dataclass(frozen=True)
class TimeSpec:
    """Step count, end time, global load amplitude and the step control.

    With :attr:`StepControl.ADAPTIVE`, ``t_end / steps`` is the shortest
    step and the first one, ``max_dt`` the longest, and a step of at most
    ``easy_iterations`` Newton iterations lets the next one grow.
    """

    steps: int
    t_end: float
    amplitude: Amplitude
    control: StepControl = StepControl.FIXED
    max_dt: float | None = None
    easy_iterations: int = 4

    def describe(self) -> str:
        """The steps in words, for the command line: ``"145 steps"``, or the adaptive range."""
        if self.control is StepControl.FIXED:
            return f"{self.steps} steps"
        return f"adaptive steps of {self.dt:.4g} to {self.max_dt:.4g} up to t = {self.t_end:.6g} (at most {self.steps})"

    def finished(self, step: int, t: float) -> bool:
        """Whether the run is complete after ``step`` steps at time ``t``."""
        if self.control is StepControl.FIXED:
            return step >= self.steps
        return t >= self.t_end * (1.0 - 1e-12)

    @property
    def dt(self):
        """Nominal step size."""
        return self.t_end / self.steps

    def time_of(self, step: int) -> float:
        """The time at the end of ``step``, rounded to 12 significant digits.

        ``step * dt`` carries the round-off of ``dt`` (0.35000000000000003
        for step 35 of 145 over 1.45); rounding makes the times the
        ``.pvd`` index and ``history.csv`` show the ones the scene means.
        """
        return float(f"{self.t_end * step / self.steps:.12g}")


@dataclass(frozen=True)
class SolverOptions:
    """Newton-Raphson controls (see docs/formulation.md, "Newton")."""

    max_iterations: int = 25
    residual_tolerance: float = 1e-5
    increment_tolerance: float = 1e-6
    line_search: str = "auto"  # "auto" | "admissible" | "residual" | "energy" | "none"; auto is resolved at load
    max_cutbacks: int = 6
    linear: str = "auto"  # "auto" | "superlu" | "pardiso" (pfemkit.fem.linear)


@dataclass(frozen=True)
class OutputSpec:
    """What to write and how often."""

    every: int = 1
    vtk: bool = True


STRATEGY_KEYS = ("boundary", "remesh", "refine", "contact")
"""The keys of the ``[strategies]`` table, in the loop's order."""


@dataclass(frozen=True)
class Scene:
    """A fully validated simulation set-up: data only.

    ``material``, ``formulation`` and each entry of ``strategies`` (keys of
    :data:`STRATEGY_KEYS` the scene uses) are :class:`~pfemkit.plugins.PartSpec`:
    a registered name with its options; :func:`pfemkit.plugins.build` makes
    the live objects, once per run. Without a ``boundary`` strategy the run
    is a plain updated-Lagrangian one on the initial mesh (no boundary
    detection or remeshing). ``tool`` is the rigid tool's geometry, or
    ``None`` without a ``[tool]`` table (and then there is no ``contact``).
    ``thermal`` is the ``[thermal]`` table's
    :class:`~pfemkit.thermal.spec.ThermalSpec`, or ``None`` (an isothermal run).
    ``source`` is the validated input as a dict: the run's records hash it
    and store it beside the results; nothing reads parameters back from it.
    """

    name: str
    material: PartSpec
    formulation: PartSpec
    domain: Domain
    boundaries: tuple
    probes: tuple
    time: TimeSpec
    output: OutputSpec
    solver: SolverOptions
    source: dict = field(compare=False, repr=False)
    strategies: dict = field(default_factory=dict)
    tool: RigidTool | None = None
    thermal: object = None  # a ThermalSpec (pfemkit.thermal.spec) with [thermal], else None: no heat unknowns
    base_dir: str = field(default=".", compare=False, repr=False)  # what relative paths in source are relative to

    @property
    def is_pfem(self) -> bool:
        """Whether the loop detects the boundary and remeshes every step."""
        return "boundary" in self.strategies

    @property
    def strategy_names(self) -> dict:
        """``{key: "name (distribution)"}`` of every strategy, for the record."""
        return {k: self.strategies[k].label for k in STRATEGY_KEYS if k in self.strategies}
