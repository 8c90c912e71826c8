"""Grid convergence (pfemkit.studies.convergence) on sequences with known answers."""

import math

import pytest

from pfemkit.studies.convergence import Behaviour, grid_convergence, observed_order


def power_law(f0, c, p, spacings):
    return [f0 + c * h**p for h in spacings]


@pytest.mark.parametrize("p", [1.0, 1.5, 2.0])
def test_constant_ratio_recovers_the_order_and_the_limit(p):
    h = [0.1, 0.05, 0.025, 0.0125]
    g = grid_convergence(h, power_law(300.0, 400.0, p, h))
    assert g.behaviour is Behaviour.MONOTONE
    assert g.order == pytest.approx(p, rel=1e-12)
    assert g.extrapolated == pytest.approx(300.0, rel=1e-12)
    # GCI21 = 1.25 |f1 - f2| / f1 / (2^p - 1), by hand
    f1, f2 = 300.0 + 400.0 * 0.0125**p, 300.0 + 400.0 * 0.025**p
    assert g.gci_fine == pytest.approx(1.25 * abs(f1 - f2) / f1 / (2**p - 1), rel=1e-12)
    # an exact power law is in the asymptotic range: GCI32 / (r^p GCI21) = f1 / f2
    assert g.asymptotic_ratio == pytest.approx(f1 / f2, rel=1e-10)


def test_varying_ratio_needs_the_iteration():
    """Celik's q(p) term: with r21 != r32 the plain log ratio is wrong, the fixed point is exact."""
    h = [0.035, 0.05, 0.08]
    f = power_law(250.0, -900.0, 1.3, h)
    g = grid_convergence(h, f)
    assert g.order == pytest.approx(1.3, rel=1e-9)
    assert g.extrapolated == pytest.approx(250.0, rel=1e-9)
    naive = math.log(abs((f[2] - f[1]) / (f[1] - f[0]))) / math.log(h[1] / h[0])
    assert abs(naive - 1.3) > 0.05  # the iteration matters here


def test_order_of_the_input_does_not_matter():
    h = [0.1, 0.05, 0.025]
    f = power_law(1.0, 1.0, 2.0, h)
    a, b = grid_convergence(h, f), grid_convergence(h[::-1], f[::-1])
    assert (a.order, a.extrapolated, a.gci_fine) == (b.order, b.extrapolated, b.gci_fine)
    assert a.spacings == (0.025, 0.05, 0.1)


def test_oscillation_is_reported_not_extrapolated():
    """The README scene's old figures: 338 / 303 / 349 N/mm at spacing 0.1 / 0.05 / 0.02."""
    g = grid_convergence([0.1, 0.05, 0.02], [338.0, 303.0, 349.0])
    assert g.behaviour is Behaviour.OSCILLATORY
    assert math.isnan(g.extrapolated) and math.isnan(g.gci_fine)
    # the oscillation bounds it instead: half the range of the three, over the finest (349)
    assert g.oscillation == pytest.approx(0.5 * (349.0 - 303.0) / 349.0, rel=1e-14)
    assert g.as_dict()["oscillation_percent"] == pytest.approx(100.0 * 23.0 / 349.0, rel=1e-14)
    assert g.describe() == "oscillatory: within +-6.59 % over the three finest (half their range)"
    # only the three finest count: a fourth, coarser value far off does not widen it
    assert grid_convergence([0.2, 0.1, 0.05, 0.02], [500.0, 338.0, 303.0, 349.0]).oscillation == g.oscillation
    assert math.isnan(grid_convergence([0.1, 0.05, 0.025], power_law(1.0, 1.0, 2.0, [0.1, 0.05, 0.025])).oscillation)


def test_converged_and_too_few():
    assert grid_convergence([0.1, 0.05, 0.025], [2.0, 2.0, 2.0]).behaviour is Behaviour.CONVERGED
    assert grid_convergence([0.1, 0.05], [2.0, 1.0]).behaviour is Behaviour.TOO_FEW
    with pytest.raises(ValueError, match="spacings must differ"):
        grid_convergence([0.1, 0.1, 0.05], [1.0, 2.0, 3.0])


