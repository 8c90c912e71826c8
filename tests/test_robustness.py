"""Stiff and extreme cases (examples/robustness_matrix.py): converge or stop cleanly; never NaN; units."""

import copy
import math
import os
import sys

import numpy as np
import pytest

import pfemkit
from pfemkit.io.vtk import read_pvd

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "examples"))
import robustness_matrix as matrix  # noqa: E402


def _params():
    for name, (_, slow) in matrix.CASES.items():
        yield pytest.param(name, marks=[pytest.mark.slow] if slow else [], id=name)


# the measured outcome of every case (docs/robustness.md): a regression to a clean stop fails
# (E/sigma_Y = 1e6 converges since the classical retry; the one step of 1 mm since the shifted correction)
STOPS = set()


@pytest.mark.parametrize("name", list(_params()))
def test_case_converges_or_stops_cleanly(name, tmp_path):
    import meshio

    result, row = matrix.run_case(name, out=tmp_path / "run")
    assert result.converged == (name not in STOPS), result.message
    if not result.converged:
        assert "is the floor" in result.message, result.message  # stopped by the step controller
        assert (tmp_path / "run" / "checkpoint.npz").is_file()
    h = result.history
    from pfemkit.io.columns import MEASURED_WHEN_POSSIBLE

    measured = [c for c in h.columns if c not in MEASURED_WHEN_POSSIBLE]  # those are nan where there is no chip
    assert all(np.all(np.isfinite(h[c])) for c in measured)
    series = tmp_path / "run" / "case.pvd"
    for _, vtu in read_pvd(series) if series.exists() else []:  # none if no step completed
        mesh = meshio.read(vtu)
        for values in mesh.point_data.values():
            assert np.all(np.isfinite(values)), vtu
    if result.converged:
        assert len(h) == matrix.case_scene(name)["time"]["steps"]
        assert abs(row["volume_drift"]) < 0.02, row


def _in_si(scene):
    """The mm-N-MPa scene in m-N-Pa."""
    s = copy.deepcopy(scene)
    length, stress = 1e-3, 1e6
    for key in ("E", "yield_stress", "hardening_modulus"):
        s["material"][key] *= stress
    d = s["domain"]
    d["rectangle"] = {k: [v * length for v in vals] for k, vals in d["rectangle"].items()}
    d["spacing"] *= length
    for key in ("edge_radius", "depth_of_cut", "edge_x"):
        s["tool"][key] *= length
    s["boundary"][0]["velocity"] = [v * length for v in s["boundary"][0]["velocity"]]
    return s


def test_units_mm_and_si_give_the_same_forces_and_stresses():
    scene = matrix.base_scene()
    scene["domain"]["layout"] = "unstructured"  # a grid's cocircular squares make Delaunay ambiguous
    scene.pop("output")
    mm = pfemkit.simulate(scene)
    si = pfemkit.simulate(_in_si(scene))
    assert mm.converged and si.converged
    assert np.array_equal(mm.history["n_elements"], si.history["n_elements"])
    for column in ("tool_force_x", "tool_force_y", "reaction_base_x", "reaction_base_y"):
        a, b = mm.history[column], si.history[column] / 1e3  # N/m -> N/mm
        assert np.max(np.abs(b - a)) <= 1e-6 * np.max(np.abs(a)), column
    assert np.max(np.abs(mm.history["tool_force_x"])) > 50.0  # the tool really cut
    np.testing.assert_allclose(si.history["volume"] / 1e-6, mm.history["volume"], rtol=1e-9)
    scale = np.max(np.abs(mm.stress))
    assert np.max(np.abs(si.stress / 1e6 - mm.stress)) <= 1e-6 * scale
    assert math.isclose(scale, np.max(np.abs(si.stress)) / 1e6, rel_tol=1e-6)
