"""The sub-commands of ``pfemkit``: each takes the parsed arguments and returns the exit code."""

import math
import os
import sys

from .. import __version__
from ..errors import PfemkitError
from .progress import ProgressBar, configure_logging, remove_handlers


def _run(args):
    from ..io.folder import prepare_output
    from ..loop import simulate
    from ..scene import load_scene

    scene = load_scene(args.scene, args.set)
    if args.resume:
        from ..io.checkpoint import load_checkpoint

        if not os.path.isdir(args.out):
            raise PfemkitError(f"cannot resume: output directory {args.out} does not exist")
        saved = load_checkpoint(args.out, steps=scene.time.steps)  # refuse before the log of the earlier run is touched
        from ..io.records import resume_hash
        from ..io.run import what_differs

        if saved.scene_hash != resume_hash(scene):  # refused here, in one line, before the run's header
            raise PfemkitError(f"cannot resume in {args.out}: {what_differs(scene, args.out)}")
        t_saved = float(saved.history["time"][-1]) if len(saved.history) else 0.0
        if scene.time.finished(saved.step, t_saved):
            print(
                f"pfemkit: the run in {args.out} has completed all {saved.step} steps: nothing to resume "
                "(to extend it, raise time.steps and time.t_end together, keeping the step length)",
                file=sys.stderr,
            )
            return 0
    out = prepare_output(args.out, args.overwrite or args.resume)
    handlers = configure_logging(args.verbose)
    try:
        print(
            f"pfemkit {__version__}: scene '{scene.name}', {len(scene.domain.points)} particles, "
            f"{len(scene.domain.triangles)} elements, {scene.time.describe()} -> {out}"
            + (" (resuming)" if args.resume else ""),
            file=sys.stderr,
        )
        result = simulate(
            scene, out, overwrite=True, resume=args.resume, progress=None if args.quiet else ProgressBar()
        )
    finally:
        remove_handlers(handlers)
    if not args.no_figures and len(result.history):
        _quick_look(out)
    if not result.converged:
        print(f"pfemkit: solver stopped: {result.message}; results up to then are in {out}", file=sys.stderr)
        return 3
    print(f"pfemkit: done in {result.wall_time:.1f} s; results in {out}", file=sys.stderr)
    return 0


def _quick_look(out):
    """The quick-look figures of a finished run; a missing matplotlib or a failed figure is one line, never fatal."""
    import importlib.util

    from ..plots.backend import INSTALL_HINT

    if importlib.util.find_spec("matplotlib") is None:
        print(f"pfemkit: quick-look figures need matplotlib: {INSTALL_HINT}", file=sys.stderr)
        return
    from ..plots.quicklook import quick_look

    try:
        paths = quick_look(out)
    except Exception as exc:  # the results are written: a figure that fails must not hide them
        print(f"pfemkit: warning: no quick-look figures ({type(exc).__name__}: {exc})", file=sys.stderr)
        return
    print(f"pfemkit: figures: {', '.join(os.path.relpath(p, out) for p in paths)} in {out}", file=sys.stderr)


def _plot(args):
    from ..io.inputs import checked_input
    from ..plots.backend import require_matplotlib

    require_matplotlib()  # before any file is read
    if not os.path.isdir(args.run):
        raise PfemkitError(f"no run folder {args.run}")
    for name in ("summary.json", "history.csv"):
        checked_input(os.path.join(args.run, name), f"the run's {name}", 1 << 30)
    from ..plots.quicklook import quick_look

    try:
        paths = quick_look(args.run, step=args.step, field=args.field, out=args.out)
    except KeyError as exc:
        raise PfemkitError(f"--field: {exc.args[0]}") from None
    except ValueError as exc:  # a history.csv or VTK file that does not parse
        raise PfemkitError(f"cannot read the run in {args.run}: {exc}") from None
    for p in paths:
        print(p)
    return 0