def test_observed_order_is_symmetric_in_the_sign_of_the_error():
    """A sequence from below and its mirror from above have the same order."""
    h = [0.02, 0.03, 0.05]
    up, down = power_law(0.0, 5.0, 1.7, h), power_law(0.0, -5.0, 1.7, h)
    assert observed_order(*up, 1.5, 5 / 3)[0] == pytest.approx(observed_order(*down, 1.5, 5 / 3)[0], rel=1e-14)
    assert observed_order(*up, 1.5, 5 / 3)[0] == pytest.approx(1.7, rel=1e-9)


def test_study_errors_are_measured_against_the_extrapolated_force():
    """The study's reference: the monotone variant with the smallest GCI, extrapolated; else the finest PFEM run."""
    from pfemkit.studies.reference import add_errors, convergence

    def row(variant, value, force):
        return {"variant": variant, "value": value, "converged": True, "cutting_force": force,
                "thrust_force": -0.2 * force, "chip_thickness": float("nan"), "shear_angle": 30.0,
                "sigma_xx": [1.0, 2.0]}  # fmt: skip

    h = [0.2, 0.1, 0.05, 0.025]
    rows = [row("pfem", v, f) for v, f in zip(h, power_law(300.0, 200.0, 1.0, h))]
    rows += [row("apfem", v, f) for v, f in zip(h, power_law(300.0, 100.0, 2.0, h))]
    grids = convergence(rows)
    assert set(grids["pfem"]) == {"cutting_force", "thrust_force", "shear_angle"}  # no chip thickness measured
    ref = add_errors(rows, grids)
    assert ref["force_reference"] == "extrapolated" and ref["variant"] == "apfem"  # second order: the smaller GCI
    assert ref["cutting_force"] == pytest.approx(300.0, rel=1e-12)
    finest = min(rows, key=lambda r: (r["variant"] != "pfem", r["value"]))
    assert finest["force_error"] == pytest.approx(200.0 * 0.025 / 300.0, rel=1e-9)
    # oscillating forces in both variants: back to the finest PFEM run
    for r, f in zip(rows, [338.0, 303.0, 349.0, 320.0] * 2):
        r["cutting_force"] = f
    ref = add_errors(rows)
    assert ref["force_reference"] == "finest run" and (ref["variant"], ref["value"]) == ("pfem", 0.025)
    assert ref["cutting_force"] == 320.0


def test_growing_differences_are_divergence_not_an_order():
    """|ln| hides the sign: f = 1 / h gives |p| = 1 from the same formula, and is no convergence."""
    h = [0.1, 0.05, 0.025]
    g = grid_convergence(h, [1.0 / v for v in h])
    assert g.behaviour is Behaviour.DIVERGENT and g.order == pytest.approx(-1.0, rel=1e-12)
    assert math.isnan(g.extrapolated) and math.isnan(g.gci_fine)
    assert observed_order(40.0, 20.0, 10.0, 2.0, 2.0)[0] == pytest.approx(-1.0, rel=1e-12)


def test_an_order_far_from_the_method_s_is_flagged():
    """The shear angles of one A-PFEM series (29.41, 27.59, 25.79 deg at 0.1, 0.0707, 0.05): p = 0.036."""
    g = grid_convergence([0.1, 0.0707, 0.05], [29.408, 27.586, 25.788])
    assert g.behaviour is Behaviour.MONOTONE and g.order < 0.5 and not g.plausible
    assert g.as_dict()["order_plausible"] is False
    assert g.describe().endswith("(order outside 0.5-4: not in the asymptotic range)")
    assert grid_convergence([0.1, 0.05, 0.025], power_law(1.0, 1.0, 2.0, [0.1, 0.05, 0.025])).plausible


