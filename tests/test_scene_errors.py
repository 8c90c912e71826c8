"""Bad scenes stop at the loader: exit code 2, one line naming the key, no traceback."""

import copy
import os
import subprocess
import sys

import pytest

import pfemkit
from pfemkit.cli import main

GOOD = {
    "name": "ok",
    "material": {"model": "neo-hookean", "E": 1000.0, "nu": 0.3},
    "domain": {"rectangle": {"size": [2.0, 1.0]}, "spacing": 0.25},
    "boundary": [
        {"name": "clamp", "select": {"x": 0.0}, "displacement": [0.0, 0.0]},
        {"name": "pull", "select": {"x": 2.0}, "traction": [1.0, 0.0]},
    ],
    "time": {"steps": 2},
}


def write(tmp_path, scene):
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(scene))
    return str(path)


def to_toml(d, prefix=""):
    """A tiny TOML writer for the test scenes (tables, arrays of tables, scalars, arrays)."""
    import json

    def value(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float) and v != v:
            return "nan"
        if isinstance(v, float) and v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return json.dumps(v)

    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{k} = {value(v)}")
    for k, v, many in tables:
        for item in v if many else [v]:
            lines.append(f"[[{k}]]" if many else f"[{k}]")
            lines += [f"{kk} = {value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def mutate(change):
    scene = copy.deepcopy(GOOD)
    change(scene)
    return scene


CASES = {
    "unknown key": (lambda s: s["material"].update(colour="blue"), "material.colour"),
    "unknown top-level key": (lambda s: s.update(workpiece={}), "workpiece"),
    "tool without depth of cut": (lambda s: s.update(tool={"rake_angle": 5.0}), "tool.depth_of_cut"),
    "unknown strategy": (lambda s: s.update(strategies={"boundary": "alpha-9"}), "strategies.boundary"),
    "bad strategy option": (
        lambda s: s.update(strategies={"boundary": {"kind": "alpha-2", "alpha": -1.0}}),
        "strategies.boundary.alpha",
    ),
    "unknown strategy option": (
        lambda s: s.update(strategies={"boundary": {"kind": "alpha-2", "radius": 1.0}}),
        "strategies.boundary.radius",
    ),
    "contact without a tool": (lambda s: s.update(strategies={"contact": "node-to-surface"}), "strategies.contact"),
    "nu >= 0.5": (lambda s: s["material"].update(nu=0.5), "material.nu"),
    "negative modulus": (lambda s: s["material"].update(E=-5.0), "material.E"),
    "missing material": (lambda s: s.pop("material"), "material"),
    "unknown model": (lambda s: s["material"].update(model="rubber"), "material.model"),
    "degenerate polygon": (
        lambda s: s["domain"].update(polygon=[[0, 0], [1, 1], [2, 2]]) or s["domain"].pop("rectangle"),
        "domain.polygon",
    ),
    "self-intersecting polygon": (
        lambda s: s["domain"].update(polygon=[[0, 0], [1, 1], [1, 0], [0, 1]]) or s["domain"].pop("rectangle"),
        "domain.polygon",
    ),
    "selector matches nothing": (lambda s: s["boundary"][0]["select"].update(x=7.0), "boundary[0].select"),
    "wrong type": (lambda s: s["time"].update(steps="ten"), "time.steps"),
    "non-finite number": (lambda s: s["material"].update(E=float("inf")), "material.E"),
    "bad component": (lambda s: s["boundary"][0].update(displacement=[0.0, "fixed"]), "boundary[0].displacement[1]"),
    "two load kinds": (lambda s: s["boundary"][1].update(pressure=1.0), "boundary[1]"),
    "unknown formulation": (lambda s: s.update(formulation={"kind": "magic"}), "formulation.kind"),
    "j2 without yield stress": (lambda s: s["material"].update(model="j2"), "material.yield_stress"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scene_exit_code_and_message(case, tmp_path, capsys):
    change, key = CASES[case]
    path = write(tmp_path, mutate(change))
    code = main(["validate", path])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert f"'{key}'" in lines[0], lines[0]
    assert "Traceback" not in err


def test_good_scene_validates(tmp_path, capsys):
    assert main(["validate", write(tmp_path, GOOD)]) == 0
    assert "is valid" in capsys.readouterr().out


def test_run_refuses_bad_override_without_traceback(tmp_path):
    path = write(tmp_path, GOOD)
    proc = subprocess.run(
        [sys.executable, "-m", "pfemkit", "run", path, "--out", str(tmp_path / "o"), "--set", "material.nu=0.7"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "'material.nu'" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_api_raises_scene_error_with_key():
    with pytest.raises(pfemkit.SceneError) as info:
        pfemkit.load_scene(mutate(lambda s: s["material"].update(nu=0.6)))
    assert info.value.key == "material.nu"


def test_existing_output_is_not_overwritten(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "history.csv").write_text("precious\n")
    assert main(["run", write(tmp_path, GOOD), "--out", str(out), "--quiet"]) == 2
    assert (out / "history.csv").read_text() == "precious\n"
    assert os.path.exists(out / "history.csv")


@pytest.mark.parametrize(
    "override, key, suggested, listed",
    [
        ("material.yeild_stress=450.0", "material.yeild_stress", "yield_stress", "hardening_modulus"),
        ("time.step=10", "time.step", "steps", "amplitude"),
        ("solver.max_iter=3", "solver.max_iter", "max_iterations", "line_search"),
    ],
)
def test_an_unknown_key_names_the_closest_valid_one_and_all_of_them(tmp_path, capsys, override, key, suggested, listed):
    scene = copy.deepcopy(GOOD)
    scene["material"] = {"model": "j2", "E": 210e3, "nu": 0.3, "yield_stress": 450.0}
    code = main(["validate", write(tmp_path, scene), "--set", override])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert f"'{key}'" in err and f"did you mean '{suggested}'?" in err
    assert listed in err  # every valid key of the table, not only those the scene used
