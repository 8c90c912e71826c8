"""Exceptions raised by pfemkit.

Every error a user can cause derives from :class:`PfemkitError`; the command
line turns it into one line and a non-zero exit code instead of a traceback.
"""


class PfemkitError(Exception):
    """Base class of all errors pfemkit raises on purpose."""

    exit_code = 1


class SceneError(PfemkitError, ValueError):
    """A scene is invalid. The message names the offending key path."""

    exit_code = 2

    def __init__(self, key, message):
        self.key = key
        super().__init__(f"scene key '{key}': {message}" if key else message)


class InadmissibleState(ArithmeticError):
    """A trial state is unusable (inverted element, NaN or Inf).

    Raised inside the Newton loop and handled there (line search, cutback);
    it never reaches a user.
    """


class StepFailed(Exception):
    """A (sub)step could not be solved; ``iterations`` counts the Newton iterations it spent.

    Raised by the solve and by strategies (e.g. a contact model whose
    penetration check fails); the loop halves the step, and at the smallest
    substep ends the run with exit code 3, keeping every completed step.
    """

    def __init__(self, message: str, iterations: int = 0, *, particle: int | None = None):
        super().__init__(message)
        self.iterations = iterations
        self.particle = particle  # the cloud's particle with the largest residual, when the solve knows it


class OutputError(PfemkitError):
    """The output folder cannot be created or written (read-only, full, denied): exit code 4.

    Every file written before stays valid, and ``--resume`` continues once the
    cause is fixed.
    """

    exit_code = 4
