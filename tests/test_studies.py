"""The comparison and the work-precision study, on short runs."""

import csv
import json
import os

import numpy as np
import pytest

import pfemkit
from pfemkit.studies.compare import claims, compare
from pfemkit.studies.reference import unequal_cut_depths, unsteady_runs
from pfemkit.studies.work_precision import family, interpolate, sample_points, study

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")
SHORT = ["time.steps=20", "time.t_end=0.2", "output.every=10"]


def test_interpolation_is_exact_for_linear_fields():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    values = 2.0 + 3.0 * pts[:, 0] - pts[:, 1]
    q = np.array([[0.2, 0.3], [0.9, 0.8], [2.0, 2.0]])
    out = interpolate(pts, tri, values, q)
    np.testing.assert_allclose(out[:2], 2.0 + 3.0 * q[:2, 0] - q[:2, 1])
    assert np.isnan(out[2])


def test_interpolation_outside_takes_the_nearest_element_clipped():
    from pfemkit.mesh.interpolation import p1_interpolate

    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    values = 2.0 + 3.0 * pts[:, 0] - pts[:, 1]
    q = np.array([[0.2, 0.3], [1.5, 0.5], [0.5, -0.2]])
    out = p1_interpolate(pts, tri, values, q, outside="nearest")
    assert out[0] == pytest.approx(2.0 + 0.6 - 0.3, rel=1e-14)
    # (1.5, 0.5) has weights (0.5, 1, -0.5) in the second element: clipped and renormalised to
    # (1/3, 2/3, 0), the point (1, 2/3); (0.5, -0.2) has (0.7, 0.5, -0.2) in the first: (0.4167, 0)
    assert out[1] == pytest.approx(2.0 + 3.0 - 2.0 / 3.0, rel=1e-14)
    assert out[2] == pytest.approx(2.0 + 3.0 * 0.5 / 1.2, rel=1e-14)
    with pytest.raises(ValueError, match="outside must be one of"):
        p1_interpolate(pts, tri, values, q, outside="zero")


def test_family_sets_the_variant_and_the_value():
    runs = family(os.path.join(EXAMPLES, "cutting_apfem_alpha2.toml"), "domain.spacing", [0.2, 0.1], ["pfem", "apfem"])
    assert [(r.variant, r.value) for r in runs] == [("pfem", 0.2), ("pfem", 0.1), ("apfem", 0.2), ("apfem", 0.1)]
    assert runs[0].source["strategies"]["refine"] == "none"
    assert runs[2].source["strategies"]["refine"]["kind"] == "gauss-point"  # the scene's own options kept
    assert runs[3].source["domain"]["spacing"] == 0.1
    assert len({r.source["name"] for r in runs}) == 4
    # the adaptive variant: the size field at a quarter of the element size, a valid scene at every spacing
    adaptive = family(os.path.join(EXAMPLES, "cutting_apfem_alpha2.toml"), "domain.spacing", [0.1], ["adaptive"])
    assert adaptive[0].source["strategies"]["refine"] == {"kind": "size-field", "edge_fraction": 0.25}
    assert pfemkit.load_scene(adaptive[0].source).strategies["refine"].name == "size-field"
    with pytest.raises(pfemkit.PfemkitError, match="allowed: pfem, apfem, adaptive"):
        family(os.path.join(EXAMPLES, "cutting_apfem_alpha2.toml"), "domain.spacing", [0.1], ["uniform"])


def test_a_family_that_cuts_different_depths_is_named():
    # measured (docs/convergence.md): PFEM at 0.1, 0.0692 and 0.05 cut 0.50, 0.485 and 0.45 mm
    rows = [
        {"variant": "pfem", "value": h, "cut_depth": d} for h, d in ((0.1, 0.5012), (0.0692, 0.485), (0.05, 0.4502))
    ]
    rows += [{"variant": "apfem", "value": h, "cut_depth": d} for h, d in ((0.1, 0.4512), (0.05, 0.4499))]
    note = unequal_cut_depths(rows)
    assert note.startswith("pfem took depths of cut 0.501, 0.485, 0.450 mm") and "apfem" not in note
    # within 1 %, or nothing to compare: no warning
    assert unequal_cut_depths(rows[3:]) == ""
    assert unequal_cut_depths([{"variant": "pfem", "value": 0.1, "cut_depth": float("nan")}] + rows[:1]) == ""


