"""Strategies through entry points: built-ins, a separately installed plugin, a broken one."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import pfemkit
from pfemkit.plugins import REGISTRIES, PluginError

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENE = os.path.join(ROOT, "examples", "cutting_pfem_alpha2.toml")
SHORT = ["--set", "time.steps=12", "--set", "time.t_end=0.12"]


def test_builtins_come_from_pfemkits_entry_points():
    provided = {key: {e.name: e.distribution for e in reg.entries()} for key, reg in REGISTRIES.items()}
    assert provided["boundary"]["alpha-1"] == provided["boundary"]["alpha-2"] == "pfemkit"
    assert provided["remesh"]["delaunay"] == "pfemkit"
    assert provided["refine"]["none"] == "pfemkit"
    assert provided["contact"]["node-to-surface"] == "pfemkit"


def test_runtime_registration_is_validated():
    with pytest.raises(PluginError, match="not a subclass"):
        REGISTRIES["refine"].register("bogus", object)


def _pfemkit(args, env_path=None, cwd=None):
    env = dict(os.environ)
    if env_path:
        env["PYTHONPATH"] = os.pathsep.join([env_path, env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "pfemkit", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


@pytest.fixture(scope="module")
def installed_plugin(tmp_path_factory):
    """The plugins/ package, built and installed into a private directory (nothing else sees it)."""
    work = tmp_path_factory.mktemp("plugin")
    source = work / "src"
    shutil.copytree(os.path.join(ROOT, "plugins", "pfemkit-smoothing"), source)
    target = work / "site"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--target", str(target), str(source)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return str(target)


def test_installed_plugin_is_listed_with_its_distribution(installed_plugin):
    done = _pfemkit(["plugins", "--check"], installed_plugin)
    assert done.returncode == 0, done.stderr
    line = next(ln for ln in done.stdout.splitlines() if "laplacian-smoothing" in ln)
    assert "pfemkit-smoothing" in line and line.rstrip().endswith("ok")


def test_scene_selects_the_plugin_and_the_run_uses_it(installed_plugin, tmp_path):
    plain = _pfemkit(
        ["run", SCENE, "--out", str(tmp_path / "plain"), "--quiet", "--no-figures", *SHORT], installed_plugin
    )
    assert plain.returncode == 0, plain.stderr
    smooth = _pfemkit(
        ["run", SCENE, "--out", str(tmp_path / "smooth"), "--quiet", "--no-figures", *SHORT,
         "--set", "strategies.refine=laplacian-smoothing"],
        installed_plugin,
    )  # fmt: skip
    assert smooth.returncode == 0, smooth.stderr
    summary = json.loads((tmp_path / "smooth" / "summary.json").read_text())
    assert summary["strategies"]["refine"] == "laplacian-smoothing (pfemkit-smoothing)"
    relocated = pfemkit.io.history.History.read_csv(tmp_path / "smooth" / "history.csv")["n_relocated"]
    untouched = pfemkit.io.history.History.read_csv(tmp_path / "plain" / "history.csv")["n_relocated"]
    assert untouched.max() == 0
    assert relocated.min() > 100  # the interior particles of a 560-particle cloud move every step


def test_set_swaps_the_boundary_detector(tmp_path):
    runs = {}
    for name in ("alpha-2", "alpha-1"):
        out = tmp_path / name
        done = _pfemkit(["run", SCENE, "--out", str(out), "--quiet", "--no-figures", *SHORT, "--set", f"strategies.boundary.kind={name}",
                         "--set", "strategies.boundary.alpha=0.9"])  # fmt: skip
        assert done.returncode == 0, done.stderr
        runs[name] = (
            json.loads((out / "summary.json").read_text()),
            pfemkit.io.history.History.read_csv(out / "history.csv"),
        )
    assert runs["alpha-1"][0]["strategies"]["boundary"] == "alpha-1 (pfemkit)"
    assert runs["alpha-2"][0]["strategies"]["boundary"] == "alpha-2 (pfemkit)"
    # at alpha = 0.9 both keep the grid's right triangles (r = 0.707 h), but they judge distortion
    # differently: alpha-2 drops elements near the tool within 12 steps, alpha-1 none
    alpha1, alpha2 = runs["alpha-1"][1]["n_elements"], runs["alpha-2"][1]["n_elements"]
    assert np.all(alpha1 == 990)  # the whole 560-particle grid, every step (measured)
    assert alpha2[0] == 990 and alpha2[-1] < 990  # alpha-2 opens the mesh at the edge (measured: 985 at step 12)


@pytest.fixture
def broken_plugin(tmp_path):
    """A distribution whose entry point names a module that does not exist."""
    info = tmp_path / "pfemkit_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: pfemkit-broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[pfemkit.refiners]\nbroken-refiner = no_such_module:Refiner\n")
    return str(tmp_path)


def test_broken_plugin_does_not_break_the_host(broken_plugin, tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", "import pfemkit; print(pfemkit.__version__)"],
        capture_output=True, text=True, env={**os.environ, "PYTHONPATH": broken_plugin},
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    listed = _pfemkit(["plugins", "--check"], broken_plugin)
    assert "broken-refiner" in listed.stdout and "BROKEN" in listed.stdout
    assert listed.returncode == 2
    unaffected = _pfemkit(["validate", SCENE], broken_plugin)
    assert unaffected.returncode == 0, unaffected.stderr
    named = _pfemkit(["run", SCENE, "--out", str(tmp_path / "o"), *SHORT, "--set", "strategies.refine=broken-refiner"],
                     broken_plugin)  # fmt: skip
    assert named.returncode == 2
    lines = named.stderr.strip().splitlines()
    assert len(lines) == 1, named.stderr
    assert "broken-refiner" in lines[0] and "pfemkit-broken" in lines[0] and "Traceback" not in named.stderr


@pytest.fixture
def outside_contact(tmp_path):
    """``tests/plugins/pfemkit_wall_contact.py`` as an installed distribution with one contact entry point."""
    info = tmp_path / "pfemkit_wall_contact-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: pfemkit-wall-contact\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[pfemkit.contact_models]\nwall-penalty = pfemkit_wall_contact:WallPenalty\n"
    )
    return os.pathsep.join([str(tmp_path), os.path.join(HERE, "plugins")])


def test_a_contact_model_from_another_package_runs_a_cutting_scene(outside_contact, tmp_path):
    """The loop needs no change for another contact model: it gives the built-in penalty's forces."""
    steps = ["--set", "time.steps=15", "--set", "time.t_end=0.15"]
    scene = os.path.join(ROOT, "examples", "cutting_pfem_alpha1.toml")
    builtin = _pfemkit(
        ["run", scene, "--out", str(tmp_path / "builtin"), "--quiet", "--no-figures", *steps], outside_contact
    )
    assert builtin.returncode == 0, builtin.stderr
    wall = ["--set", 'strategies.contact={ kind = "wall-penalty", penalty = 10.0 }']
    outside = _pfemkit(
        ["run", scene, "--out", str(tmp_path / "wall"), "--quiet", "--no-figures", *steps, *wall], outside_contact
    )
    assert outside.returncode == 0, outside.stderr
    summary = json.loads((tmp_path / "wall" / "summary.json").read_text())
    assert summary["strategies"]["contact"] == "wall-penalty (pfemkit-wall-contact)"
    read = pfemkit.io.history.History.read_csv
    a, b = read(tmp_path / "builtin" / "history.csv"), read(tmp_path / "wall" / "history.csv")
    assert b["tool_force_x"].max() > 100.0  # the tool cuts (N/mm)
    # two implementations of one penalty law agree step by step to the Newton tolerance
    # (measured: 1.9e-11 of the peak force over 40 steps)
    scale = a["tool_force_x"].max()
    np.testing.assert_allclose(b["tool_force_x"], a["tool_force_x"], rtol=1e-8, atol=1e-8 * scale)
    np.testing.assert_allclose(b["tool_force_y"], a["tool_force_y"], rtol=1e-8, atol=1e-8 * scale)
    np.testing.assert_array_equal(b["contact_particles"], a["contact_particles"])
    bad = _pfemkit(["validate", scene, *wall[:1], 'strategies.contact={ kind = "wall-penalty", penalty = -1 }'],
                   outside_contact)  # fmt: skip
    assert bad.returncode == 2 and "strategies.contact.penalty" in bad.stderr


