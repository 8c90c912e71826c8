"""Where a step's time goes: phase timers and a probe for benchmarks.

The driver opens a :class:`PhaseTimer` around each solve; code inside it
marks its phases with ``with phase("assemble"):`` and the totals end up in
``history.csv`` as ``time_<phase>`` columns. Outside a timer ``phase`` costs
one context-variable lookup. A :class:`Probe` (used by ``pfemkit bench``)
additionally receives the particle positions of each mesh and the last
matrix Newton factorised, to measure the step's floor on the same data.
Both are context variables, so concurrent runs (threads, Dask tasks) do not
see each other's timers.
"""

import contextvars
import time
from collections import defaultdict
from contextlib import contextmanager

# the phases of a step, in the order history.csv and reports list them: ``solve`` is the whole
# solve, ``assemble`` .. ``contact`` its parts (measured inside it by :func:`phase`)
SOLVE_PARTS = ("assemble", "constitutive", "linear_solve", "contact")
STEP_PHASES = ("detect", "remesh", "solve", *SOLVE_PARTS, "transfer", "refine", "output")

_timer = contextvars.ContextVar("pfemkit_phase_timer", default=None)
_probe = contextvars.ContextVar("pfemkit_probe", default=None)


class _Active:
    """Context manager that makes ``self`` the value of the context variable ``_var`` while open."""

    _var = None
    _token = None

    def __enter__(self):
        self._token = self._var.set(self)
        return self

    def __exit__(self, *exc):
        self._var.reset(self._token)
        return False


class PhaseTimer(_Active):
    """Context manager accumulating the seconds spent in each named phase."""

    _var = _timer

    def __init__(self):
        self.totals = defaultdict(float)


@contextmanager
def phase(name):
    """Count the enclosed block's wall time as phase ``name`` of the active timer (if any)."""
    timer = _timer.get()
    if timer is None:
        yield
        return
    start = time.perf_counter()
    try:
        yield
    finally:
        timer.totals[name] += time.perf_counter() - start


class Probe(_Active):
    """Context manager that keeps the last meshed positions and the last factorised matrix."""

    _var = _probe

    def __init__(self):
        self.points = None
        self.matrix = None


def probe_points(points):
    """Hand the positions being meshed to the active probe (a no-op without one)."""
    probe = _probe.get()
    if probe is not None:
        probe.points = points


def probe_matrix(matrix, rhs):
    """Hand the matrix about to be factorised, and its right-hand side, to the active probe."""
    probe = _probe.get()
    if probe is not None:
        probe.matrix = (matrix, rhs)
