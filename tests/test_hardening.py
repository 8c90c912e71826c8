"""Hostile inputs and broken outputs: one line and a documented exit code, nothing written outside --out.

One test (or one hypothesis strategy) per kind of finding: writes through
links, unfinished runs reused, files that are not what they claim, hangs,
limits, messages, the scheduler's address, file permissions, output errors.
"""

import json
import os
import stat
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_scene_errors import GOOD, to_toml, write

import pfemkit
from pfemkit.cli import main
from pfemkit.io.checkpoint import FILENAME
from pfemkit.io.history import History
from pfemkit.io.results import finished_run

SHORT = dict(GOOD, time={"steps": 4})


def one_line(capsys, code, expected):
    """The command failed with ``expected`` and said why in one line, without a traceback.

    Progress lines (the run's header, a study's INFO lines) may come before it.
    """
    err = capsys.readouterr().err
    assert code == expected, err
    said = [ln for ln in err.strip().splitlines() if not ln.startswith(("pfemkit 0.", "pfemkit: INFO:"))]
    assert len(said) == 1 and said[0].startswith("pfemkit: error: ") and "Traceback" not in err, err
    return said[0]


def finished(tmp_path, name="o", scene=SHORT):
    path = write(tmp_path, scene)
    out = tmp_path / name
    assert main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--no-figures"]) == 0
    return path, out


# -- 1. writes outside --out --------------------------------------------------------------------


@pytest.mark.parametrize(
    "target", ["run.log", "history.csv", "summary.json", "scene.json", FILENAME, "ok.pvd", "ok_000002.vtu"]
)
def test_a_link_in_the_output_folder_is_replaced_not_followed(tmp_path, capsys, target):
    path = write(tmp_path, SHORT)
    out, victim = tmp_path / "o", tmp_path / "victim"
    out.mkdir()
    victim.write_text("precious\n")
    os.symlink(victim, out / target)
    assert main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--overwrite"]) == 0
    assert victim.read_text() == "precious\n"
    assert not (out / target).is_symlink()
    # and on resume, where run.log is appended to
    os.symlink(victim, out / "run.log.tmp")
    os.replace(out / "run.log.tmp", out / "run.log")
    assert main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--resume"]) == 0
    assert victim.read_text() == "precious\n"
    capsys.readouterr()


def test_overwrite_removes_the_previous_runs_files_and_nothing_else(tmp_path):
    path, out = finished(tmp_path, scene=dict(SHORT, time={"steps": 6}))
    (out / "notes.txt").write_text("mine\n")
    (out / "keep").mkdir()
    assert (out / "ok_000006.vtu").exists()
    assert (
        main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--overwrite", "--set", "time.steps=3"]) == 0
    )
    assert not (out / "ok_000006.vtu").exists() and not (out / "ok_particles_000006.vtu").exists()
    assert (out / "ok_000003.vtu").exists() and (out / "notes.txt").read_text() == "mine\n" and (out / "keep").is_dir()


# -- 2. unfinished runs are not taken for finished ones -------------------------------------------


def test_summary_is_current_after_every_step(tmp_path):
    seen = []

    def progress(step, steps, t, row):
        summary = json.loads((tmp_path / "o" / "summary.json").read_text())
        seen.append((summary["status"], summary["steps_completed"]))

    result = pfemkit.simulate(pfemkit.load_scene(write(tmp_path, SHORT)), tmp_path / "o", progress=progress)
    assert seen == [("running", k) for k in range(1, 5)]
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == "converged" and result.converged


def test_only_a_finished_run_whose_files_agree_is_reused(tmp_path):
    from pfemkit.io.records import scene_hash

    path, out = finished(tmp_path)
    digest = scene_hash(pfemkit.load_scene(path))
    assert finished_run(str(out), digest)
    assert not finished_run(str(out), "another-scene")
    summary = json.loads((out / "summary.json").read_text())
    for status in ("running", "interrupted", "aborted"):
        (out / "summary.json").write_text(json.dumps(dict(summary, status=status)))
        assert not finished_run(str(out), digest), status
    (out / "summary.json").write_text(json.dumps(summary))
    history = (out / "history.csv").read_text().splitlines()
    (out / "history.csv").write_text("\n".join(history[:-1]) + "\n")  # a run killed between two files
    assert not finished_run(str(out), digest)


