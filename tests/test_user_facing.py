"""What a user sees of a run: units, quick-look figures, the plot command, run.log, resume, the Python API."""

import builtins
import json
import logging
import os

import numpy as np
import pytest

import pfemkit
from pfemkit.cli import main
from pfemkit.io.columns import COLUMNS, markdown_table, unit_of
from pfemkit.io.history import History
from pfemkit.plots.fields import colour_range

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CUTTING = os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml")
FOUR = ["time.steps=4", "time.t_end=0.04"]


def one_error_line(capsys, code, expected, *needles):
    err = capsys.readouterr().err
    assert code == expected, err
    said = [ln for ln in err.strip().splitlines() if not ln.startswith("pfemkit 0.")]
    assert len(said) == 1 and said[0].startswith("pfemkit: error: ") and "Traceback" not in err, err
    for needle in needles:
        assert needle in said[0], said[0]
    return said[0]


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """The README main job shortened to 4 steps, run as the README runs it (the command line)."""
    out = tmp_path_factory.mktemp("cli") / "cutting"
    sets = [a for s in FOUR for a in ("--set", s)]
    assert main(["run", CUTTING, "--out", str(out), "--quiet", *sets]) == 0
    return out


def test_every_history_column_has_a_unit_and_the_summary_and_docs_say_it(cli_run):
    columns = History.read_csv(cli_run / "history.csv").columns
    summary = json.loads((cli_run / "summary.json").read_text())
    assert list(summary["units"]) == columns
    assert summary["units"]["tool_force_x"] == "N/mm" and summary["units"]["time_linear_solve"] == "s"
    assert summary["units"]["reaction_base_x"] == "N/mm" and summary["units"]["volume"] == "mm^2"
    assert all(unit_of(c) for c in columns)
    # the steady state of the cutting force, for a cut at the scene's speed (1 mm/s)
    assert summary["cutting_speed"] == 1.0 and set(summary["cutting_force"]) >= {"mean", "steady", "window_mm"}
    assert summary["cutting_force"]["steady"] in (True, False) and summary["cutting_force"]["window_mm"][1] == 0.04
    # 0.04 mm of cut: the cut has not yet passed the edge, so there is no machined surface to read a depth off
    assert summary["cutting_force"]["cut_depth_mm"] is None
    # the six columns the review found undocumented, and every fixed one, are in docs/output.md
    with open(os.path.join(ROOT, "docs", "output.md"), encoding="utf-8") as fh:
        page = fh.read()
    assert markdown_table() in page
    for column in ("n_detached_elements", "time_assemble", "time_constitutive", "time_linear_solve", "time_contact"):
        assert f"| `{column}` |" in page
    thermal = {
        c for c, (_, meaning) in COLUMNS.items() if meaning.endswith("(with [thermal])") or "with [thermal];" in meaning
    }
    assert set(COLUMNS) - thermal <= set(columns)  # no documented column that a run does not write
    assert not thermal & set(columns)  # (tests/test_thermal_cutting.py: a thermal run writes those)
    with pytest.raises(KeyError, match="not documented"):
        unit_of("no_such_column")


def test_times_are_the_steps_the_scene_means():
    scene = pfemkit.load_scene(CUTTING)
    assert scene.time.time_of(35) == 0.35 and 35 * scene.time.dt != 0.35  # the round-off this removes
    assert [scene.time.time_of(k) for k in range(146)] == [round(0.01 * k, 12) for k in range(146)]


