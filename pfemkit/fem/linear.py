"""The sparse direct solver behind every Newton correction.

``scipy`` (SuperLU, with minimum degree on ``A + A^T`` in its symmetric
mode: :data:`SUPERLU_OPTIONS`) is always there and is the default. Intel MKL PARDISO through ``pypardiso`` (``pip install
"pfemkit[fast]"``) is taken automatically when it is installed, for systems
of :data:`PARDISO_FROM` unknowns and more: it is multithreaded and two to
three times faster there, while SuperLU wins on small ones. ``solver.linear``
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


# below this many unknowns SuperLU is faster here: PARDISO's per-call overhead and threads
# cost more than they save (docs/performance.md: 12 against 22 ms at 2.2k unknowns, 53
# against 67 ms at 6.3k; 1.97 against 0.77 s at 67k)
PARDISO_FROM = 15000


def resolve(kind="auto", n=None):
    """The concrete solver for ``kind`` and ``n`` unknowns: ``"superlu"`` or ``"pardiso"``.

    ``"auto"`` takes PARDISO when it is installed and the system has at least
    :data:`PARDISO_FROM` unknowns (or ``n`` is not given), SuperLU otherwise.
    """
    if kind == "auto":
        large = n is None or n >= PARDISO_FROM
        return "pardiso" if pardiso_available() and large else "superlu"
    if kind == "pardiso" and not pardiso_available():
        raise RuntimeError('solver.linear = "pardiso" needs pypardiso: pip install "pfemkit[fast]"')
    return kind


@functools.cache
def _pardiso_solver():
    import pypardiso

    return pypardiso.PyPardisoSolver()  # real non-symmetric (mtype 11)


def solver_name(kind="auto"):
    """A readable name of the solver ``kind`` resolves to, for reports."""
    names = {"superlu": "scipy SuperLU (MMD on A+A^T, symmetric mode)", "pardiso": "MKL PARDISO (pypardiso)"}
    if kind == "auto" and pardiso_available():
        return f"{names['superlu']} below {PARDISO_FROM} unknowns, {names['pardiso']} from there"
    return names[resolve(kind)]


def factorize(matrix, kind="auto"):
    """Factorise ``matrix`` once; return ``solve(rhs)`` for a vector or an ``(n, k)`` block of right-hand sides.

    ``RuntimeError`` if the matrix is singular. The factorisation is the one
    :func:`spsolve` performs; the extra right-hand sides cost only the
    triangular solves.
    """
    if resolve(kind, matrix.shape[0]) == "pardiso":
        solver = _pardiso_solver()
        csr = matrix.tocsr()
        solver.remove_stored_factorization()
        solver.factorize(csr)
        return lambda rhs: solver.solve(csr, rhs)
    return _superlu(matrix).solve


def spsolve(matrix, rhs, kind="auto"):
    """Solve ``matrix x = rhs`` (one factorisation and solve); ``RuntimeError`` if singular."""
    if resolve(kind, matrix.shape[0]) == "pardiso":
        solver = _pardiso_solver()
        # pypardiso keeps the last factorisation and reuses it for an equal matrix; every call
        # here factorises afresh, as SuperLU does (and as the benchmark's floor assumes)
        solver.remove_stored_factorization()
        return solver.solve(matrix.tocsr(), rhs)
    return _superlu(matrix).solve(rhs)


# SuperLU's options for the tangents here, whose pattern is symmetric (the values are not, with
# friction): minimum degree on A + A^T with SymmetricMode, which prefers the diagonal pivot while
# it is at least this fraction of its column's largest entry. Against scipy's default (COLAMD,
# partial pivoting), measured on cutting tangents of 2,031, 6,105 and 16,744 unknowns: 5.2 against
# 10.5-12.3 ms, 24 against 35 ms and 88 against 133 ms, fill 28 %, 16 % and 33 % less, relative
# residuals 1e-15 either way (docs/performance.md). Without SymmetricMode the same ordering was
# slower than COLAMD at the largest size (1.27 against 0.15 s).
SUPERLU_OPTIONS = {"permc_spec": "MMD_AT_PLUS_A", "diag_pivot_thresh": 0.01, "options": {"SymmetricMode": True}}


def _superlu(matrix):
    import scipy.sparse.linalg as spla

    return spla.splu(matrix.tocsc(), **SUPERLU_OPTIONS)
