"""The command line writes history.csv, summary.json and a .pvd series pyvista can read."""

import json
import os

import numpy as np
import pytest

from pfemkit.cli import main
from pfemkit.io.history import History

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "examples", "cook_membrane.toml")
POINT_FIELDS = [
    "displacement",
    "velocity",
    "sigma_xx",
    "sigma_yy",
    "sigma_xy",
    "sigma_zz",
    "von_mises",
    "pressure",
    "eq_plastic_strain",
]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cook")
    code = main(
        ["run", EXAMPLE, "--out", str(out), "--overwrite", "--quiet", "--no-figures", "--set", "domain.divisions=[8,8]"]
    )
    assert code == 0
    return out


def test_history_columns(run_dir):
    h = History.read_csv(run_dir / "history.csv")
    for col in ["step", "time", "n_particles", "n_elements", "volume", "newton_iterations", "wall_time"]:
        assert col in h.columns
    for col in ["reaction_clamp_x", "reaction_clamp_y", "probe_tip_ux", "probe_tip_uy"]:
        assert col in h.columns
    assert len(h) == 10
    np.testing.assert_allclose(h["reaction_clamp_y"], -100.0 * h["time"], rtol=1e-8)
    assert np.all(np.diff(h["wall_time"]) > 0)


def test_summary(run_dir):
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["scene"] == "cook-membrane" and s["converged"] is True
    assert s["n_particles"] == 81 and s["n_elements"] == 128
    assert s["pfemkit_version"] and s["wall_time"] > 0


def test_pvd_time_series_has_every_field(run_dir):
    pv = pytest.importorskip("pyvista")
    reader = pv.get_reader(str(run_dir / "cook-membrane.pvd"))
    assert reader.time_values == [round(0.1 * k, 12) for k in range(11)]  # t = 0 and the 10 steps, clean
    reader.set_active_time_value(reader.time_values[-1])
    mesh = reader.read()[0]
    for name in POINT_FIELDS:
        assert name in mesh.point_data, name
    h = History.read_csv(run_dir / "history.csv")
    tip = np.argmin(np.linalg.norm(mesh.points[:, :2] - mesh.point_data["displacement"][:, :2] - [48, 60], axis=1))
    assert mesh.point_data["displacement"][tip, 1] == pytest.approx(h["probe_tip_uy"][-1], rel=1e-12)
    assert mesh.n_cells == 128


def test_interrupted_run_keeps_results_and_says_so(tmp_path):
    import pfemkit

    def stop_after_two(step, steps, t, row):
        if step == 2:
            raise KeyboardInterrupt

    scene = pfemkit.load_scene(EXAMPLE, ["domain.divisions=[4,4]"])
    with pytest.raises(KeyboardInterrupt):
        pfemkit.simulate(scene, out=tmp_path / "o", progress=stop_after_two)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["converged"] is False and summary["message"] == "interrupted"
    assert summary["steps_completed"] == 2
    assert len(History.read_csv(tmp_path / "o" / "history.csv")) == 2


def test_history_file_is_appended_and_equals_the_table(tmp_path):
    from pfemkit.io.history import History, HistoryWriter

    history = History()
    path = tmp_path / "history.csv"
    writer = HistoryWriter(str(path), history)
    for step in range(1, 6):
        history.append({"step": step, "volume": 1.0 / 3.0 * step, "n_inserted": 2 * step})
        writer.flush()
        assert path.read_text() == history.to_csv()  # after every step, whole and in order
    writer.flush()  # nothing new: unchanged
    assert path.read_text() == history.to_csv()
    assert History.read_csv(str(path))["volume"].tolist() == [1.0 / 3.0 * s for s in range(1, 6)]


def test_progress_eta_counts_only_the_steps_of_this_process(monkeypatch):
    import io

    from pfemkit.cli import progress

    clock = iter([0.0, 10.0, 20.0])
    monkeypatch.setattr(progress.time, "perf_counter", lambda: next(clock))
    out = io.StringIO()
    bar = progress.ProgressBar(stream=out)
    bar(81, 100, 0.81, {"newton_iterations": 5})  # resumed after step 80: one step in 10 s
    bar(90, 100, 0.90, {"newton_iterations": 5})  # ten steps in 20 s, ten to go
    assert out.getvalue().strip().endswith("elapsed 20.0s eta 20.0s")


def test_summary_has_the_newton_iteration_histogram(tmp_path):
    import json

    from conftest import STEEL, block_scene

    import pfemkit

    result = pfemkit.simulate(block_scene(STEEL, steps=3, top=-0.02), tmp_path / "o")
    recorded = json.loads((tmp_path / "o" / "summary.json").read_text())["newton_iterations"]
    per_step = result.history["newton_iterations"] + result.history["newton_failed"]
    assert recorded["max"] == int(per_step.max()) and recorded["median"] == float(np.median(per_step))