def test_compare_reruns_a_killed_run(tmp_path):
    from pfemkit.studies.compare import run_scenes

    scene = os.path.join(os.path.dirname(__file__), "..", "examples", "cutting_pfem_alpha1.toml")
    short = tmp_path / "short.toml"
    short.write_text(f'extends = "{os.path.abspath(scene)}"\n[time]\nsteps = 3\nt_end = 0.03\n')
    first = run_scenes([str(short)], str(tmp_path))[0]
    summary_path = os.path.join(first.directory, "summary.json")
    killed = dict(json.loads(open(summary_path).read()), status="running", steps_completed=2)
    with open(summary_path, "w") as fh:
        json.dump(killed, fh)
    again = run_scenes([str(short)], str(tmp_path))[0]
    assert again.summary["status"] == "converged" and len(again.history) == 3


# -- 3. files that are not what they claim ------------------------------------------------------


def _resume(capsys, path, out):
    return one_line(capsys, main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--resume"]), 2)


def _damaged_checkpoints():
    """Ways to break a checkpoint: bytes cut or flipped, and fields made wrong."""
    cut = st.builds(lambda k: ("cut", k), st.integers(0, 4000))
    flip = st.builds(lambda k, b: ("flip", k, b), st.integers(0, 4000), st.integers(1, 255))
    field = st.sampled_from(
        [
            ("nan", "particles_x"),
            ("inf", "particles_state"),
            ("shape", "particles_X0"),
            ("rows", "particles_v"),
            ("index", "triangles"),
            ("step", 99),
            ("step", -1),
            ("step", 2.5),
            ("series", "../../outside.vtu"),
            ("meta", "[1, 2]"),
        ]
    )
    return st.one_of(cut, flip, field)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damage=_damaged_checkpoints())
def test_a_damaged_checkpoint_is_refused_in_one_line(tmp_path_factory, capsys, damage):
    tmp = tmp_path_factory.mktemp("ck")
    path, out = finished(tmp, scene=dict(SHORT, time={"steps": 2}))
    main(
        [
            "run",
            path,
            "--out",
            str(out),
            "--quiet",
            "--no-figures",
            "--no-figures",
            "--overwrite",
            "--set",
            "time.steps=1",
        ]
    )
    capsys.readouterr()
    target = out / FILENAME
    raw = target.read_bytes()
    if damage[0] == "cut":
        target.write_bytes(raw[: damage[1]])
    elif damage[0] == "flip":
        k = 200 + damage[1] % max(1, len(raw) - 200)  # past the zip header, into the data
        target.write_bytes(raw[:k] + bytes([raw[k] ^ damage[2]]) + raw[k + 1 :])
    else:
        with np.load(target) as data:
            arrays = {k: data[k] for k in data.files}
        meta = json.loads(bytes(arrays["meta"]).decode())
        kind, what = damage
        if kind == "nan":
            arrays[what] = arrays[what].copy()
            arrays[what][0, 0] = np.nan
        elif kind == "inf":
            arrays[what] = arrays[what].copy()
            arrays[what][-1, 1] = np.inf
        elif kind == "shape":
            arrays[what] = arrays[what][:, :1]
        elif kind == "rows":
            arrays[what] = arrays[what][:-1]
        elif kind == "index":
            arrays[what] = arrays[what] + 10**6
        elif kind == "step":
            meta["step"] = what
        elif kind == "series":
            meta["series"] = {"entries": {"mesh": [[0.1, what]]}, "tool_file": None}
        elif kind == "meta":
            arrays["meta"] = np.frombuffer(what.encode(), dtype=np.uint8)
        if kind not in ("meta",):
            arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        np.savez(target, **arrays)
    code = main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--resume"])
    err = capsys.readouterr().err
    if damage[0] == "flip" and code == 0:
        return  # a flipped byte in a zip member's padding: the checkpoint is still the same checkpoint
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


def test_a_checkpoint_that_claims_more_history_than_there_is_is_refused(tmp_path, capsys):
    path, out = finished(tmp_path)
    capsys.readouterr()
    history = (out / "history.csv").read_text().splitlines()
    (out / "history.csv").write_text("\n".join(history[:2]) + "\n")
    assert "does not hold" in _resume(capsys, path, out)
    (out / "history.csv").write_text("\n".join(history).replace(",", ";", 3) + "\n")
    _resume(capsys, path, out)