def _validate(args):
    from ..scene import load_scene

    scene = load_scene(args.scene, args.set)
    print(
        f"scene '{scene.name}' is valid: {scene.material.name} material, {scene.formulation.name} formulation, "
        f"{len(scene.domain.points)} particles, {len(scene.domain.triangles)} elements, "
        f"{len(scene.boundaries)} boundaries, {scene.time.describe()}"
    )
    if scene.strategy_names:
        print("strategies: " + ", ".join(f"{k} = {v}" for k, v in scene.strategy_names.items()))
    if scene.tool is not None:
        low = scene.tool.lowest_point
        print(f"tool: {len(scene.tool.vertices)} vertices, lowest point at [{low[0]:g}, {low[1]:g}]")
    if scene.thermal is not None:
        print("thermal: " + _thermal_line(scene.thermal))
    return 0


def _thermal_line(spec) -> str:
    """What a scene's ``[thermal]`` does, in one line."""
    m = spec.material
    if spec.adiabatic:
        how = "adiabatic (no conduction)"
    else:
        how = f"conduction, diffusivity {m.diffusivity:.4g} mm^2/s, theta {spec.theta:g}"
        how += ", lumped capacity" if spec.lumped else ", consistent capacity"
    parts = [how, f"from {spec.initial_temperature:g} K", f"Taylor-Quinney {spec.taylor_quinney:g}"]
    parts.append(f"friction heat to the workpiece {spec.friction_partition:g}")
    if not spec.adiabatic:
        parts += [f"{f.boundary} held at {f.temperature:g} K" for f in spec.fixed]
        if spec.convection is not None:
            parts.append(f"convection h = {spec.convection[0]:g} to {spec.convection[1]:g} K")
    return ", ".join(parts)


def _plugins(args):
    from ..plugins import PluginError, all_registries

    failures = 0
    for registry in all_registries():
        print(f"{registry.kind}s ({registry.group}):")
        for entry in registry.entries():
            status = ""
            if args.check:
                try:
                    registry.load(entry.name)
                    status = "  ok"
                except PluginError as exc:
                    status, failures = f"  BROKEN: {exc}", failures + 1
            print(f"  {entry.name:<22} {entry.distribution:<22} {entry.target}{status}")
    return 2 if failures else 0


def _compare(args):
    from ..studies.compare import compare

    try:
        steps = [int(v) for v in args.steps.split(",") if v.strip()]
    except ValueError:
        raise PfemkitError(f"--steps must be comma-separated step numbers, got {args.steps!r}") from None
    from ..io.folder import prepare_output

    prepare_output(args.out, True)  # compare keeps its finished runs in it
    handlers = configure_logging(False)

    def progress_factory(name):
        print(f"pfemkit compare: running {name}", file=sys.stderr)
        return None if args.quiet else ProgressBar()

    try:
        rows, checked = compare(args.scenes, args.out, rerun=args.rerun, picture_steps=steps,
                                progress_factory=progress_factory, overrides=args.set)  # fmt: skip
    finally:
        remove_handlers(handlers)
    with open(os.path.join(args.out, "comparison.md"), encoding="utf-8") as fh:
        print(fh.read())
    return 0


