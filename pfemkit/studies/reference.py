"""The study's reference and its errors: grid convergence per variant, then every run against it.

Also whether a variant's runs cut the same depth (:func:`unequal_cut_depths`) and
reached a steady force (:func:`unsteady_runs`).

See :mod:`pfemkit.studies.work_precision` for what is measured and
:mod:`pfemkit.studies.convergence` for the procedure.
"""

import numpy as np

QUANTITIES = ("cutting_force", "thrust_force", "chip_thickness", "shear_angle", "specific_cutting_force")
"""What each variant's grid convergence is computed for; the last is ``cutting_force / cut_depth`` (N/mm^2)."""


def convergence(rows) -> dict:
    """``{variant: {quantity: GridConvergence}}`` over each variant's finished runs (the study's values as spacings)."""
    from .convergence import grid_convergence

    out = {}
    for variant in dict.fromkeys(r["variant"] for r in rows):
        ok = [r for r in rows if r["variant"] == variant and r.get("converged") and "cutting_force" in r]
        out[variant] = {
            q: grid_convergence(
                [r["value"] for r in ok if np.isfinite(r.get(q, np.nan))],
                [r[q] for r in ok if np.isfinite(r.get(q, np.nan))],
            )
            for q in QUANTITIES
            if sum(np.isfinite(r.get(q, np.nan)) for r in ok) >= 1
        }
    return out


def add_errors(rows, grids=None):
    """Errors of every row (see the module docstring); returns the reference (a row with ``force_reference``)."""
    ok = [r for r in rows if r.get("converged") and "cutting_force" in r]
    if not ok:
        return None
    grids = convergence(rows) if grids is None else grids
    # each variant's candidate, with its GCI: a family that cut depths of its own per resolution is judged
    # by its force per depth where that converges, the others by F_c where it converges
    candidates = []
    for v, g in grids.items():
        per_depth = _specific_reference(ok, {v: g}) if _depths_spread(ok, v) else None
        if per_depth is not None:
            candidates.append((g["specific_cutting_force"].gci_fine, v, per_depth))
        elif "cutting_force" in g and g["cutting_force"].plausible:
            extrapolated = {"variant": v, "cutting_force": g["cutting_force"].extrapolated}
            candidates.append((g["cutting_force"].gci_fine, v, {**extrapolated, "force_reference": "extrapolated"}))
    best = min(candidates, key=lambda c: (c[0], c[1]))[2] if candidates else _specific_reference(ok, grids)
    pool = [r for r in ok if r["variant"] == (best or {}).get("variant", "pfem")] or ok
    ref = dict(min(pool, key=lambda r: r["value"]), force_reference="finest run")
    if best is not None:
        ref.update(best)
    sref = np.asarray(ref["sigma_xx"], dtype=float)
    for r in rows:
        if r not in ok:
            r["force_error"] = r["sigma_error"] = float("nan")
            continue
        r["force_error"] = abs(r["cutting_force"] - ref["cutting_force"]) / abs(ref["cutting_force"])
        s = np.asarray(r["sigma_xx"], dtype=float)
        both = np.isfinite(s) & np.isfinite(sref)
        r["sigma_error"] = (
            float(np.sqrt(np.mean((s[both] - sref[both]) ** 2)) / np.sqrt(np.mean(sref[both] ** 2)))
            if both.any()
            else float("nan")
        )
    return ref


def _depths_spread(ok, variant) -> bool:
    """Whether ``variant``'s finished runs cut depths that differ by more than :data:`CUT_DEPTH_SPREAD`."""
    return _spread([r.get("cut_depth", np.nan) for r in ok if r["variant"] == variant])


def _spread(depths) -> bool:
    finite = [d for d in depths if np.isfinite(d)]
    return len(finite) >= 2 and max(finite) - min(finite) > CUT_DEPTH_SPREAD * max(finite)


def _specific_reference(ok, grids):
    """The force at the scene's depth of cut from the extrapolated ``F_c / cut depth``, or ``None``.

    Used for a variant whose runs cut depths that differ by more than
    :data:`CUT_DEPTH_SPREAD`, and when no variant's ``F_c`` has a plausible
    order. With separation at
    the edge each resolution cuts a depth of its own (:func:`unequal_cut_depths`),
    and ``F_c`` mixes two errors, the force per depth and the depth; when they
    partly cancel its observed order is meaningless. The force per depth
    (the specific cutting force) can then still converge at a plausible order,
    and its extrapolation times the scene's depth is the force the scene asks for.
    Where the depth itself converges with the spacing, ``F_c`` may show a
    plausible order that is only the two errors cancelling: the 8 mm study of
    docs/convergence.md gives ``F_c`` an order of 2.1 and a GCI of 0.8 % while
    its force per depth converges at order 1.1 with a GCI of 7.7 %.
    """
    best = []
    for v, g in grids.items():
        k = g.get("specific_cutting_force")
        depths = {r["nominal_depth"] for r in ok if r["variant"] == v and np.isfinite(r.get("nominal_depth", np.nan))}
        if k is not None and k.plausible and len(depths) == 1:
            best.append((k.gci_fine, v, k.extrapolated * depths.pop()))
    if not best:
        return None
    _, variant, force = min(best)
    return {"variant": variant, "cutting_force": force, "force_reference": "extrapolated per depth of cut"}


CUT_DEPTH_SPREAD = 0.01
"""Relative spread of the depths of cut taken within a variant above which the study warns."""


def unequal_cut_depths(rows) -> str:
    """A one-line warning when a variant's runs took depths of cut differing by more than 1 % ('' otherwise).

    With separation at the edge the machined surface is the particle row
    that passes under it, so a spacing that moves the rows against the
    edge changes the depth the run cuts (docs/convergence.md).
    """
    notes = []
    for variant in dict.fromkeys(r["variant"] for r in rows):
        depths = [r.get("cut_depth", float("nan")) for r in rows if r["variant"] == variant]
        if _spread(depths):
            listed = ", ".join(f"{d:.3f}" for d in depths)
            notes.append(f"{variant} took depths of cut {listed} mm over the family")
    if not notes:
        return ""
    return "; ".join(notes) + ": its forces compare cuts of different depth (docs/convergence.md, the depth of cut)"


def unsteady_runs(rows) -> str:
    """A one-line warning naming the finished runs whose cutting force was not steady ('' if none).

    Steady as ``summary.json`` judges it: the mean over the last quarter of
    the cut within 1 % of the quarter before (:func:`pfemkit.machining.steady_cut`).
    """
    rising = [
        f"{r['variant']} {r['value']:g} ({r.get('steady_change_percent', float('nan')):+.1f} %)"
        for r in rows
        if r.get("converged") and not r.get("steady", True)
    ]
    if not rising:
        return ""
    return "not steady (the last quarter of the cut against the one before): " + ", ".join(rising)