def _fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    return fifo


@pytest.mark.parametrize("kind", ["directory", "not utf-8", "device", "fifo", "missing"])
def test_a_scene_that_is_no_text_file_is_refused_at_once(tmp_path, capsys, kind):
    target = {
        "directory": lambda: tmp_path,
        "not utf-8": lambda: (tmp_path / "s.toml").write_bytes(b'name = "\xff\xfe"\n') or tmp_path / "s.toml",
        "device": lambda: "/dev/zero",
        "fifo": lambda: _fifo(tmp_path),
        "missing": lambda: tmp_path / "absent.toml",
    }[kind]()
    start = time.monotonic()
    one_line(capsys, main(["validate", str(target)]), 2)
    assert time.monotonic() - start < 10.0  # neither blocks on a FIFO nor reads /dev/zero forever
    # the same file as the base of an extends chain
    child = tmp_path / "child.toml"
    child.write_text(f'extends = "{target}"\nname = "c"\n')
    err = one_line(capsys, main(["validate", str(child)]), 2)
    assert "extends" in err


def test_a_byte_order_mark_is_accepted(tmp_path, capsys):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + to_toml(GOOD).encode())
    assert main(["validate", str(path)]) == 0
    capsys.readouterr()


def test_a_long_extends_chain_and_deep_nesting_are_refused(tmp_path, capsys):
    (tmp_path / "s0.toml").write_text(to_toml(GOOD))
    for k in range(1, 40):
        (tmp_path / f"s{k}.toml").write_text(f'extends = "s{k - 1}.toml"\n')
    assert "chain" in one_line(capsys, main(["validate", str(tmp_path / "s39.toml")]), 2)
    deep = tmp_path / "deep.toml"
    deep.write_text(to_toml(GOOD) + "junk = " + "[" * 5000 + "]" * 5000 + "\n")
    assert "nested" in one_line(capsys, main(["validate", str(deep)]), 2)


def test_a_mesh_file_that_is_no_mesh_is_refused(tmp_path, capsys):
    import meshio

    scene = {k: v for k, v in GOOD.items() if k != "domain"}
    junk = tmp_path / "junk.vtu"
    junk.write_text("this is not VTK\n")
    scene["domain"] = {"mesh": str(junk)}
    err = one_line(capsys, main(["validate", write(tmp_path, scene)]), 2)  # meshio exits on this one
    assert "domain.mesh" in err
    pts = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.5, 0.0]])
    cells = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    for label, points, triangles in [
        ("nan", np.where(np.arange(15).reshape(5, 3) == 4, np.nan, pts), cells),
        ("flat", pts, np.vstack([cells, [[0, 1, 1]]])),
    ]:
        mesh_path = tmp_path / f"{label}.vtu"
        meshio.write(str(mesh_path), meshio.Mesh(points, [("triangle", triangles)]))
        scene["domain"] = {"mesh": str(mesh_path)}
        err = one_line(capsys, main(["validate", write(tmp_path, scene)]), 2)
        assert "domain.mesh" in err and ("finite" in err or "degenerate" in err), err
    scene["domain"] = {"mesh": str(_fifo(tmp_path))}
    one_line(capsys, main(["validate", write(tmp_path, scene)]), 2)


def test_bench_refuses_a_json_path_in_a_missing_folder_before_it_runs(tmp_path, capsys):
    start = time.monotonic()
    one_line(capsys, main(["bench", "paper", "--json", str(tmp_path / "no" / "b.json")]), 2)
    assert time.monotonic() - start < 5.0


# -- 4. and 7. hangs, and the scheduler ----------------------------------------------------------


@pytest.mark.parametrize(
    "extra",
    [
        ["--workers", "-3"],
        ["--workers", "0"],
        ["--scheduler", "not an address"],
        pytest.param(["--scheduler", "tcp://127.0.0.1:9"], marks=pytest.mark.slow),  # waits for the connection
    ],
)
def test_study_refuses_bad_workers_and_schedulers_in_seconds(tmp_path, capsys, extra):
    pytest.importorskip("distributed")
    start = time.monotonic()
    path = write(tmp_path, SHORT)
    code = main(["study", path, "--vary", "domain.spacing=0.5,0.25", "--out", str(tmp_path / "s"), *extra])
    one_line(capsys, code, 2)
    assert time.monotonic() - start < 30.0


