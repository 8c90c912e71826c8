"""Every ``history.csv`` column: its unit and what it measures.

:func:`unit_of` and :func:`describe` answer for the fixed columns and the
per-boundary and per-probe families (``reaction_<name>_x``,
``probe_<name>_ux``). ``summary.json`` carries the units of its run's
columns; docs/output.md prints this table (a test keeps the two equal).
Units are the scene's: mm, N, MPa, s, with forces per unit thickness (N/mm)
in plane strain.
"""

import re

from ..timing import STEP_PHASES

_PHASES = {
    "detect": "boundary detection (alpha shape)",
    "remesh": "Delaunay remeshing and removal of bad elements",
    "solve": "the nonlinear solve, failed attempts included",
    "assemble": "assembly of forces and tangents (part of solve)",
    "constitutive": "material updates and their tangents (part of solve)",
    "linear_solve": "sparse factorisations and solves (part of solve)",
    "contact": "contact forces and their tangents (part of solve)",
    "transfer": "moving the particles and carrying the state to them",
    "refine": "A-PFEM insertion, and the coarsening at the step's start with its guard",
    "output": "VTK output of the step",
}

COLUMNS = {
    "step": ("1", "step number"),
    "time": ("s", "time at the end of the step"),
    "dt": ("s", "step length"),
    "n_particles": ("1", "particles after the step (after A-PFEM insertion)"),
    "n_elements": ("1", "elements of the step's mesh"),
    "volume": ("mm^2", "area of the workpiece's mesh at the end of the step (volume per unit thickness)"),
    "area_remeshed": ("mm^2", "change of area by the step's boundary detection and remeshing"),
    "area_dropped": ("mm^2", "area of the bad elements removed at the tool"),
    "area_dropped_in_tool": (
        "mm^2",
        "the part of area_dropped inside the tool (no material: the rest is material, lost unless area_moved gives it back)",
    ),
    "area_detached": ("mm^2", "area of the elements of detached pieces left out of the solve"),
    "area_hanging_dropped": ("mm^2", "area of the elements hanging by one edge dropped where no substep converged"),
    "area_moved": (
        "mm^2",
        "area the bad-element rule gave back by moving free nodes onto the tool (bad_elements = move)",
    ),
    "area_solve": ("mm^2", "change of area in the solve (volume change of the material)"),
    "newton_iterations": ("1", "Newton iterations of the step's converged (sub)steps"),
    "newton_failed": ("1", "Newton iterations spent in attempts that were cut back"),
    "cutbacks": ("1", "halvings of the step"),
    "substeps": ("1", "substeps the step took"),
    "dt_min": ("s", "the shortest substep"),
    "n_free_particles": ("1", "particles of the step's cloud in no element"),
    "n_dropped_elements": ("1", "bad elements removed at the tool"),
    "n_detached_elements": ("1", "elements of pieces that lost contact with the driven body"),
    "n_hanging_dropped": (
        "1",
        "elements hanging by one edge dropped where no substep converged (the step's last resort)",
    ),
    "n_moved_onto_tool": ("1", "free nodes of bad elements moved onto the tool (bad_elements = move)"),
    "n_inserted": ("1", "particles A-PFEM inserted in the step"),
    "n_relocated": ("1", "particles the refiner moved (tool-edge insertion)"),
    "n_removed": ("1", "inserted particles the refiner removed at the step's start (coarsening)"),
    "min_angle": ("deg", "smallest angle of the step's mesh as built"),
    "spurious_holes": ("1", "hole loops larger than 0.05 h^2 at the end of the step"),
    "tool_force_x": ("N/mm", "force the workpiece exerts on the tool, x (the cutting force F_c)"),
    "tool_force_y": ("N/mm", "force the workpiece exerts on the tool, y (the thrust force F_t)"),
    "contact_particles": ("1", "particles pressing on the tool"),
    "max_penetration": ("mm", "deepest penetration of a particle into the tool"),
    "augmentations": ("1", "augmented-Lagrangian rounds after the first solve"),
    "support_work": ("N mm/mm", "work the prescribed boundaries do on the workpiece in the step (pfemkit.energy)"),
    "plastic_work": ("N mm/mm", "plastic work of the material in the step: dissipation and stored hardening"),
    "chip_thickness": (
        "mm",
        "chip thickness normal to the rake face, 1-2 depths of cut above the surface (with a cutting tool)",
    ),
    "chip_thickness_ratio": ("1", "depth of cut over chip thickness (with a cutting tool)"),
    "shear_angle": ("deg", "shear angle of the thin-shear-plane model from the chip ratio (with a cutting tool)"),
    "contact_length": ("mm", "tool-chip contact length along the rake face (with a cutting tool)"),
    "rake_friction_ratio": ("1", "sum |f_t| / sum |f_n| of the contact forces on the rake face (with a cutting tool)"),
    "cut_depth": (
        "mm",
        "depth of cut taken: initial top minus the mean height of the machined surface behind the edge (with a cutting tool)",
    ),
    "temperature_max": ("K", "highest particle temperature at the end of the step (with [thermal])"),
    "temperature_mean": ("K", "capacity-weighted mean temperature of the step's mesh at its end (with [thermal])"),
    "heat_generated": (
        "N mm/mm",
        "heat the plastic work released in the step: taylor_quinney x plastic_work (with [thermal])",
    ),
    "heat_content_change": ("N mm/mm", "heat the workpiece's mesh gained in the step's conduction (with [thermal])"),
    "heat_convected": ("N mm/mm", "heat the convective outline gave to the ambient in the step (with [thermal])"),
    "heat_through_fixed": ("N mm/mm", "heat the fixed-temperature particles took out in the step (with [thermal])"),
    "friction_work": ("N mm/mm", "work friction dissipated at the tool in the step (with [thermal])"),
    "heat_to_tool": (
        "N mm/mm",
        "the tool's share of friction_work: (1 - friction_partition) x friction_work (with [thermal])",
    ),
    "elastic_energy": (
        "N mm/mm",
        "elastic energy stored in the workpiece's mesh at the end of the step; its volumetric part the "
        "formulation's own where it has a pressure (with [thermal]; pfemkit.energy)",
    ),
    "elastic_energy_start": (
        "N mm/mm",
        "elastic energy of the step's new mesh at its start, after the state was carried to it: the previous "
        "row's elastic_energy minus this is what the remesh and the transfer lost (with [thermal])",
    ),
    "time_heat": ("s", "wall time: heat conduction (with [thermal]; part of transfer)"),
    **{f"time_{p}": ("s", f"wall time: {_PHASES[p]}") for p in STEP_PHASES},
    "step_wall_time": ("s", "wall time of the step"),
    "wall_time": ("s", "wall time since the run started (resumed parts included)"),
}
"""``column -> (unit, description)`` for the fixed columns."""

