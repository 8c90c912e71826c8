"""The sparse direct solver behind every Newton correction.

``scipy`` (SuperLU with COLAMD ordering) is always there and is the
default. Intel MKL PARDISO through ``pypardiso`` (``pip install
"pfemkit[fast]"``) is taken automatically when it is installed: it is
multithreaded and several times faster on large meshes. ``solver.linear``
in a scene forces one (``"superlu"`` or ``"pardiso"``); ``summary.json``
names the one a run used.
"""

import functools
import logging

log = logging.getLogger(__name__)

KINDS = ("auto", "superlu", "pardiso")


@functools.cache
def pardiso_available():
    """Whether ``pypardiso`` imports (and so MKL is present)."""
    try:
        import pypardiso  # noqa: F401
    except Exception:  # ImportError, or MKL failing to load
        return False
    return True


def resolve(kind="auto"):
    """The concrete solver for ``kind``: ``"pardiso"`` when asked or available, else ``"superlu"``."""
    if kind == "auto":
        return "pardiso" if pardiso_available() else "superlu"
    if kind == "pardiso" and not pardiso_available():
        raise RuntimeError('solver.linear = "pardiso" needs pypardiso: pip install "pfemkit[fast]"')
    return kind


def solver_name(kind="auto"):
    """A readable name of the solver ``kind`` resolves to, for reports."""
    return {"superlu": "scipy SuperLU (COLAMD)", "pardiso": "MKL PARDISO (pypardiso)"}[resolve(kind)]


def spsolve(matrix, rhs, kind="auto"):
    """Solve ``matrix x = rhs`` (one factorisation and solve); ``RuntimeError`` if singular."""
    if resolve(kind) == "pardiso":
        import pypardiso

        return pypardiso.spsolve(matrix.tocsr(), rhs)
    import scipy.sparse.linalg as spla

    return spla.spsolve(matrix, rhs)