def test_a_plugin_whose_constructor_fails_is_named_not_a_traceback():
    from pfemkit.plugins import PartSpec, build, register
    from pfemkit.strategies import Refiner

    class Exploding(Refiner):
        def __init__(self):
            raise RuntimeError("no licence")

        def refine(self, particles, mesh):
            return particles

    register("refine", "exploding", Exploding)
    with pytest.raises(PluginError, match="refiner 'exploding' .* failed to build: RuntimeError: no licence"):
        build(PartSpec("refine", "exploding", {}, "strategies.refine", "<runtime>"))


def test_a_part_s_tool_check_refuses_the_scene_at_the_option_it_names_and_a_broken_one_is_the_plugin_s():
    from pfemkit.errors import SceneError
    from pfemkit.plugins import PartSpec, check_tool, register
    from pfemkit.strategies import Refiner

    class Picky(Refiner):
        def __init__(self, *, width=1.0):
            self.width = width

        def check_tool(self, tool):
            if tool is None:
                raise ValueError(f"width = {self.width:g} needs a tool")
            raise KeyError("broken")

        def refine(self, particles, mesh):
            return particles

    register("refine", "picky", Picky)
    part = PartSpec("refine", "picky", {"width": 2.0}, "strategies.refine", "<runtime>")
    with pytest.raises(SceneError, match=r"^scene key 'strategies\.refine\.width': refiner 'picky': width = 2 needs"):
        check_tool(part, Picky(width=2.0), None)
    with pytest.raises(
        PluginError, match="refiner 'picky' from distribution '<runtime>' failed its tool check: KeyError"
    ):
        check_tool(part, Picky(width=2.0), object())
    check_tool(part, object(), None)  # a part without the method is not asked