MEASURED_WHEN_POSSIBLE = (
    "chip_thickness",
    "chip_thickness_ratio",
    "shear_angle",
    "contact_length",
    "rake_friction_ratio",
    "cut_depth",
)
"""Columns that are ``nan`` in a step where there is nothing to measure (no chip yet, no contact on the rake face)."""

FAMILIES = (
    (re.compile(r"reaction_(.+)_([xy])"), "N/mm", "force boundary {0} exerts on the workpiece, {1}"),
    (re.compile(r"probe_(.+)_u([xy])"), "mm", "displacement of probe {0} since t = 0, {1}"),
)


def _lookup(column):
    if column in COLUMNS:
        return COLUMNS[column]
    for pattern, unit, text in FAMILIES:
        match = pattern.fullmatch(column)
        if match:
            return unit, text.format(*match.groups())
    raise KeyError(f"history column {column!r} is not documented in pfemkit.io.columns")


def unit_of(column: str) -> str:
    """The unit of a ``history.csv`` column (``"1"`` for counts and ratios)."""
    return _lookup(column)[0]


def describe(column: str) -> str:
    """What a ``history.csv`` column measures."""
    return _lookup(column)[1]


def markdown_table() -> str:
    """The column table of docs/output.md."""
    lines = ["| column | unit | meaning |", "|---|---|---|"]
    lines += [f"| `{c}` | {u} | {d} |" for c, (u, d) in COLUMNS.items()]
    lines += ["| `reaction_<name>_x`, `_y` | N/mm | force the boundary `<name>` exerts on the workpiece |"]
    lines += ["| `probe_<name>_ux`, `_uy` | mm | displacement of the probe `<name>` since t = 0 |"]
    return "\n".join(lines)
