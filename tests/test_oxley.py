"""Oxley's machining theory (pfemkit.studies.oxley, oxley_scene): a closed form, an independent implementation, scenes.

* Perfectly plastic, rate and temperature independent material: ``n_eq = 0``
  and the interface condition ``F / h = k`` reads ``sin 2 lambda = sin 2 theta``,
  so ``2 theta = pi/2 + phi - g`` with ``tan theta = 1 + pi/2 - 2 phi``: a
  scalar equation in ``phi`` solved here on its own, and the forces follow.
* Johnson-Cook AISI 1045 cut at 200 m/min, 0.15 mm, rake -7 deg, with
  Oxley's temperature-dependent conductivity and specific heat (the example
  of the reference): the reference is the public implementation of Pantale, Dawoua
  Kaoutoing & Houe Ngouna (Appl. Mech. 3, 2022, 889-904; a dual
  Levenberg-Marquardt search with LMFIT, not the bracketing used here), run on
  this machine with the same inputs.
"""

import dataclasses
import json
import math
import os

import pytest
from scipy.optimize import brentq

from pfemkit.cli import main
from pfemkit.errors import SceneError
from pfemkit.materials.johnson_cook import JohnsonCook
from pfemkit.scene import load_scene
from pfemkit.studies import oxley, oxley_scene
from pfemkit.thermal.conduction import ThermalMaterial

EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "examples")
STEEL_HEAT = ThermalMaterial(density=7.85e-9, specific_heat=4.6e8, conductivity=50.0)


def test_perfectly_plastic_shear_angle_and_forces_follow_the_closed_form():
    k, t1, g = 300.0, 0.2, math.radians(6.0)
    work = oxley.Workpiece(
        flow_stress=lambda e, r, T: k * math.sqrt(3.0),
        hardening_index=lambda e: 0.0,
        density=STEEL_HEAT.density,
        specific_heat=STEEL_HEAT.specific_heat,
        conductivity=STEEL_HEAT.conductivity,
    )
    answer = oxley.solve(oxley.Cut(speed=1000.0, depth=t1, rake_angle=6.0), work)

    phi = brentq(lambda p: math.atan(1.0 + math.pi / 2.0 - 2.0 * p) - (math.pi / 2.0 + p - g) / 2.0, 0.1, 0.78)
    theta = (math.pi / 2.0 + phi - g) / 2.0
    resultant = k * t1 / math.sin(phi) / math.cos(theta)
    assert answer.shear_angle == pytest.approx(math.degrees(phi), rel=1e-9)
    assert answer.cutting_force == pytest.approx(resultant * math.cos(theta - phi), rel=1e-9)
    assert answer.thrust_force == pytest.approx(resultant * math.sin(theta - phi), rel=1e-9)
    assert answer.chip_thickness == pytest.approx(t1 * math.cos(phi - g) / math.sin(phi), rel=1e-9)
    assert answer.friction_ratio == pytest.approx(1.0 / math.tan(theta), rel=1e-9)
    assert abs(answer.imbalance[0]) < 1e-10


# Pantale et al.'s implementation at these inputs (forces per unit width, N/mm; K; degrees)
PANTALE = {
    "cutting_force": 356.7689769646443,
    "thrust_force": 217.04960926265627,
    "chip_thickness": 0.41308521721881297,
    "contact_length": 0.4635122047581176,
    "shear_angle": 19.041648913272493,
    "strain_rate_constant": 5.753322149325039,
    "delta": 0.035672220510203766,
    "shear_zone_temperature": 631.8038629314274,
    "interface_temperature": 1231.6721893249664,
}


def test_johnson_cook_1045_matches_an_independent_implementation():
    room = 298.15
    jc = JohnsonCook(
        bulk_modulus=175e3, shear_modulus=80.77e3, A=553.1, B=600.8, n=0.234, C=0.0134, m=1.0,
        room_temperature=room, melting_temperature=1733.15,
    )  # fmt: skip
    work = dataclasses.replace(
        oxley_scene.workpiece(jc, ThermalMaterial(density=7.862e-9, specific_heat=4.6e8, conductivity=50.0)),
        specific_heat=lambda T: (420.0 + 0.504 * (T - 273.15)) * 1e6,  # J/(kg K) in mm^2/(s^2 K)
        conductivity=lambda T: 52.61 - 0.0281 * (T - 273.15),  # W/(m K) = N/(s K)
    )
    cut = oxley.Cut(speed=200.0 / 60.0 * 1e3, depth=0.15, rake_angle=-7.0, workpiece_temperature=room)
    answer = oxley.solve(cut, work)
    for key, value in PANTALE.items():
        # delta sits at a flat minimum of F_c: it and the interface temperature it sets agree less closely
        rel = 1e-6 if key in ("delta", "interface_temperature") else 1e-9
        assert getattr(answer, key) == pytest.approx(value, rel=rel), key
    assert max(abs(g) for g in answer.imbalance) < 1e-10


def test_scene_adapter_reads_the_cut_and_the_command_prints_and_writes_it(tmp_path, capsys):
    scene = load_scene(os.path.join(EXAMPLES, "cutting_jc_steel_thermal.toml"))
    cut, work, thermal = oxley_scene.for_scene(scene)
    assert (cut.speed, cut.depth, cut.rake_angle, thermal) == (pytest.approx(3333.333333), 0.45, 10.0, True)
    out = tmp_path / "oxley.json"
    assert main(["oxley", os.path.join(EXAMPLES, "cutting_jc_steel_thermal.toml"), "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    written = json.loads(out.read_text())
    assert written["cutting_force"] == pytest.approx(oxley.solve(cut, work).cutting_force, rel=1e-12)
    assert f"{written['cutting_force']:.1f} N/mm" in printed


@pytest.mark.parametrize(
    "name, overrides, key",
    [
        ("cutting_jc_steel_thermal.toml", ["tool.rake_angle=45"], "tool.rake_angle"),
        ("cook_membrane.toml", [], "tool"),
    ],
)
def test_scene_adapter_names_what_the_theory_lacks(name, overrides, key):
    scene = load_scene(os.path.join(EXAMPLES, name), overrides)
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        oxley_scene.for_scene(scene)


def test_a_material_whose_chip_cannot_shear_at_the_interface_is_a_one_line_error(capsys):
    # the paper's steel hardens linearly without bound: at the interface strain its flow stress beats F / h
    assert main(["oxley", os.path.join(EXAMPLES, "cutting_pfem_alpha1.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no shear angle" in err


def test_the_temperature_factors_are_checked(capsys):
    assert main(["oxley", os.path.join(EXAMPLES, "cutting_jc_steel_thermal.toml"), "--psi", "1.5"]) == 2
    assert "--psi must be in (0, 1], got 1.5" in capsys.readouterr().err
    work = oxley_scene.workpiece(JohnsonCook(bulk_modulus=1e5, shear_modulus=5e4, A=500.0, B=0.0, n=1.0), STEEL_HEAT)
    with pytest.raises(ValueError, match="eta must be in"):
        oxley.solve(oxley.Cut(speed=1e3, depth=0.1, rake_angle=0.0), work, eta=0.0)