# -- 5. limits ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda s: s.update(time={"steps": 10**9}), "time.steps"),
        (lambda s: s.update(time={"steps": 2**63 - 1}), "time.steps"),
        (lambda s: s.update(domain={"rectangle": {"size": [2.0, 1.0]}, "divisions": [3000, 3000]}), "domain.divisions"),
        (lambda s: s.update(domain={"rectangle": {"size": [2000.0, 1000.0]}, "spacing": 1.0}), "domain.spacing"),
        (lambda s: s.update(name="n" * 240), "name"),
        (lambda s: s.update(name="ok\n"), "name"),
        (lambda s: s.update(material={"model": "neo-hookean", "E": 1.7e308, "nu": 0.4999999}), "material.nu"),
    ],
)
def test_limits_are_checked_at_validation(tmp_path, capsys, change, key):
    scene = json.loads(json.dumps(GOOD))
    change(scene)
    start = time.monotonic()
    err = one_line(capsys, main(["validate", write(tmp_path, scene)]), 2)
    assert f"'{key}'" in err and time.monotonic() - start < 5.0


def test_a_long_run_keeps_its_checkpoint_small(tmp_path):
    path, out = finished(tmp_path, scene=dict(SHORT, time={"steps": 4}))
    small = (out / FILENAME).stat().st_size
    _, longer = finished(tmp_path, "long", scene=dict(SHORT, time={"steps": 40}))
    assert (longer / FILENAME).stat().st_size < 1.2 * small  # the history is not copied into it


# -- 6. messages that say what to change -------------------------------------------------------------


def test_an_edge_radius_too_large_for_the_faces_names_it(tmp_path, capsys):
    scene = os.path.join(os.path.dirname(__file__), "..", "examples", "cutting_pfem_alpha1.toml")
    err = one_line(capsys, main(["validate", scene, "--set", "tool.edge_radius=0.3", "--set", "tool.height=0.35"]), 2)
    assert "'tool.edge_radius'" in err and "lower edge_radius" in err


# -- 8. permissions and output errors -------------------------------------------------------------------


def test_outputs_follow_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        _, out = finished(tmp_path)
    finally:
        os.umask(old)
    for name in ("history.csv", "summary.json", FILENAME, "ok.pvd", "run.log"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o640, name


def test_an_output_folder_under_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    err = one_line(
        capsys,
        main(["run", write(tmp_path, SHORT), "--out", str(tmp_path / "file" / "o"), "--quiet", "--no-figures"]),
        4,
    )
    assert "Not a directory" in err


def test_a_disk_that_fills_mid_run_stops_it_with_exit_4_and_resume_is_exact(tmp_path, capsys, monkeypatch):
    import errno

    from pfemkit.io import atomic

    path, reference = finished(tmp_path, "ref", scene=dict(SHORT, time={"steps": 6}))
    capsys.readouterr()
    real, calls = atomic.os.replace, {"n": 0}

    def failing(src, dst):
        if dst.endswith(FILENAME):
            calls["n"] += 1
            if calls["n"] == 4:  # the checkpoint of step 3
                raise OSError(errno.ENOSPC, "No space left on device", dst)
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", failing)
    out = tmp_path / "o"
    err = one_line(
        capsys, main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--set", "time.steps=6"]), 4
    )
    assert "No space left" in err and "--resume" in err
    monkeypatch.setattr(atomic.os, "replace", real)
    assert main(["run", path, "--out", str(out), "--quiet", "--no-figures", "--resume", "--set", "time.steps=6"]) == 0
    a, b = History.read_csv(reference / "history.csv"), History.read_csv(out / "history.csv")
    keep = [c for c in a.columns if not c.startswith("time_") and not c.endswith("wall_time")]
    assert all(np.array_equal(a[c], b[c], equal_nan=True) for c in keep)
    capsys.readouterr()


def test_no_thread_is_left_behind_by_a_refused_study(tmp_path, capsys):
    before = threading.active_count()
    main(
        [
            "study",
            write(tmp_path, SHORT),
            "--vary",
            "domain.spacing=0.5,0.25",
            "--out",
            str(tmp_path / "s"),
            "--workers",
            "-1",
        ]
    )
    capsys.readouterr()
    assert threading.active_count() <= before
