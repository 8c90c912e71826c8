"""``[time] control = "adaptive"``: the step-length rule, its validation, a run and its resume."""

import os

import numpy as np
import pytest

import pfemkit
from pfemkit.errors import SceneError
from pfemkit.loop.step_control import GROWTH, HARD, step_end, step_length
from pfemkit.scene import load_scene

SMALL = os.path.join(os.path.dirname(__file__), "data", "small_cut.toml")
ADAPTIVE = ["time.control=adaptive", "time.max_dt=0.04"]  # shortest step 0.01 (30 over 0.3)


def _row(dt, iterations, cutbacks=0, failed=0, time=0.1):
    return {"dt": dt, "newton_iterations": iterations, "newton_failed": failed, "cutbacks": cutbacks, "time": time}


def test_the_step_grows_after_easy_steps_shrinks_after_hard_ones_and_stays_within_its_bounds():
    t = load_scene(SMALL, ADAPTIVE).time
    assert (t.dt, t.max_dt, t.easy_iterations) == (0.01, 0.04, 4)
    assert t.describe() == "adaptive steps of 0.01 to 0.04 up to t = 0.3 (at most 30)"  # what the CLI prints
    assert step_length(t, None) == 0.01  # the first step is the shortest
    assert step_length(t, _row(0.01, 4)) == pytest.approx(0.01 * GROWTH)  # easy: at most 4
    assert step_length(t, _row(0.02, 5)) == 0.02  # neither easy nor hard: kept
    assert step_length(t, _row(0.03, HARD * 4 + 1)) == pytest.approx(0.03 / GROWTH)  # hard
    assert step_length(t, _row(0.03, 3, failed=6)) == pytest.approx(0.03 / GROWTH)  # failed attempts count
    assert step_length(t, _row(0.03, 3, cutbacks=1)) == pytest.approx(0.015)  # cut back: halved
    assert step_length(t, _row(0.035, 2)) == 0.04  # never above max_dt
    assert step_length(t, _row(0.012, 3, cutbacks=2)) == 0.01  # never below t_end / steps
    # the last step ends at t_end rather than leave less than a quarter of the shortest step
    assert step_end(t, 9, 0.27, _row(0.0275, 3)) == 0.3
    assert step_end(t, 9, 0.2, _row(0.02, 3, time=0.2)) == pytest.approx(0.23)


def test_a_fixed_scene_steps_as_before_and_refuses_the_adaptive_keys():
    t = load_scene(SMALL).time
    assert [step_end(t, k, None, None) for k in (1, 2, 30)] == [0.01, 0.02, 0.3]
    assert t.describe() == "30 steps"
    with pytest.raises(SceneError, match=r"'time.max_dt': needs time.control = \"adaptive\""):
        load_scene(SMALL, ["time.max_dt=0.02"])
    with pytest.raises(SceneError, match=r"'time.max_dt': must be >= 0.01"):
        load_scene(SMALL, ["time.control=adaptive", "time.max_dt=0.001"])
    with pytest.raises(SceneError, match=r"'time.control': unknown value 'growing'; allowed: 'fixed', 'adaptive'"):
        load_scene(SMALL, ["time.control=growing"])


def test_an_adaptive_run_follows_its_rule_to_t_end_and_resumes_where_it_stopped(tmp_path):
    scene = load_scene(SMALL, ADAPTIVE)
    whole = pfemkit.simulate(scene, out=str(tmp_path / "whole"))
    assert whole.converged
    h = whole.history
    t, dt = h["time"], h["dt"]
    assert t[-1] == 0.3 and len(h) < 30  # it ends at t_end, in fewer steps than the fixed 30
    np.testing.assert_allclose(np.diff(np.concatenate([[0.0], t])), dt, atol=1e-12)
    assert dt.max() > 0.02  # it did grow
    # every step's length is the rule's after the row before it (the last one clipped to t_end)
    rows = [dict(zip(h.columns, r)) for r in h.rows]
    for before, now in zip(rows[:-1], rows[1:-1]):
        assert now["dt"] == pytest.approx(step_length(scene.time, before), rel=1e-9)
    assert (tmp_path / "whole" / f"{scene.name}_{len(h):06d}.vtu").is_file()  # the last frame is written

    def stop_after_five(step, steps, time, row):
        if step == 5:
            raise KeyboardInterrupt

    out = str(tmp_path / "stopped")
    with pytest.raises(KeyboardInterrupt):
        pfemkit.simulate(scene, out=out, progress=stop_after_five)
    resumed = pfemkit.simulate(scene, out=out, resume=True)
    assert resumed.converged and len(resumed.history) == len(h)
    for column in ("time", "dt", "tool_force_x", "volume", "newton_iterations"):
        np.testing.assert_array_equal(resumed.history[column], h[column])
