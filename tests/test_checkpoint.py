"""Nothing lost: checkpoints, SIGTERM, resume, determinism, the output directory guard."""

import csv
import io
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from pfemkit.io.history import History
from pfemkit.io.vtk import read_pvd

SCENE = os.path.join(os.path.dirname(__file__), "data", "small_cut.toml")


def pfemkit(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "pfemkit.cli", *args], capture_output=True, text=True, timeout=600, **kwargs
    )


def without_wall_time(path):
    """history.csv text without the wall-time columns (the only ones that may differ between runs)."""
    rows = list(csv.reader(open(path, newline="", encoding="utf-8")))
    keep = [i for i, c in enumerate(rows[0]) if not (c.startswith("time_") or c.endswith("wall_time"))]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([[r[i] for i in keep] for r in rows])
    return buf.getvalue()


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "run"
    done = pfemkit("run", SCENE, "--out", str(out), "--quiet", "--no-figures")
    assert done.returncode == 0, done.stderr
    return out


def test_same_scene_twice_gives_identical_history(uninterrupted, tmp_path):
    again = pfemkit("run", SCENE, "--out", str(tmp_path / "again"), "--quiet", "--no-figures")
    assert again.returncode == 0, again.stderr
    assert without_wall_time(uninterrupted / "history.csv") == without_wall_time(tmp_path / "again" / "history.csv")