def test_where_the_depth_of_cut_converges_too_the_reference_is_the_force_per_depth_at_the_scene_s_depth():
    """F_c = k(h) d(h): the force per depth k converges at order 2 to 900 N/mm^2 while each cloud cuts
    d(h) = 0.45 (1 - h / 2). F_c alone then has an order of 0.29 (not plausible); the reference is k's
    extrapolation times the scene's depth, 405 N/mm."""
    from pfemkit.studies.reference import add_errors, convergence

    h = [0.2, 0.1, 0.05, 0.025]
    rows = []
    for v in h:
        k, depth = 900.0 * (1.0 + 2.0 * v**2), 0.45 * (1.0 - 0.5 * v)
        rows.append({"variant": "adaptive", "value": v, "converged": True, "cutting_force": k * depth,
                     "thrust_force": -30.0, "chip_thickness": float("nan"), "shear_angle": 25.0, "cut_depth": depth,
                     "specific_cutting_force": k, "nominal_depth": 0.45, "sigma_xx": [1.0]})  # fmt: skip
    grids = convergence(rows)
    force, specific = grids["adaptive"]["cutting_force"], grids["adaptive"]["specific_cutting_force"]
    assert (
        force.behaviour is Behaviour.MONOTONE and force.order == pytest.approx(0.29, abs=0.01) and not force.plausible
    )
    assert specific.order == pytest.approx(2.0, rel=1e-9) and specific.extrapolated == pytest.approx(900.0, rel=1e-12)
    ref = add_errors(rows, grids)
    assert ref["force_reference"] == "extrapolated per depth of cut"
    assert ref["cutting_force"] == pytest.approx(405.0, rel=1e-12)
    finest = rows[-1]
    assert finest["force_error"] == pytest.approx(abs(finest["cutting_force"] - 405.0) / 405.0, rel=1e-12)
    # runs of different scene depths have no one depth to scale to: the finest run is the reference
    rows[0]["nominal_depth"] = 0.3
    assert add_errors(rows)["force_reference"] == "finest run"


def test_a_family_that_cuts_depths_of_its_own_is_judged_by_its_force_per_depth_even_where_f_c_looks_converged():
    """k(h) = 900 (1 + 2 h) falls at order 1 while each cloud cuts d(h) = 0.45 (1 - h^0.8): F_c = k d then
    has an order of 1.06 and a GCI of 0.006 % about 401.2 N/mm, 0.9 % off the 405 it tends to, the two errors
    cancelling. The depths differ by more than 1 %, so the reference is k's extrapolation times the scene's
    depth, 405 N/mm, not F_c's."""
    from pfemkit.studies.reference import add_errors, convergence

    h = [0.2, 0.1, 0.05, 0.025]
    rows = []
    for v in h:
        k, depth = 900.0 * (1.0 + 2.0 * v), 0.45 * (1.0 - v**0.8)
        rows.append({"variant": "adaptive", "value": v, "converged": True, "cutting_force": k * depth,
                     "thrust_force": -30.0, "chip_thickness": float("nan"), "shear_angle": 25.0, "cut_depth": depth,
                     "specific_cutting_force": k, "nominal_depth": 0.45, "sigma_xx": [1.0]})  # fmt: skip
    grids = convergence(rows)
    force, specific = grids["adaptive"]["cutting_force"], grids["adaptive"]["specific_cutting_force"]
    assert force.plausible and force.order == pytest.approx(1.061, abs=1e-3)
    assert force.gci_fine < 0.01 and force.extrapolated == pytest.approx(401.24, abs=0.01)  # confident, and off
    assert specific.order == pytest.approx(1.0, rel=1e-9) and specific.extrapolated == pytest.approx(900.0, rel=1e-12)
    ref = add_errors(rows, grids)
    assert ref["force_reference"] == "extrapolated per depth of cut"
    assert ref["cutting_force"] == pytest.approx(405.0, rel=1e-12)
    # the same forces from one depth: F_c's own extrapolation is the reference
    for r in rows:
        r["cut_depth"] = 0.45
    assert add_errors(rows, grids)["force_reference"] == "extrapolated"
