"""``extends``: a scene file laid over another one."""

import os

import meshio
import numpy as np
import pytest

import pfemkit
from pfemkit.cli import main
from pfemkit.errors import SceneError
from pfemkit.scene.extends import merge

BASE = """
name = "base"
[material]
model = "neo-hookean"
E = 1000.0
nu = 0.3
[domain]
rectangle = { size = [2.0, 1.0] }
spacing = 0.25
[strategies]
boundary = { kind = "alpha-2", alpha = 1.3, fill_cavities = 2.0 }
[[boundary]]
name = "clamp"
select = { x = 0.0 }
displacement = [0.0, 0.0]
[[boundary]]
name = "pull"
select = { x = 2.0 }
traction = [1.0, 0.0]
[time]
steps = 2
"""


def test_merge_rules():
    base = {"a": {"x": 1, "y": 2}, "s": {"kind": "k1", "opt": 1}, "list": [1, 2], "n": 1}
    changes = {"a": {"y": 3}, "s": {"kind": "k2"}, "list": [3], "m": 4}
    assert merge(base, changes) == {"a": {"x": 1, "y": 3}, "s": {"kind": "k2"}, "list": [3], "n": 1, "m": 4}
    assert base["a"] == {"x": 1, "y": 2}  # not modified


def test_a_chain_of_files_is_the_scene_it_spells_out(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    sub = tmp_path / "variants"
    sub.mkdir()
    (sub / "middle.toml").write_text('extends = "../base.toml"\nname = "middle"\n[time]\nsteps = 3\n')
    (sub / "leaf.toml").write_text(
        'extends = "middle.toml"\nname = "leaf"\n[material]\nE = 2000.0\n'
        '[strategies]\nboundary = { kind = "alpha-1", alpha = 1.2 }\n'
        '[[boundary]]\nname = "clamp"\nselect = { x = 0.0 }\ndisplacement = [0.0, 0.0]\n'
    )
    leaf = pfemkit.load_scene(str(sub / "leaf.toml"))
    spelled = pfemkit.load_scene(str(tmp_path / "base.toml")).source
    spelled.update(name="leaf", time={"steps": 3}, boundary=spelled["boundary"][:1])
    spelled["material"] = {**spelled["material"], "E": 2000.0}
    spelled["strategies"] = {"boundary": {"kind": "alpha-1", "alpha": 1.2}}  # no fill_cavities leaks in
    assert leaf.source == spelled
    assert "extends" not in leaf.source
    assert leaf.time.steps == 3 and [b.name for b in leaf.boundaries] == ["clamp"]


def test_a_relative_mesh_of_the_base_is_still_found(tmp_path):
    x, y = np.meshgrid(np.linspace(0, 2, 5), np.linspace(0, 1, 3))
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    quads = [[j * 5 + i, j * 5 + i + 1, (j + 1) * 5 + i + 1] for j in range(2) for i in range(4)]
    quads += [[j * 5 + i, (j + 1) * 5 + i + 1, (j + 1) * 5 + i] for j in range(2) for i in range(4)]
    meshio.write(str(tmp_path / "block.vtu"), meshio.Mesh(pts, [("triangle", np.array(quads))]))
    (tmp_path / "base.toml").write_text(
        BASE.replace("rectangle = { size = [2.0, 1.0] }\nspacing = 0.25", 'mesh = "block.vtu"')
    )
    sub = tmp_path / "deeper"
    sub.mkdir()
    (sub / "child.toml").write_text('extends = "../base.toml"\nname = "child"\n')
    scene = pfemkit.load_scene(str(sub / "child.toml"))
    assert len(scene.domain.points) == 15
    assert os.path.normpath(os.path.join(sub, scene.source["domain"]["mesh"])) == os.path.normpath(
        tmp_path / "block.vtu"
    )


@pytest.mark.parametrize(
    "files, message",
    [
        (
            {"a.toml": 'extends = "b.toml"\nname = "a"\n', "b.toml": 'extends = "a.toml"\nname = "b"\n'},
            "cycle: a.toml -> b.toml -> a.toml",
        ),
        ({"a.toml": 'extends = "a.toml"\nname = "a"\n'}, "cycle: a.toml -> a.toml"),
        ({"a.toml": 'extends = "missing.toml"\nname = "a"\n'}, "scene file not found"),
        ({"a.toml": 'extends = 3\nname = "a"\n'}, "must be the path of a scene file, got 3"),
    ],
)
def test_bad_extends_is_one_line_naming_the_key(tmp_path, capsys, files, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(SceneError, match=message):
        pfemkit.load_scene(str(tmp_path / "a.toml"))
    assert main(["validate", str(tmp_path / "a.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pfemkit: error: scene key 'extends':") and "\n" not in err


def test_a_scene_dict_cannot_extend():
    with pytest.raises(SceneError, match="scene key 'extends': works in scene files only"):
        pfemkit.load_scene({"extends": "base.toml", "name": "x"})