def _study(args):
    from ..studies.work_precision import study

    key, sep, text = args.vary.partition("=")
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not sep or not key.strip() or len(values) < 2 or not all(math.isfinite(v) for v in values):
        raise PfemkitError(f"--vary must be KEY=V1,V2,... with at least two finite numbers, got {args.vary!r}")
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    from ..io.folder import prepare_output
    from ..studies.cluster import check_cluster

    check_cluster(args.scheduler, args.workers)

    prepare_output(args.out, True)  # the study keeps its finished runs in it
    handlers = configure_logging(True)
    try:
        result = study(args.scene, key.strip(), values, variants, args.out, scheduler=args.scheduler,
                       workers=args.workers, rerun=args.rerun)  # fmt: skip
    finally:
        remove_handlers(handlers)
    rows, ref = result.rows, result.reference
    failed = [r for r in rows if not r.get("converged")]
    for r in rows:
        print(
            f"{r['variant']:>6} {key}={r['value']:<8g} particles={r.get('n_particles', '-')!s:>6} "
            f"wall={r.get('wall_time', float('nan')):8.1f}s Fc={r.get('cutting_force', float('nan')):8.2f} "
            f"depth={r.get('cut_depth', float('nan')):.3f} "
            + ("" if r.get("steady", True) else f"not steady ({r.get('steady_change_percent', float('nan')):+.1f} %) ")
            + f"err_F={r.get('force_error', float('nan')):.3g} err_sxx={r.get('sigma_error', float('nan')):.3g}"
            + ("" if r.get("converged") else f"  FAILED: {r.get('message')}")
        )
    for variant, grids in (result.convergence or {}).items():
        for quantity, label in (("cutting_force", "Fc"), ("specific_cutting_force", "Fc / cut depth")):
            if quantity in grids:
                print(f"{variant:>6} {label} over {key}: {grids[quantity].describe()}")
    if ref is not None:
        print(f"force reference: {ref['force_reference']} ({ref['variant']}), Fc = {ref['cutting_force']:.2f} N/mm")
    print(
        f"study.csv, convergence.json and work_precision.png in {args.out}"
        + (f"; {len(failed)} runs failed" if failed else "")
    )
    return 3 if failed else 0  # a member that did not finish is not a result


def _bench(args):
    from ..studies.bench import PRESETS, SCENES, bench

    names = []
    for item in args.scenes:
        if item in PRESETS:
            names += [n for n in PRESETS[item] if n not in names]
        elif item in SCENES:
            names.append(item)
        else:
            raise PfemkitError(f"unknown bench scene {item!r}; choose from {', '.join(list(PRESETS) + list(SCENES))}")
    if args.steps is not None and args.steps < 1:
        raise PfemkitError(f"--steps must be positive, got {args.steps}")
    if args.out is not None:
        from ..io.folder import prepare_output

        prepare_output(args.out, True)  # created if missing; its other files are left alone
    json_path = args.json or os.path.join(args.out or ".", "bench.json")
    folder = os.path.dirname(os.path.abspath(json_path))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        raise PfemkitError(f"--json {json_path}: the folder {folder} does not exist or is not writable")
    from ..io.atomic import write_text
    from ..studies.bench_report import markdown_table

    report = lambda line: print(line, flush=True)
    document = bench(names, steps=args.steps, json_path=json_path, report=report, examples=args.examples)
    table = os.path.splitext(json_path)[0] + ".md"
    write_text(table, markdown_table(document) + "\n")
    print(f"figures in {json_path} and {table}")
    return 0


def _oxley(args):
    import json

    from ..scene import load_scene
    from ..studies import oxley, oxley_scene

    for flag, value in (("--eta", args.eta), ("--psi", args.psi)):
        if not 0.0 < value <= 1.0:
            raise PfemkitError(f"{flag} must be in (0, 1], got {value:g}")
    scene = load_scene(args.scene, args.set)
    cut, work, thermal = oxley_scene.for_scene(scene)
    try:
        answer = oxley.solve(cut, work, eta=args.eta, psi=args.psi)
    except ValueError as exc:
        raise PfemkitError(f"Oxley's theory has no solution for scene '{scene.name}': {exc}") from None
    print(oxley_scene.report(scene.name, cut, answer, thermal))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"scene": scene.name, "cut": vars(cut), **answer.as_dict()}, fh, indent=2)
    return 0


COMMANDS = {
    "run": _run,
    "plot": _plot,
    "validate": _validate,
    "plugins": _plugins,
    "compare": _compare,
    "study": _study,
    "bench": _bench,
    "oxley": _oxley,
}
