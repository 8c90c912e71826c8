"""The step length of ``[time] control = "adaptive"``: longer after easy steps, shorter after hard ones.

A scene names its shortest step as ``t_end / steps`` (the step it would
take with ``control = "fixed"``) and its longest as ``max_dt``. The first
step is the shortest. After each step the next length is

* halved if the step was cut back (a substep failed),
* multiplied by :data:`GROWTH` if Newton took at most ``easy_iterations``
  iterations (those of failed attempts included),
* divided by :data:`GROWTH` if it took more than :data:`HARD` times that,
* kept otherwise,

and clipped to ``[t_end / steps, max_dt]``. A last step that would leave
less than a quarter of the shortest step to ``t_end`` ends at ``t_end``.
The rule depends on the last step's history row alone, so a resumed run
continues with the step length it would have taken (docs/formulation.md,
"Step control").
"""

from ..scene.model import StepControl

GROWTH = 1.5
HARD = 2


def step_length(time, last) -> float:
    """The next step's length after the step whose history row is ``last`` (``None``: the first step)."""
    shortest, longest = time.dt, time.max_dt or time.dt
    if last is None:
        return shortest
    dt = float(last["dt"])
    iterations = int(last["newton_iterations"]) + int(last["newton_failed"])
    if int(last["cutbacks"]) > 0:
        dt /= 2.0
    elif iterations <= time.easy_iterations:
        dt *= GROWTH
    elif iterations > HARD * time.easy_iterations:
        dt /= GROWTH
    return min(max(dt, shortest), longest)


def step_end(time, step: int, t0: float, last) -> float:
    """The time at the end of ``step``, which starts at ``t0`` after the step of history row ``last``."""
    if time.control is StepControl.FIXED:
        return time.time_of(step)
    t1 = t0 + step_length(time, last)
    if t1 > time.t_end - 0.25 * time.dt:
        t1 = time.t_end
    return float(f"{t1:.12g}")


def step_start(time, step: int, last) -> float:
    """The time at the start of ``step`` (the end of the step of history row ``last``)."""
    if time.control is StepControl.FIXED or last is None:
        return time.time_of(step - 1)
    return float(last["time"])


def expected_steps(time, step: int, t: float, row) -> int:
    """The run's step count as far as it can be told after ``step`` (at ``t``, history ``row``): for progress."""
    if time.control is StepControl.FIXED:
        return time.steps
    if time.finished(step, t):
        return step
    return step + max(1, round((time.t_end - t) / step_length(time, row)))
