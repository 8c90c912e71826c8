"""The machining measures on constructed cases with known answers, and in a cutting run."""

import math
import os

import numpy as np
import pytest
from conftest import TIGHT_SOLVER_OVERRIDES
from scipy.spatial import Delaunay

import pfemkit
from pfemkit import machining

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = pfemkit.load_scene(os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"))
TOOL = SCENE.tool
TOP, T0 = 0.9, 0.45


def _frame():
    _, base, up = TOOL.rake_face
    return base, up, np.array([-up[1], up[0]])  # normal: out of the rake face, on the chip's side


def _strip(thickness, lift=0.0, rows=7, columns=40):
    """Nodes of a straight chip of ``thickness`` along the rake face (``lift`` off it), meshed by Delaunay."""
    base, up, normal = _frame()
    s = np.linspace(0.0, 2.6, columns)  # up the face, past the band's heights
    n = lift + np.linspace(0.0, thickness, rows)
    S, N = np.meshgrid(s, n)
    points = base + S.reshape(-1, 1) * up + N.reshape(-1, 1) * normal
    return points, Delaunay(points).simplices


@pytest.mark.parametrize("thickness, lift", [(0.63, 0.0), (0.3, 0.0), (0.5, 0.07)])
def test_chip_thickness_of_a_straight_chip(thickness, lift):
    points, triangles = _strip(thickness, lift)
    measured = machining.chip_thickness(points, triangles, TOOL, top=TOP, t0=T0)
    assert measured == pytest.approx(thickness, rel=1e-12)


def test_no_chip_no_thickness():
    base, up, normal = _frame()
    flat = np.array([[x, y] for x in np.linspace(4.0, 5.4, 15) for y in np.linspace(0.0, 0.9, 10)])
    assert math.isnan(machining.chip_thickness(flat, Delaunay(flat).simplices, TOOL, top=TOP, t0=T0))


def test_shear_angle_is_the_thin_shear_plane_geometry():
    # the shear plane of length l = t0 / sin(phi) = t_c / cos(phi - g): so r = sin(phi) / cos(phi - g)
    for phi, g in [(30.0, 10.0), (45.0, 0.0), (22.5, -5.0), (60.0, 20.0)]:
        r = math.sin(math.radians(phi)) / math.cos(math.radians(phi - g))
        assert machining.shear_angle(r, g) == pytest.approx(phi, abs=1e-10)
    assert math.isnan(machining.shear_angle(float("nan"), 10.0))


def test_contact_length_and_friction_ratio_on_the_rake_face():
    base, up, normal = _frame()
    along = np.array([0.05, 0.2, 0.37, 0.5])
    points = base + along[:, None] * up + 1e-6 * normal  # just off the face, on the chip's side
    fn = np.array([30.0, 20.0, 10.0, 0.0])  # the last one does not press
    ratio = 0.3
    forces = fn[:, None] * normal + ratio * fn[:, None] * up
    assert machining.contact_length(points, forces, TOOL) == pytest.approx(0.37, rel=1e-12)
    assert machining.rake_friction_ratio(points, forces, TOOL) == pytest.approx(ratio, rel=1e-12)
    assert machining.rake_friction_ratio(points, fn[:, None] * normal, TOOL) == pytest.approx(0.0, abs=1e-15)
    assert machining.contact_length(points, np.zeros((4, 2)), TOOL) == 0.0


@pytest.mark.parametrize("surface", [0.4, 0.45, 0.4321])
def test_cut_depth_is_the_machined_surface_behind_the_edge(surface):
    tip = TOOL.lowest_point
    # the workpiece past the edge, its top at `surface`; and a chip on the rake face, which must not count
    x = tip[0] + np.linspace(-0.3, 1.5, 37)
    y = np.linspace(0.0, surface, 9)
    X, Y = np.meshgrid(x, y)
    block = np.column_stack([X.ravel(), Y.ravel()])
    chip, chip_triangles = _strip(0.5)
    points = np.vstack([block, chip])
    triangles = np.vstack([Delaunay(block).simplices, chip_triangles + len(block)])
    assert machining.cut_depth(points, triangles, TOOL, top=TOP, t0=T0) == pytest.approx(TOP - surface, abs=1e-12)
    # before the cut has passed the edge there is no machined surface to read
    ahead = block[block[:, 0] < tip[0]]
    assert math.isnan(machining.cut_depth(ahead, Delaunay(ahead).simplices, TOOL, top=TOP, t0=T0))


def _machined(surface_height, x):
    """Particles of a workpiece past the edge whose top row lies at ``surface_height(x)``, meshed by Delaunay."""
    rows = np.linspace(0.0, 1.0, 9)
    points = np.array([[xi, f * surface_height(xi)] for xi in x for f in rows])
    # a structured triangulation: Delaunay's would fill the convex hull over a bump
    n = len(rows)
    corner = np.array([i * n + j for i in range(len(x) - 1) for j in range(n - 1)])
    lower = np.column_stack([corner, corner + n, corner + n + 1])
    upper = np.column_stack([corner, corner + n + 1, corner + 1])
    return points, np.vstack([lower, upper])


def test_cut_depth_is_the_mean_surface_not_its_highest_particle():
    tip = TOOL.lowest_point
    lo, hi = tip[0] + 0.5 * T0, tip[0] + 2.0 * T0
    # a tilted surface: the mean over the window is its height at the window's middle
    x = tip[0] + np.linspace(-0.3, 1.5, 37)
    tilt = lambda xi: 0.43 + 0.02 * (xi - tip[0])  # noqa: E731
    points, triangles = _machined(tilt, x)
    assert machining.cut_depth(points, triangles, TOOL, top=TOP, t0=T0) == pytest.approx(
        TOP - tilt(0.5 * (lo + hi)), abs=1e-12
    )
    # a flat surface with one particle standing proud by d: a triangle of area d * s over the window's width
    s, d, flat = 0.05, 0.03, 0.44
    x = tip[0] + np.arange(-6, 31) * s  # a node at lo + 0.1 + k s
    bump = x[np.argmin(np.abs(x - (lo + 0.3)))]
    height = lambda xi: flat + (d if xi == bump else 0.0)  # noqa: E731
    points, triangles = _machined(height, x)
    measured = machining.cut_depth(points, triangles, TOOL, top=TOP, t0=T0)
    assert measured == pytest.approx(TOP - flat - d * s / (hi - lo), abs=1e-12)
    # (the highest particle, which the depth was once read from, would have given TOP - flat - d)


def test_steadiness_of_known_histories():
    x = np.linspace(0.0, 4.0, 401)
    flat = machining.steadiness(x, np.full_like(x, 300.0), window=0.5)
    assert flat.steady and flat.change == 0.0 and flat.mean == 300.0
    # a ramp v = x: the last two half-millimetre windows have means 3.75 and 3.25 (+- the grid)
    ramp = machining.steadiness(x, x, window=0.5)
    assert not ramp.steady
    last, before = x[x > 3.5].mean(), x[(x > 3.0) & (x <= 3.5)].mean()
    assert ramp.change == pytest.approx((last - before) / before, rel=1e-12)
    assert ramp.change == pytest.approx(0.5 / 3.25, rel=0.01)
    # a saturating rise is steady once its change over a window is below 1 %
    rise = 300.0 * (1.0 - np.exp(-x / 0.4))
    assert machining.steadiness(x, rise, window=0.5).steady
    assert not machining.steadiness(x[:101], rise[:101], window=0.5).steady
    assert not machining.steadiness(x[:60], rise[:60], window=0.5).steady  # shorter than two windows


def test_plastic_work_of_linear_hardening_is_the_integral_of_the_flow_stress():
    from pfemkit.energy import plastic_work, support_work
    from pfemkit.materials import j2, neo_hookean

    steel = j2(E=210000.0, nu=0.3, yield_stress=450.0, hardening_modulus=129.0)
    # int_0.1^0.3 (450 + 129 a) da = 450 * 0.2 + 129 * (0.3^2 - 0.1^2) / 2, on volumes 2 and 0.5
    exact = 450.0 * 0.2 + 129.0 * (0.09 - 0.01) / 2.0
    assert plastic_work(steel, [0.1, 0.1], [0.3, 0.3], [2.0, 0.5]) == pytest.approx(2.5 * exact, rel=1e-14)
    assert plastic_work(steel, [0.2], [0.2], [1.0]) == 0.0  # elastic: no plastic work
    assert plastic_work(neo_hookean(E=1000.0, nu=0.3), [0.0], [0.5], [1.0]) == 0.0
    assert support_work([300.0, -50.0], [0.01, 0.0]) == pytest.approx(3.0)


def test_steady_cut_windows_follow_first_contact():
    t = np.linspace(0.01, 2.0, 200)
    force = np.where(t < 0.4, 0.0, 300.0)  # contact from t = 0.4: the cut after it is 1.6, a quarter 0.4
    state = machining.steady_cut(t, force, 2.0)  # at 2 mm/s: windows of 0.8 mm
    assert state.steady and state.mean == 300.0 and state.change == 0.0
    assert state.window == pytest.approx((3.2, 4.0))
    rising = np.where(t < 0.4, 0.0, 300.0 + 50.0 * t)
    assert not machining.steady_cut(t, rising, 2.0).steady
    assert machining.cutting_speed({"boundary": [{"velocity": [3.0, 4.0]}]}) == 5.0
    assert machining.cutting_speed({"boundary": [{"velocity": [1.0, 0.0], "amplitude": [[0, 0], [1, 1]]}]}) is None
    assert (
        machining.cutting_speed({"time": {"amplitude": [[0, 1], [1, 1]]}, "boundary": [{"velocity": [1, 0]}]}) is None
    )


def test_a_frictionless_cut_has_no_tangential_force_on_the_rake_and_a_chip(tmp_path):
    scene = pfemkit.load_scene(os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"), ["output.vtk=false"])
    result = pfemkit.simulate(pfemkit.derive(scene, {"time.steps": 80, "time.t_end": 0.8}))
    h = result.history
    friction = h["rake_friction_ratio"][np.isfinite(h["rake_friction_ratio"])]
    assert len(friction) > 70 and friction.max() < 1e-12
    assert 0.2 < np.nanmax(h["contact_length"]) < 1.0  # the chip rides up the rake face
    # the chip has reached the measuring band (1-2 depths of cut above the surface) by the end
    t_c, ratio, phi = h["chip_thickness"][-1], h["chip_thickness_ratio"][-1], h["shear_angle"][-1]
    assert 0.45 * 0.5 < t_c < 0.45 * 3 and ratio == pytest.approx(0.45 / t_c, rel=1e-12)
    assert phi == pytest.approx(machining.shear_angle(ratio, 10.0), rel=1e-12) and 20.0 < phi < 70.0


@pytest.mark.slow
def test_a_long_perfectly_plastic_cut_is_steady_and_near_merchant(tmp_path):
    """4 mm of cut of the README scene with perfect plasticity (no hardening).

    Measured on this code: F_c steady within 0.3 % over the last two half-millimetre windows,
    chip ratio 0.51, shear angle 29.2 degrees, F_c = 278.8 N/mm. The thin-shear-plane force
    k t0 cos(g) / (sin(phi) cos(phi - g)) at that angle (k = sigma_Y / sqrt(3)) is 249.9: the
    run is 11.6 % above it. That is a model with uniform shear stress k on one plane, not a
    converged answer: at half the spacing (0.05 mm) the same cut gives F_c 227.1 N/mm at
    26.9 degrees, 14.5 % below its estimate (docs/machining.md). The test holds the run to the
    model's band of +-20 %, which both resolutions meet.
    """
    scene = pfemkit.load_scene(
        os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"),
        # Newton to TIGHT_SOLVER: the base's work equals F_c dx to its tolerance (asserted below)
        ["time.steps=400", "time.t_end=4.0", "material.hardening_modulus=0", "output.vtk=false"]
        + TIGHT_SOLVER_OVERRIDES,
    )
    h = pfemkit.simulate(scene).history
    assert len(h) == 400
    travel, fc = h["time"] * 1.0, h["tool_force_x"]  # the base moves at 1 mm/s
    steady = machining.steadiness(travel, fc, window=0.5)
    assert steady.steady and abs(steady.change) < 0.01
    last = h["time"] > 3.0
    phi = float(np.nanmean(h["shear_angle"][last]))
    ratio = h["chip_thickness_ratio"]
    assert 0.4 < np.nanmean(ratio[last]) < 0.7
    # the machined surface is the particle row below the edge's lowest point (y = 0.4 on this grid of 0.1),
    # pressed down by a few micrometres: the cut takes 0.5 mm, not the scene's 0.45 (docs/convergence.md)
    assert np.all(np.abs(h["cut_depth"][last] - 0.5) < 0.005)
    assert abs(machining.steadiness(travel, ratio, window=0.5).change) < 0.03
    g = math.radians(10.0)
    k = 450.0 / math.sqrt(3.0)
    merchant = k * 0.45 * math.cos(g) / (math.sin(math.radians(phi)) * math.cos(math.radians(phi) - g))
    assert 0.8 < fc[last].mean() / merchant < 1.2
    # the energy of the steady cut: the base's work is F_c v dt, and the material turns 95.2 %
    # of it into plastic work (measured; the stored elastic energy no longer grows, the rest is
    # what the remeshing and the elements removed at the edge take): never more than it receives
    # (a step cut into substeps sums F dx over them, so the identity with the end force holds for whole steps)
    whole = h["substeps"] == 1
    assert whole.mean() > 0.95
    np.testing.assert_allclose(h["support_work"][whole], fc[whole] * 0.01, rtol=1e-9, atol=1e-12)
    share = h["plastic_work"][last].sum() / h["support_work"][last].sum()
    assert 0.9 < share <= 1.0


def test_coulomb_friction_on_the_rake_face_of_a_cut(tmp_path):
    """mu = 0.3: the chip slides, |f_t| <= mu |f_n| at every particle, and F_t / F_c follows Merchant's tan(beta - g).

    Measured on this code (50 steps): every rake-face particle at 0.29 to 0.30 mu, F_t / F_c
    2.5 % below tan(atan(mu) - g) on average: the particles on the rounded edge, whose
    normals turn toward the flank, carry less thrust than the rake face's resultant.
    """
    import meshio

    from pfemkit.io.vtk import read_pvd

    mu = 0.3
    scene = pfemkit.load_scene(
        os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"),
        ["time.steps=50", "time.t_end=0.5", f"strategies.contact.friction={mu}", "output.every=10"],
    )
    result = pfemkit.simulate(scene, out=tmp_path)
    h = result.history
    ratio = h["rake_friction_ratio"]
    assert np.nanmax(ratio) <= mu * (1.0 + 1e-9)
    late = h["time"] > 0.3
    assert np.nanmin(ratio[late]) > 0.9 * mu  # sliding, not sticking
    k, _, up = TOOL.rake_face
    normal = np.array([-up[1], up[0]])
    checked = 0
    for _, path in read_pvd(tmp_path / f"{scene.name}_particles.pvd")[1:]:
        frame = meshio.read(path)
        x, f = frame.points[:, :2], frame.point_data["contact_force"][:, :2]
        pressing = np.flatnonzero(np.any(f != 0.0, axis=1))
        on_rake = pressing[TOOL.closest(x[pressing]).segment == k]
        assert np.all(np.abs(f[on_rake] @ up) <= mu * np.abs(f[on_rake] @ normal) * (1.0 + 1e-9))
        checked += len(on_rake)
    assert checked >= 10
    merchant = math.tan(math.atan(mu) - math.radians(10.0))
    measured = float(np.mean(h["tool_force_y"][late] / h["tool_force_x"][late]))
    assert 0.93 < measured / merchant < 1.0


def test_the_steady_example_is_the_main_job_long_and_fine():
    """examples/cutting_pfem_steady.toml is what docs/machining.md measured: the main job at spacing 0.05 over 4 mm."""
    steady = pfemkit.load_scene(os.path.join(ROOT, "examples", "cutting_pfem_steady.toml"))
    main = pfemkit.load_scene(
        os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"),
        ["domain.spacing=0.05", "time.steps=400", "time.t_end=4.0"],
    )
    drop = ("name", "output")
    assert {k: v for k, v in steady.source.items() if k not in drop} == {
        k: v for k, v in main.source.items() if k not in drop
    }
    assert len(steady.domain.points) == 2109


def test_the_long_example_is_the_main_job_on_a_longer_workpiece():
    """examples/cutting_pfem_long.toml is what docs/machining.md measured: the main job over 10 mm of a 12 mm workpiece."""
    long = pfemkit.load_scene(os.path.join(ROOT, "examples", "cutting_pfem_long.toml"))
    main = pfemkit.load_scene(
        os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml"),
        ["domain.rectangle.size=[12.0,0.9]", "tool.edge_x=12.05", "time.steps=1000", "time.t_end=10.0"],
    )
    drop = ("name", "output")
    assert {k: v for k, v in long.source.items() if k not in drop} == {
        k: v for k, v in main.source.items() if k not in drop
    }
    # the edge stands as far beyond the workpiece's end as in the main job; the base moves 1 mm a time unit
    gap = lambda scene: scene.tool.lowest_point[0] - float(scene.domain.points[:, 0].max())  # noqa: E731
    assert gap(long) == pytest.approx(
        gap(pfemkit.load_scene(os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml")))
    )
    assert long.time.t_end == pytest.approx(10.0)
