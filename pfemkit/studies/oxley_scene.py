"""Oxley's theory for a pfemkit scene: the cut and the workpiece its material and ``[thermal]`` table describe.

:func:`workpiece` turns a pfemkit plastic material into the flow stress and
hardening index :mod:`pfemkit.studies.oxley` reads; :func:`for_scene` takes
the cutting speed, depth and rake angle of a cutting scene.
"""

from __future__ import annotations

import numpy as np

from .oxley import Cut, Workpiece


def workpiece(material, heat) -> Workpiece:
    """The :class:`~pfemkit.studies.oxley.Workpiece` of a pfemkit plastic material and a ``ThermalMaterial`` (density, c, K).

    A Johnson-Cook or softened J2 material gives its rate and temperature
    dependent flow stress; the paper's J2 material its strain hardening alone
    (the theory's temperatures then do not act on the forces).
    """
    from ..materials.johnson_cook import JohnsonCook

    if not hasattr(material, "hardening_index"):
        raise ValueError(f"material {getattr(material, 'name', material)!r} has no flow stress: it is not plastic")
    if isinstance(material, JohnsonCook):

        def flow_stress(strain, rate, temperature):
            return float(material.flow_stress(np.float64(strain), np.float64(rate), np.float64(temperature)))

    else:

        def flow_stress(strain, rate, temperature):
            return float(material.flow_stress(np.float64(strain)))

    return Workpiece(
        flow_stress=flow_stress,
        hardening_index=lambda strain: float(material.hardening_index(np.float64(strain))),
        density=heat.density,
        specific_heat=heat.specific_heat,
        conductivity=heat.conductivity,
    )


NOMINAL_STEEL_HEAT = dict(density=7.85e-9, specific_heat=4.6e8, conductivity=50.0)
"""Heat properties used when a scene of a temperature-independent material has no ``[thermal]`` table."""


def for_scene(scene) -> tuple[Cut, Workpiece, bool]:
    """``(cut, workpiece, thermal)`` of a cutting scene; ``thermal`` is whether its flow stress knows temperature.

    The speed is that of the scene's driven boundary along the cut, the depth
    and rake angle the tool's, ``T_w`` the ``[thermal]`` initial temperature.
    Raises :class:`~pfemkit.errors.SceneError` naming what the theory lacks.
    """
    from ..errors import SceneError
    from ..materials.johnson_cook import JohnsonCook
    from ..plugins import build
    from ..thermal.conduction import ThermalMaterial

    if scene.tool is None:
        raise SceneError("tool", "the scene has no [tool]: Oxley's theory is of an orthogonal cut")
    material = build(scene.material)
    if not hasattr(material, "hardening_index"):
        raise SceneError("material.model", f"{scene.material.name!r} is not plastic: the theory needs a flow stress")
    thermal = isinstance(material, JohnsonCook)
    if thermal and scene.thermal is None:
        raise SceneError("thermal", f"the {scene.material.name} flow stress depends on temperature: give [thermal]")
    speeds = [
        abs(c.value)
        for b in scene.boundaries
        if b.kind == "velocity"
        for c in b.components[:1]
        if c.kind == "value" and c.value != 0.0
    ]
    if not speeds:
        raise SceneError("boundary", "no boundary is driven along the cut (velocity = [v, ...] with v != 0)")
    heat = scene.thermal.material if scene.thermal is not None else ThermalMaterial(**NOMINAL_STEEL_HEAT)
    tw = scene.thermal.initial_temperature if scene.thermal is not None else 293.15
    try:
        cut = Cut(
            speed=max(speeds), depth=scene.tool.depth_of_cut, rake_angle=scene.tool.rake_angle, workpiece_temperature=tw
        )
    except ValueError as exc:
        raise SceneError("tool.rake_angle" if "rake" in str(exc) else "thermal.initial_temperature", str(exc)) from None
    return cut, workpiece(material, heat), thermal


def report(name, cut, answer, thermal) -> str:
    """The lines ``pfemkit oxley`` prints: the cut, then the theory's answer, one quantity a line."""
    warm = "" if thermal else "  (the material does not soften: temperatures do not act on the forces)"
    rows = [
        ("cutting force F_c", f"{answer.cutting_force:.1f} N/mm"),
        ("thrust force F_t", f"{answer.thrust_force:.1f} N/mm"),
        ("chip thickness", f"{answer.chip_thickness:.4g} mm (ratio {answer.chip_thickness_ratio:.3f})"),
        ("shear angle", f"{answer.shear_angle:.2f} deg"),
        ("contact length", f"{answer.contact_length:.4g} mm"),
        ("friction ratio F/N", f"{answer.friction_ratio:.3f}"),
        ("chip strain", f"{answer.chip_strain:.3f} (primary zone)"),
        ("shear-zone temperature", f"{answer.shear_zone_temperature:.0f} K{warm}"),
        ("chip temperature", f"{answer.chip_temperature:.0f} K{warm}"),
        ("interface temperature", f"{answer.interface_temperature:.0f} K{warm}"),
        ("C, delta", f"{answer.strain_rate_constant:.3f}, {answer.delta:.4f}"),
        ("imbalance", "{:.1e}, {:.1e} of k_AB".format(*answer.imbalance)),
    ]
    head = (
        f"Oxley's theory (Lalwani's extension) for scene '{name}': V = {cut.speed:g} mm/s, "
        f"t1 = {cut.depth:g} mm, rake {cut.rake_angle:g} deg, T_w = {cut.workpiece_temperature:g} K, sharp tool"
    )
    return "\n".join([head] + [f"  {label:<24}{value}" for label, value in rows])