def test_quick_look_figures_at_the_end_of_a_run(cli_run, capsys):
    names = sorted(os.listdir(cli_run / "figures"))
    assert names == ["forces.png", "mesh.png", "volume.png"]
    for name in names:
        with open(cli_run / "figures" / name, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_colour_range_shows_the_data_and_is_symmetric_for_stresses():
    values = np.linspace(-800.0, 400.0, 1201)  # a stress field reaching -800 MPa
    low, high = colour_range(values, "sigma_xx")
    assert high == -low == pytest.approx(np.percentile(np.abs(values), 99.5))
    assert 790 < high < 800  # not the fixed +-1500 that washed the fields out
    strain = np.linspace(0.0, 2.0, 201)
    assert colour_range(strain, "eq_plastic_strain") == pytest.approx((0.01, 1.99))


def test_plot_draws_another_step_and_field(cli_run, tmp_path, capsys):
    code = main(["plot", str(cli_run), "--step", "2", "--field", "element_von_mises", "--out", str(tmp_path)])
    assert code == 0
    assert sorted(os.listdir(tmp_path)) == ["forces.png", "mesh.png", "volume.png"]


def test_plot_errors_say_what_is_wrong(cli_run, tmp_path, capsys):
    line = one_error_line(capsys, main(["plot", str(cli_run), "--field", "sigma_rr"]), 2, "sigma_rr", "von_mises")
    assert "available:" in line
    one_error_line(capsys, main(["plot", str(tmp_path / "nowhere")]), 2, "no run folder")
    one_error_line(capsys, main(["plot", str(tmp_path)]), 2, "summary.json not found")


def test_without_matplotlib_a_run_says_how_to_get_figures_and_plot_refuses(tmp_path, capsys, monkeypatch):
    import importlib.util

    real_find_spec, real_import = importlib.util.find_spec, builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("No module named 'matplotlib'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "matplotlib" else real_find_spec(n, *a))
    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    sets = ["--set", "time.steps=1", "--set", "time.t_end=0.01"]
    assert main(["run", CUTTING, "--out", str(tmp_path / "r"), "--quiet", *sets]) == 0
    err = capsys.readouterr().err
    assert "quick-look figures need matplotlib: pip install 'pfemkit[viz]'" in err and "Traceback" not in err
    assert not (tmp_path / "r" / "figures").exists()
    one_error_line(capsys, main(["plot", str(tmp_path / "r")]), 2, "pfemkit[viz]")
    one_error_line(capsys, main(["compare", CUTTING, "--out", str(tmp_path / "c")]), 2, "pfemkit[viz]")
    assert not (tmp_path / "c" / "cutting-pfem-alpha1").exists()  # refused before any scene ran


def test_resume_of_a_finished_run_says_so_and_more_steps_extend_it(cli_run, tmp_path, capsys):
    assert main(["run", CUTTING, "--out", str(cli_run), "--resume", "--set", FOUR[0], "--set", FOUR[1]]) == 0
    assert "has completed all 4 steps: nothing to resume" in capsys.readouterr().err
    # extended by 2 steps of the same length: the same history as a run of 6 steps straight away
    extended, straight = tmp_path / "extended", tmp_path / "straight"
    six = ["--set", "time.steps=6", "--set", "time.t_end=0.06", "--quiet", "--no-figures"]
    two = ["--set", "time.steps=2", "--set", "time.t_end=0.02", "--quiet", "--no-figures"]
    assert main(["run", CUTTING, "--out", str(extended), *two]) == 0
    assert main(["run", CUTTING, "--out", str(extended), "--resume", *six]) == 0
    assert main(["run", CUTTING, "--out", str(straight), *six]) == 0
    a, b = History.read_csv(extended / "history.csv"), History.read_csv(straight / "history.csv")
    kept = [c for c in a.columns if not c.startswith("time_") and c not in ("step_wall_time", "wall_time")]
    assert len(a) == len(b) == 6
    for column in kept:
        np.testing.assert_array_equal(a[column], b[column], err_msg=column)
    # another step length is refused, naming the keys and what may change
    capsys.readouterr()
    line = one_error_line(
        capsys,
        main(
            ["run", CUTTING, "--out", str(extended), "--resume", "--set", "time.steps=12", "--set", "time.t_end=0.07"]
        ),
        2,
        "time.steps",
    )
    assert "step length stays the same" in line


def test_a_ramped_load_is_not_extended(tmp_path, capsys):
    """Cook's membrane follows the default ramp to t_end: more steps would load it differently."""
    cook = os.path.join(ROOT, "examples", "cook_membrane.toml")
    small = ["--set", "domain.divisions=[4,4]", "--quiet", "--no-figures"]
    assert main(["run", cook, "--out", str(tmp_path), "--set", "time.steps=2", *small]) == 0
    capsys.readouterr()
    code = main(["run", cook, "--out", str(tmp_path), "--resume", "--set", "time.steps=3", *small])
    line = one_error_line(capsys, code, 2, "time.steps")
    assert "step length" not in line


def test_run_log_from_the_api_without_flooding_the_application_log(tmp_path, caplog):
    scene = pfemkit.load_scene(CUTTING, ["time.steps=2", "time.t_end=0.02", "output.vtk=false"])
    before = logging.getLogger("pfemkit").level
    with caplog.at_level(logging.WARNING):
        pfemkit.simulate(scene, out=tmp_path)
    log = (tmp_path / "run.log").read_text()
    assert log.count("newton converged") == 2 and "DEBUG pfemkit.fem.newton: newton it 0" in log
    assert not [r for r in caplog.records if r.levelno < logging.WARNING]
    assert logging.getLogger("pfemkit").level == before  # restored after the run


def test_derive_makes_a_new_validated_scene():
    base = pfemkit.load_scene(CUTTING)
    alpha2 = pfemkit.derive(
        base, {"name": "alpha2", "strategies.boundary": {"kind": "alpha-2"}, "boundary[0].velocity": [2.0, 0.0]}
    )
    assert alpha2.strategies["boundary"].name == "alpha-2" and alpha2.name == "alpha2"
    assert alpha2.boundaries[0].components[0].value == 2.0
    assert base.strategies["boundary"].name == "alpha-1" and base.source["boundary"][0]["velocity"] == [1.0, 0.0]
    with pytest.raises(pfemkit.SceneError, match="did you mean 'yield_stress'"):
        pfemkit.derive(base, {"material.yeild_stress": 400.0})
    with pytest.raises(pfemkit.SceneError, match=r"scene key 'a\.\.b': is not a key path"):
        pfemkit.derive(base, {"a..b": 1.0})


def test_compare_from_python_returns_its_table_and_figures(tmp_path):
    base = pfemkit.load_scene(CUTTING, ["time.steps=3", "time.t_end=0.03"])
    apfem = pfemkit.derive(base, {"name": "apfem", "strategies.refine": "gauss-point"})
    result = pfemkit.compare([base, apfem], tmp_path)
    assert [r["scene"] for r in result.rows] == ["cutting-pfem-alpha1", "apfem"]
    assert [r["variant"] for r in result.rows] == ["PFEM", "A-PFEM"]
    assert result.table == str(tmp_path / "comparison.md") and os.path.exists(result.table)
    assert {os.path.basename(p) for p in result.figures} >= {"sigma_xx.png", "volume.png", "force_and_time.png"}
    assert all(os.path.exists(p) for p in result.figures)
    # one run.log per scene, none at the top
    assert all((tmp_path / name / "run.log").exists() for name in ("cutting-pfem-alpha1", "apfem"))
    assert not (tmp_path / "run.log").exists()
    with pytest.raises(pfemkit.SceneError, match="two scenes of the comparison are named 'apfem'"):
        pfemkit.compare([apfem, apfem], tmp_path / "twice")


def test_every_example_scene_is_valid():
    import glob

    scenes = sorted(glob.glob(os.path.join(ROOT, "examples", "*.toml")))
    assert len(scenes) >= 10
    for path in scenes:
        assert pfemkit.load_scene(path).time.steps >= 1, path