def test_sigterm_then_resume_matches_an_uninterrupted_run(uninterrupted, tmp_path):
    out = tmp_path / "killed"
    history = out / "history.csv"
    import fcntl

    # -v logs every step's Newton line to stderr; with the pipe shrunk to one page the run blocks
    # once the test stops reading, so it cannot finish before the signal however fast the machine
    proc = subprocess.Popen(
        [sys.executable, "-m", "pfemkit.cli", "run", SCENE, "--out", str(out), "--quiet", "--no-figures", "-v"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    fcntl.fcntl(proc.stderr.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), 4096)
    for _ in proc.stderr:
        if history.exists() and len(history.read_text().splitlines()) > 8:  # header + 8 steps
            break
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 143, stderr
    assert "interrupted by SIGTERM" in stderr and "Traceback" not in stderr

    # what it left is valid: the history reads, every series entry exists, a checkpoint is there
    partial = History.read_csv(history)
    assert 8 <= len(partial) < 30
    from pfemkit.io.columns import MEASURED_WHEN_POSSIBLE

    assert all(np.all(np.isfinite(partial[c])) for c in partial.columns if c not in MEASURED_WHEN_POSSIBLE)
    for _, vtu in read_pvd(out / "small-cut.pvd"):
        assert os.path.isfile(vtu)
    assert (out / "checkpoint.npz").is_file()
    assert '"interrupted (SIGTERM)"' in (out / "summary.json").read_text()

    refused = pfemkit("run", SCENE, "--out", str(out), "--quiet", "--no-figures")
    assert refused.returncode == 2 and "--resume" in refused.stderr

    resumed = pfemkit("run", SCENE, "--out", str(out), "--quiet", "--no-figures", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    whole = History.read_csv(uninterrupted / "history.csv")
    continued = History.read_csv(history)
    assert continued.columns == whole.columns and len(continued) == len(whole) == 30
    keep = [i for i, c in enumerate(whole.columns) if not (c.startswith("time_") or c.endswith("wall_time"))]
    a, b = np.array(whole.rows)[:, keep], np.array(continued.rows)[:, keep]
    np.testing.assert_allclose(b, a, rtol=1e-10, atol=0.0)
    assert [os.path.basename(f) for _, f in read_pvd(out / "small-cut.pvd")] == [
        os.path.basename(f) for _, f in read_pvd(uninterrupted / "small-cut.pvd")
    ]


def test_resume_refuses_a_different_scene(uninterrupted, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(uninterrupted, out)
    changed = pfemkit("run", SCENE, "--out", str(out), "--resume", "--set", "material.yield_stress=500",
                      "--set", "boundary[0].velocity=[2.0, 0.0]")  # fmt: skip
    assert changed.returncode == 2 and "Traceback" not in changed.stderr
    # the refusal names what differs (the index syntax the errors print is accepted by --set)
    assert "differs from the earlier run's in boundary, material.yield_stress" in changed.stderr


def test_resume_without_checkpoint_is_a_clear_error(tmp_path):
    (tmp_path / "empty").mkdir()
    missing = pfemkit("run", SCENE, "--out", str(tmp_path / "empty"), "--resume")
    assert missing.returncode == 2 and "checkpoint.npz does not exist" in missing.stderr
    both = pfemkit("run", SCENE, "--out", str(tmp_path / "x"), "--resume", "--overwrite")
    assert both.returncode == 2  # argparse: mutually exclusive


def test_floor_stop_names_step_condition_and_place(tmp_path):
    out = tmp_path / "floor"
    stopped = pfemkit(
        "run",
        SCENE,
        "--out",
        str(out),
        "--quiet",
        "--no-figures",
        "--set",
        "solver.max_iterations=3",
        "--set",
        "solver.max_cutbacks=1",
    )
    assert stopped.returncode == 3, stopped.stderr
    line = [s for s in stopped.stderr.splitlines() if "solver stopped" in s]
    assert len(line) == 1
    import re

    match = re.search(r"step (\d+) \(t = ", line[0])
    assert match and "no convergence in 3 iterations" in line[0]
    assert "largest residual at particle (" in line[0] and "is the floor" in line[0]
    assert "Traceback" not in stopped.stderr
    assert (out / "summary.json").is_file()
    from pfemkit.io.checkpoint import load_checkpoint

    # the last completed step (0, the initial state, if the first one failed) is resumable
    assert load_checkpoint(out).step == int(match.group(1)) - 1


def test_deep_penetration_is_a_failed_substep(tmp_path):
    out = tmp_path / "pen"
    stopped = pfemkit(
        "run", SCENE, "--out", str(out), "--quiet", "--no-figures", "--set", "strategies.contact.max_penetration=1e-9"
    )
    assert stopped.returncode == 3, stopped.stderr
    assert "exceeds strategies.contact.max_penetration" in stopped.stderr and " at (" in stopped.stderr


def test_substeps_halve_on_failure_and_grow_back():
    """The step controller against a fake solve that fails whenever a substep is longer than 0.3 dt."""
    import pfemkit
    from pfemkit.errors import StepFailed
    from pfemkit.loop.parts import Parts
    from pfemkit.loop.solve_step import NO_CONTACT, StepOutcome
    from pfemkit.loop.substeps import advance

    scene = pfemkit.load_scene(SCENE, ["solver.max_cutbacks=4", "solver.max_iterations=10"])
    parts = Parts.of(scene)
    calls = []

    def fake_solve(particles, triangles, t0, t1, classical=False):
        calls.append((t0, t1, classical))
        if t1 - t0 > 0.3 * 0.01 + 1e-15 and t0 < 0.005:
            raise StepFailed("no convergence in 10 iterations", 10)
        z = np.zeros(1)
        return StepOutcome(particles, z, z, z, z, 2, [1.0], {}, NO_CONTACT, 0, {"solve": 0.0})

    outcome, cutbacks = advance(fake_solve, parts.initial_particles(), scene.domain.triangles, 0.0, 0.01, scene.solver)
    # a failed substep is tried again at its length with the classical Newton, and only then halved
    assert calls[:4] == [(0.0, 0.01, False), (0.0, 0.01, True), (0.0, 0.005, False), (0.0, 0.005, True)]
    assert outcome.failed_iterations == 4 * 10
    calls = [(a, b) for a, b, _ in calls]
    accepted = [(a, b) for a, b in calls if not (b - a > 0.003 + 1e-15 and a < 0.005)]
    lengths = np.round(np.diff(np.array(accepted), axis=1)[:, 0] / 0.01, 12)
    # 1 -> 1/2 -> 1/4 accepted twice (easy), then 1/2 (allowed after t = 0.005), then the rest
    assert cutbacks == 2
    np.testing.assert_allclose(lengths[:2], [0.25, 0.25])
    assert lengths[2] == 0.5 and np.isclose(lengths.sum(), 1.0)
    assert outcome.substeps == len(accepted) and np.isclose(outcome.dt_min, 0.0025)
    assert outcome.iterations == 2 * len(accepted)


def _interrupted_then_resumed(scene, out, at_step):
    """Run ``scene`` into ``out``, stop it by an interrupt after ``at_step``, resume it to the end."""
    import pfemkit as api

    def stop(step, steps, t, row):
        if step == at_step:
            raise KeyboardInterrupt("test")

    with pytest.raises(KeyboardInterrupt):
        api.simulate(scene, out, progress=stop)
    assert api.load_scene(scene).time.steps > len(History.read_csv(out / "history.csv"))
    return api.simulate(scene, out, resume=True)


def _same_run(a_dir, b_dir, name):
    import meshio

    a, b = History.read_csv(a_dir / "history.csv"), History.read_csv(b_dir / "history.csv")
    keep = [c for c in a.columns if not c.startswith("time_") and not c.endswith("wall_time")]
    assert a.columns == b.columns and len(a) == len(b)
    for c in keep:
        assert np.array_equal(a[c], b[c], equal_nan=True), c
    last_a, last_b = read_pvd(a_dir / f"{name}.pvd")[-1][1], read_pvd(b_dir / f"{name}.pvd")[-1][1]
    ma, mb = meshio.read(last_a), meshio.read(last_b)
    assert np.array_equal(ma.points, mb.points)
    for key in ma.point_data:
        assert np.array_equal(ma.point_data[key], mb.point_data[key]), key


@pytest.mark.parametrize(
    "example, extra",
    [
        ("cutting_apfem_alpha2.toml", []),  # inserted particles: appended ids and reference areas
        # particles inserted and removed again, free nodes moved onto the tool: the id floor, the moved positions
        (
            "cutting_apfem_alpha1.toml",
            [
                'strategies.refine={ kind = "size-field", edge_size = 0.0125, coarsen_below = 0.65 }',
                "tool.bad_elements=move",
            ],
        ),
        (
            "cutting_pfem_alpha1.toml",
            [
                'strategies.contact={ kind = "node-to-surface", method = "augmented-lagrangian", penalty = 1.0,'
                " penetration_tolerance = 1e-4 }"
            ],
        ),
    ],
)
def test_resume_continues_exactly_with_insertion_and_augmented_contact(tmp_path, example, extra):
    import pfemkit as api

    path = os.path.join(os.path.dirname(__file__), "..", "examples", example)
    scene = api.load_scene(path, ["time.steps=12", "time.t_end=0.12", "output.every=4", *extra])
    whole = api.simulate(scene, tmp_path / "whole")
    assert whole.converged
    resumed = _interrupted_then_resumed(scene, tmp_path / "resumed", at_step=6)
    assert resumed.converged
    if extra and "size-field" in extra[0]:
        h = whole.history
        assert h["n_removed"][6:].sum() > 0 and h["n_inserted"].sum() > 0
        assert len(np.unique(whole.particles.ids)) == len(whole.particles.ids)
        # the area account closes in the steps that remove particles too (their effect is in area_remeshed)
        before = np.concatenate([[4.95], h["volume"][:-1]])
        account = h["area_remeshed"] - h["area_dropped"] - h["area_detached"] + h["area_moved"] + h["area_solve"]
        np.testing.assert_allclose(h["volume"] - before, account, rtol=0, atol=1e-11)
    elif "apfem" in example:
        assert whole.history["n_inserted"].sum() > 0
    else:
        assert whole.history["augmentations"].sum() > 0
    _same_run(tmp_path / "whole", tmp_path / "resumed", scene.name)


def test_a_run_the_solver_stopped_resumes_with_other_solver_options(tmp_path):
    """Exit 3 keeps a resumable run; [solver] may change on resume (e.g. more cutbacks)."""
    import pfemkit as api

    path = os.path.join(os.path.dirname(__file__), "..", "examples", "cutting_pfem_alpha1.toml")
    short = ["time.steps=8", "time.t_end=0.08"]
    strict = api.simulate(
        api.load_scene(path, [*short, "solver.max_iterations=3", "solver.max_cutbacks=0"]), tmp_path / "o"
    )
    assert not strict.converged and "is the floor" in strict.message
    done = len(strict.history)
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "stopped"
    resumed = api.simulate(api.load_scene(path, short), tmp_path / "o", resume=True)
    assert resumed.converged and len(resumed.history) == 8 and done < 8  # from the stopped run's checkpoint