def test_the_runs_that_did_not_reach_a_steady_force_are_named():
    rows = [
        {"variant": "pfem", "value": 0.1, "converged": True, "steady": True, "steady_change_percent": 0.4},
        {"variant": "pfem", "value": 0.05, "converged": True, "steady": False, "steady_change_percent": 2.46},
        {"variant": "apfem", "value": 0.1, "converged": True, "steady": False, "steady_change_percent": -1.5},
        {"variant": "apfem", "value": 7.0, "converged": False, "message": "scene key 'domain.spacing' ..."},
    ]
    note = unsteady_runs(rows)
    assert note.endswith("pfem 0.05 (+2.5 %), apfem 0.1 (-1.5 %)") and "7" not in note
    assert unsteady_runs(rows[:1]) == ""


def test_claims_are_read_off_the_table():
    rows = [
        {"variant": "PFEM", "alpha_shape": "alpha-1", "roughness_final": 0.5, "poor_share_below_20deg": 0.2},
        {"variant": "A-PFEM", "alpha_shape": "alpha-1", "roughness_final": 0.3, "poor_share_below_20deg": 0.25},
    ]
    (rough, rough_ok, _), (poor, poor_ok, _) = claims(rows)
    assert "rougher" in rough and rough_ok
    assert "poor" in poor and not poor_ok
    holes = [
        {"variant": "PFEM", "alpha_shape": "alpha-2", "spurious_holes_max": 2, "poor_share_below_20deg": 0.1},
        {"variant": "A-PFEM", "alpha_shape": "alpha-2", "spurious_holes_max": 0, "poor_share_below_20deg": 0.0},
    ]
    (hole, hole_ok, _), (_, poor2_ok, _) = claims(holes)
    assert "hole" in hole and hole_ok and poor2_ok


@pytest.mark.slow
def test_compare_writes_the_table_and_figures(tmp_path):
    scenes = [
        pfemkit.load_scene(os.path.join(EXAMPLES, name), SHORT)
        for name in ("cutting_pfem_alpha1.toml", "cutting_apfem_alpha1.toml")
    ]
    rows, checked = compare(scenes, str(tmp_path))
    assert [r["variant"] for r in rows] == ["PFEM", "A-PFEM"]
    assert rows[0]["particles_final"] == rows[0]["particles_initial"] == 560
    assert rows[1]["particles_final"] >= rows[1]["particles_initial"] == 693
    for r in rows:
        assert r["cutting_force_mean"] > 0 and abs(r["volume_drift_percent"]) < 1.0
        # the table's force is the history's mean over the window the table names
        start, end = (float(v) for v in r["force_window"].removeprefix("t = ").split(" .. "))
        h = pfemkit.io.history.History.read_csv(tmp_path / r["scene"] / "history.csv")
        window = (h["time"] >= start - 1e-9) & (h["time"] <= end + 1e-9)
        assert r["cutting_force_mean"] == pytest.approx(h["tool_force_x"][window].mean(), rel=1e-3)
    for name in ("comparison.csv", "comparison.md", "volume.png", "sigma_xx.png", "force_and_time.png",
                 "mesh_cutting-pfem-alpha1.png", "mesh_cutting-apfem-alpha1.png"):  # fmt: skip
        assert (tmp_path / name).stat().st_size > 0, name
    assert len(checked) == 2  # roughness and poor elements (alpha-1 pair)
    # a rerun reuses both finished runs (same scene hash): nothing is simulated again
    mtime = (tmp_path / "cutting-pfem-alpha1" / "history.csv").stat().st_mtime
    compare(scenes, str(tmp_path))
    assert (tmp_path / "cutting-pfem-alpha1" / "history.csv").stat().st_mtime == mtime
    # a run written before history had the hole column is not reused: the table's holes come from it
    legacy = tmp_path / "cutting-apfem-alpha1" / "history.csv"
    header, rest = legacy.read_text().split("\n", 1)
    legacy.write_text(header.replace(",spurious_holes", ",old_column") + "\n" + rest)
    rows_again, _ = compare(scenes, str(tmp_path))
    assert "spurious_holes" in legacy.read_text().split("\n", 1)[0].split(",")
    assert (tmp_path / "cutting-pfem-alpha1" / "history.csv").stat().st_mtime == mtime
    assert rows_again[1]["spurious_holes_max"] == rows[1]["spurious_holes_max"]  # deterministic rerun


