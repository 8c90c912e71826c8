"""The benchmark's bookkeeping: per-step floor on the same data, phase sums, the scaling fit."""

import os

import numpy as np
import pytest

from pfemkit.studies import bench

SMALL = os.path.join(os.path.dirname(__file__), "data", "small_cut.toml")


def test_run_one_measures_step_floor_and_phases():
    spec = bench.BenchScene("small", SMALL, ("time.steps=30", "time.t_end=0.3"), steps=4)
    result = bench.run_one(spec)
    assert [r["step"] for r in result["steps"]] == [1, 2, 3, 4]
    summary = bench.summarize(result)
    for r in result["steps"]:
        assert r["delaunay"] > 0 and r["factor_solve"] > 0
        # the floor is measured on this step's data: its cloud, and a matrix of its free unknowns
        # (mixed u-p: two displacements and one pressure per meshed particle, less the fixed ones)
        assert r["floor_points"] == r["n_particles"]
        assert r["n_particles"] < r["floor_unknowns"] < 3 * r["n_particles"]
        # the measured phases never exceed the step they are part of
        assert sum(r["phases"].values()) <= r["step_time"] * 1.0001
    assert summary["n_particles"] == 147 and summary["peak_memory_mb"] > 10
    assert summary["ratio"] == pytest.approx(summary["step_time"] / summary["floor"])
    one = np.mean([r["delaunay"] for r in result["steps"]]) + np.mean([r["factor_solve"] for r in result["steps"]])
    assert summary["ratio_to_one"] == pytest.approx(summary["step_time"] / one)
    # the floor counts every Newton iteration's factorisation, the other ratio one a step
    assert summary["ratio_to_one"] > summary["ratio"]
    assert sum(summary["phases"].values()) == pytest.approx(summary["step_time"])  # "other" closes the sum
    assert summary["heat"] == 0.0  # an isothermal scene conducts nothing


def test_scaling_exponent_recovers_a_power_law():
    n = np.array([5000, 20000, 50000])
    summaries = [
        {"scene": name, "n_particles": int(k), "step_time": 3e-5 * k**1.2, "steps": 3}
        for name, k in zip(["large-5k", "large-20k", "large-50k"], n)
    ]
    summaries.append({"scene": "apfem-coarse", "n_particles": 700, "step_time": 99.0, "steps": 3})  # not in the family
    assert bench.scaling_exponent(summaries) == pytest.approx(1.2, abs=1e-12)


def test_linear_solver_default_and_solution():
    import scipy.sparse as sp

    from pfemkit.fem import linear

    assert linear.resolve("superlu") == "superlu"
    assert linear.resolve("auto", 100) == "superlu"  # small systems: SuperLU even with PARDISO installed
    expected = "pardiso" if linear.pardiso_available() else "superlu"
    assert linear.resolve("auto", linear.PARDISO_FROM) == expected
    A = sp.diags([np.full(9, -1.0), np.full(10, 4.0), np.full(9, -1.0)], [-1, 0, 1], format="csr")
    b = np.arange(10.0)
    np.testing.assert_allclose(A @ linear.spsolve(A, b, "superlu"), b, atol=1e-12)


def test_scaling_exponent_of_another_key():
    summaries = [
        {"scene": name, "n_particles": k, "step_time": 1.0, "step_time_after_first": 2e-4 * k, "steps": 3}
        for name, k in zip(["large-5k", "large-20k", "large-50k"], [5000, 20000, 50000])
    ]
    assert bench.scaling_exponent(summaries) == pytest.approx(0.0, abs=1e-12)
    assert bench.scaling_exponent(summaries, "step_time_after_first") == pytest.approx(1.0, abs=1e-12)


def test_iteration_histogram_of_known_counts():
    from pfemkit.io.records import iteration_statistics

    # five steps: the median is the third, the 95th percentile 80 % of the way from 4 to 100
    stats = iteration_statistics([4, 1, 100, 3, 2])
    assert stats == {"mean": 22.0, "median": 3.0, "p95": pytest.approx(80.8, rel=1e-12), "max": 100}
    assert iteration_statistics([]) == {}


def test_thermal_cost_compares_the_pair_per_step_and_per_iteration():
    # 0.48 s at 7.5 iterations against 0.32 s at 6: 1.5 per step, 1.2 per iteration
    hot = {"scene": "jc-thermal", "steps": 2, "error": "", "step_time": 0.48, "newton_per_step": 7.5, "heat": 0.011}
    cold = {"scene": "jc-isothermal", "steps": 2, "error": "", "step_time": 0.32, "newton_per_step": 6.0, "heat": 0.0}
    cost = bench.thermal_cost([hot, cold])
    assert cost["step_time_ratio"] == pytest.approx(1.5, rel=1e-12)
    assert cost["per_iteration_ratio"] == pytest.approx(1.2, rel=1e-12)
    assert cost["heat_ms_per_step"] == pytest.approx(11.0, rel=1e-12)
    assert bench.thermal_cost([hot]) is None  # the pair is needed
    assert bench.thermal_cost([hot, {**cold, "error": "failed"}]) is None


def test_the_isothermal_twin_runs_without_heat(tmp_path):
    spec = bench.BenchScene(
        "twin",
        "cutting_jc_steel_thermal.toml",
        ("domain.spacing=0.3", "time.steps=400", "time.t_end=1.2e-3"),
        steps=1,
        isothermal=True,
    )
    examples = os.path.join(os.path.dirname(__file__), "..", "examples")
    assert [r["heat"] for r in bench.run_one(spec, examples=examples)["steps"]] == [0.0]
    hot = bench.run_one(bench.BenchScene("hot", spec.example, spec.overrides, steps=1), examples=examples)
    assert hot["steps"][0]["heat"] > 0.0  # the same scene with its [thermal] table conducts
    assert bench.SCENES["jc-isothermal"].example == bench.SCENES["jc-thermal"].example
    assert bench.PRESETS["thermal"] == bench.THERMAL_PAIR == ("jc-thermal", "jc-isothermal")