@pytest.mark.slow
def test_work_precision_study_on_a_local_cluster(tmp_path):
    base = pfemkit.load_scene(os.path.join(EXAMPLES, "cutting_apfem_alpha2.toml"), SHORT).source
    # short cuts on purpose; spacing 7 is larger than the workpiece: that member fails, the study goes on
    spacings = [0.2, 0.16, 0.13, 0.1, 7.0]
    out = str(tmp_path / "study")
    result = study(base, "domain.spacing", spacings, ["pfem", "apfem"], out, workers=2)
    rows, ref = result.rows, result.reference
    assert len(rows) == 10
    failed = [r for r in rows if not r["converged"]]
    assert [r["value"] for r in failed] == [7.0, 7.0] and all("domain.spacing" in r["message"] for r in failed)
    good = [r for r in rows if r["converged"]]
    assert len(good) == 8
    # the force reference: the extrapolated force of the monotone variant with the smaller GCI, else the finest PFEM run
    grids = {v: g["cutting_force"] for v, g in result.convergence.items()}
    monotone = {v: g for v, g in grids.items() if g.plausible}
    if monotone:
        best = min(monotone, key=lambda v: monotone[v].gci_fine)
        assert ref["force_reference"] == "extrapolated" and ref["variant"] == best
        assert ref["cutting_force"] == monotone[best].extrapolated and ref["value"] == 0.1
    else:  # then the force per depth of cut, extrapolated and taken at the scene's depth, if one converges
        per_depth = {
            v: g["specific_cutting_force"] for v, g in result.convergence.items() if "specific_cutting_force" in g
        }
        plausible = {v: g for v, g in per_depth.items() if g.plausible}
        if plausible:
            best = min(plausible, key=lambda v: plausible[v].gci_fine)
            assert ref["force_reference"] == "extrapolated per depth of cut" and ref["variant"] == best
            assert ref["cutting_force"] == pytest.approx(plausible[best].extrapolated * 0.45, rel=1e-12)
        else:
            assert ref["force_reference"] == "finest run" and (ref["variant"], ref["value"]) == ("pfem", 0.1)
    for r in good:  # the force per depth of cut the run took, and the depth the scene asks for
        assert r["nominal_depth"] == 0.45
        if np.isfinite(r["cut_depth"]):
            assert r["specific_cutting_force"] == pytest.approx(r["cutting_force"] / r["cut_depth"], rel=1e-12)
        else:  # the cut has not passed the edge: no depth yet
            assert np.isnan(r["specific_cutting_force"])
    report = json.loads(open(os.path.join(out, "convergence.json")).read())
    assert report["reference"]["force_reference"] == ref["force_reference"]
    assert report["variants"]["pfem"]["cutting_force"]["spacings"] == [0.1, 0.13, 0.16, 0.2]
    for r in good:  # each error against the reference's force, as the table states it
        assert r["force_error"] == pytest.approx(abs(r["cutting_force"] - ref["cutting_force"]) / ref["cutting_force"])
        # steady or not as the run's own summary judged it
        summary = json.loads(open(os.path.join(r["directory"], "summary.json")).read())["cutting_force"]
        assert r["steady"] == summary["steady"] and r["steady_change_percent"] == pytest.approx(
            summary["change_percent"]
        )
    with open(os.path.join(out, "study.csv"), newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 10 and os.path.getsize(os.path.join(out, "work_precision.png")) > 0
    pfem = sorted((r["value"], r["n_particles"]) for r in good if r["variant"] == "pfem")
    assert all(a[1] > b[1] for a, b in zip(pfem, pfem[1:]))  # a finer spacing, more particles
    # cached by scene hash: a second study reuses every finished run
    again, _ = study(base, "domain.spacing", spacings, ["pfem", "apfem"], out, workers=2)
    assert all(r["reused"] for r in again if r["converged"])
    # six points ahead of the tool's lowest vertex (1, 0.5): 0.3, 0.6, 0.9 back, 0.15 below and above
    expected = [[1.0 - dx, 0.5 + dy] for dx in (0.3, 0.6, 0.9) for dy in (-0.15, 0.15)]
    np.testing.assert_allclose(sample_points(np.array([[1.0, 0.5], [2.0, 0.5], [2.0, 1.0]])), expected)


def test_variants_with_an_extension_are_told_apart():
    from pfemkit.plugins import PartSpec
    from pfemkit.studies.compare import variant_of

    def parts(**given):
        return {k: PartSpec(k, name, options) for k, (name, options) in given.items()}

    paper = parts(boundary=("alpha-2", {"alpha": 1.3}), refine=("gauss-point", {}))
    assert variant_of(paper) == ("A-PFEM", "alpha-2")
    assert variant_of(parts(boundary=("alpha-1", {}))) == ("PFEM", "alpha-1")
    at_tool = parts(boundary=("alpha-2", {}), refine=("gauss-point", {"at_tool": True}))
    assert variant_of(at_tool) == ("A-PFEM, extended", "alpha-2")
    assert variant_of(parts(boundary=("alpha-1", {"fill_cavities": 5.3}))) == ("PFEM, extended", "alpha-1")
    off = parts(boundary=("alpha-1", {"fill_cavities": 0.0}), refine=("gauss-point", {"at_tool": False}))
    assert variant_of(off) == ("A-PFEM", "alpha-1")
    assert variant_of({}) == ("FEM", "-")
    # a run read back from its records knows the same
    scene = pfemkit.load_scene(os.path.join(EXAMPLES, "cutting_apfem_extended_alpha2.toml"))
    assert variant_of(scene.strategies) == ("A-PFEM, extended", "alpha-2")
    # the claims compare the paper's variants only
    rows = [
        {"variant": "PFEM", "alpha_shape": "alpha-2", "spurious_holes_max": 2, "poor_share_below_20deg": 0.1},
        {"variant": "A-PFEM", "alpha_shape": "alpha-2", "spurious_holes_max": 0, "poor_share_below_20deg": 0.0},
        {
            "variant": "A-PFEM, extended",
            "alpha_shape": "alpha-2",
            "spurious_holes_max": 3,
            "poor_share_below_20deg": 0.5,
        },
    ]
    assert [ok for _, ok, _ in claims(rows)] == [True, True]


@pytest.mark.parametrize("alpha", [1, 2])
def test_extended_examples_differ_from_the_paper_scenes_only_in_the_two_extensions(alpha):
    base = pfemkit.load_scene(os.path.join(EXAMPLES, f"cutting_apfem_alpha{alpha}.toml")).source
    extended = pfemkit.load_scene(os.path.join(EXAMPLES, f"cutting_apfem_extended_alpha{alpha}.toml")).source
    assert "at_tool" not in base["strategies"]["refine"] and extended["strategies"]["refine"]["at_tool"] is True
    assert "fill_cavities" not in base["strategies"]["boundary"]
    assert extended["strategies"]["boundary"].pop("fill_cavities") == 5.3
    for source in (base, extended):
        source.pop("name")
        source["strategies"].pop("refine")
    assert base == extended


@pytest.mark.slow  # two A-PFEM runs of the example script and the example (about 8 s)
def test_the_ensemble_cases_are_the_extended_scene():
    """volume_ensemble.py's at_tool and fill_cavities overrides give the extended example's run."""
    import sys

    sys.path.insert(0, EXAMPLES)
    import volume_ensemble

    short = ["time.steps=10", "time.t_end=0.1"]
    row = volume_ensemble.run_case(("cutting_apfem_alpha2.toml", True, 0.0, 5.3), short)
    h = pfemkit.simulate(
        pfemkit.load_scene(os.path.join(EXAMPLES, "cutting_apfem_extended_alpha2.toml"), short)
    ).history
    assert row["inserted"] == int(h["n_inserted"].sum()) > 0
    assert row["drift_percent"] == pytest.approx(100.0 * (h["volume"][-1] / h["volume"][0] - 1.0), rel=1e-12)
    assert row["cutting_force"] == pytest.approx(
        h["tool_force_x"][5:].mean(), rel=1e-12
    )  # the last half after contact (first contact in step 1, t = 0.01: from t = 0.055 on)
    with pytest.raises(SystemExit):
        volume_ensemble.main(["--scenes", "no_such_scene.toml"])


def test_compare_without_matplotlib_says_so_before_any_run(tmp_path, monkeypatch, capsys):
    import sys

    from pfemkit.cli import main

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if the viz extra were not installed
    scene = os.path.join(EXAMPLES, "cutting_pfem_alpha1.toml")
    code = main(["compare", scene, "--out", str(tmp_path / "c"), "--set", "time.steps=2", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "pfemkit[viz]" in err and "Traceback" not in err
    assert not (tmp_path / "c" / "cutting-pfem-alpha1").exists()  # nothing ran


def test_compare_set_applies_to_every_scene(tmp_path):
    from pfemkit.studies.compare import run_scenes

    names = ("cutting_pfem_alpha1.toml", "cutting_apfem_alpha1.toml")
    records = run_scenes(
        [os.path.join(EXAMPLES, n) for n in names], str(tmp_path), overrides=["time.steps=2", "time.t_end=0.02"]
    )
    assert [len(r.history) for r in records] == [2, 2] and [r.summary["steps_requested"] for r in records] == [2, 2]


def test_an_interrupted_study_member_goes_on_from_its_checkpoint(tmp_path):
    """A member whose run stopped short (here: 6 of its 12 steps, the same step length) is resumed by the
    study, not started again, and ends as the uninterrupted member does; a finished one is reused."""
    from pfemkit.io.history import History
    from pfemkit.studies.work_precision import run_member

    source = pfemkit.load_scene(
        os.path.join(os.path.dirname(__file__), "data", "small_cut.toml"), ["time.steps=12", "time.t_end=0.12"]
    ).source
    whole = run_member(source, str(tmp_path / "whole"))
    assert whole["converged"] and not whole["resumed"] and not whole["reused"]
    short = pfemkit.load_scene(source, ["time.steps=6", "time.t_end=0.06"])
    pfemkit.simulate(short, tmp_path / "member")
    resumed = run_member(source, str(tmp_path / "member"))
    assert resumed["converged"] and resumed["resumed"] and not resumed["reused"]
    a, b = (History.read_csv(str(tmp_path / d / "history.csv")) for d in ("whole", "member"))
    assert len(b) == 12
    for column in ("tool_force_x", "tool_force_y", "volume", "n_particles", "newton_iterations"):
        np.testing.assert_array_equal(a[column], b[column])
    assert resumed["cutting_force"] == whole["cutting_force"]
    again = run_member(source, str(tmp_path / "member"))
    assert again["reused"] and not again["resumed"]
    # another scene in the same directory is not resumed: it starts again
    other = pfemkit.load_scene(source, ["material.yield_stress=500.0"]).source
    fresh = run_member(other, str(tmp_path / "member"))
    assert fresh["converged"] and not fresh["resumed"] and not fresh["reused"]


def test_the_path_spread_paths_leave_the_cloud_s_rows_and_the_physics_alone():
    """path_spread.py's `cloud` path is the same grid half a column to the left; `tight` and `tool` as documented."""
    import sys

    sys.path.insert(0, EXAMPLES)
    import path_spread

    path = os.path.join(EXAMPLES, "cutting_adaptive_steady_alpha1.toml")
    scene = pfemkit.load_scene(path)
    shifted = pfemkit.load_scene(path, path_spread.path_overrides(scene, "cloud"))
    p, q = scene.domain.points, shifted.domain.points
    columns = int(round(10.0 / 0.0887))
    assert len(p) == len(q)
    order_p, order_q = np.lexsort((p[:, 0], p[:, 1])), np.lexsort((q[:, 0], q[:, 1]))
    np.testing.assert_allclose(q[order_q, 1], p[order_p, 1], atol=1e-12)  # the rows stay
    np.testing.assert_allclose(q[order_q, 0], p[order_p, 0] - 0.5 * 10.0 / columns, atol=1e-12)
    tight = pfemkit.load_scene(path, path_spread.path_overrides(scene, "tight"))
    assert tight.solver.residual_tolerance == pytest.approx(0.01 * scene.solver.residual_tolerance, rel=1e-12)
    assert tight.solver.increment_tolerance == pytest.approx(0.01 * scene.solver.increment_tolerance, rel=1e-12)
    tool = pfemkit.load_scene(path, path_spread.path_overrides(scene, "tool"))
    assert tool.source["tool"]["edge_x"] - scene.source["tool"]["edge_x"] == pytest.approx(1e-7, rel=1e-6)
    unstructured = pfemkit.load_scene(os.path.join(EXAMPLES, "cook_membrane.toml"))
    with pytest.raises(ValueError, match="grid"):
        path_spread.path_overrides(unstructured, "cloud")
    with pytest.raises(SystemExit):
        path_spread.main([path, "--paths", "as-is,sideways"])
    rows = [{"converged": True, "cutting_force": f} for f in (396.0, 394.0, 392.0)]
    mean, std, half = path_spread.spread(rows)["cutting_force"]
    assert (mean, std, half) == pytest.approx((394.0, 2.0, 100.0 * 2.0 / 394.0), rel=1e-12)
