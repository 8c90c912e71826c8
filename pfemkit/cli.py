"""Command line: ``pfemkit run | validate | plugins | compare | study | bench``.

Exit codes: 0 success, 2 invalid input (scene, options, output directory),
3 the solver stopped (results up to the last converged step are kept),
130 / 143 interrupted by SIGINT / SIGTERM (likewise; ``run --resume`` continues).
"""

import argparse
import logging
import math
import os
import signal
import sys
import time

from . import __version__
from .errors import PfemkitError


def _parser():
    p = argparse.ArgumentParser(prog="pfemkit", description="Particle Finite Element Method for metal cutting.")
    p.add_argument("--version", action="version", version=f"pfemkit {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scene and write its results")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--out", required=True, help="output directory")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")
    again = run.add_mutually_exclusive_group()
    again.add_argument("--overwrite", action="store_true", help="replace results in a non-empty output directory")
    again.add_argument("--resume", action="store_true", help="continue the run in --out after its last checkpoint")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("-v", "--verbose", action="store_true", help="log Newton iterations to stderr too")

    val = sub.add_parser("validate", help="check a scene without running it")
    val.add_argument("scene", help="scene file (TOML)")
    val.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")

    cmp = sub.add_parser("compare", help="run scenes and compare them (the paper's section 4: table and figures)")
    cmp.add_argument("scenes", nargs="+", help="scene files (TOML)")
    cmp.add_argument("--out", required=True, help="output directory (one sub-directory per scene)")
    cmp.add_argument("--rerun", action="store_true", help="run every scene again even if a finished run matches")
    cmp.add_argument("--steps", default="", help="steps for the mesh pictures, e.g. 50,100,145")
    cmp.add_argument("--quiet", action="store_true", help="no progress bars")

    stu = sub.add_parser("study", help="error against run time over spacings, PFEM and A-PFEM, on Dask")
    stu.add_argument("scene", help="scene file (TOML)")
    stu.add_argument("--vary", required=True, metavar="KEY=V1,V2,...", help="e.g. domain.spacing=0.15,0.12,0.1,0.08")
    stu.add_argument("--variants", default="pfem,apfem", help="comma-separated: pfem, apfem")
    stu.add_argument("--out", required=True, help="output directory (runs are cached there by scene hash)")
    stu.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    stu.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")

    ben = sub.add_parser("bench", help="step time by phase against the Delaunay + factorisation floor")
    ben.add_argument("scenes", nargs="*", default=["paper"], help="scene names or presets: paper, large, all")
    ben.add_argument("--steps", type=int, default=None, help="steps per scene (default: each scene's own)")
    ben.add_argument("--json", default="bench.json", help="write the figures here too (default bench.json)")

    plug = sub.add_parser("plugins", help="list the registered strategies, materials and formulations")
    plug.add_argument("--check", action="store_true", help="also load each one and report failures")
    return p


class ProgressBar:
    """One status line on stderr, redrawn in place on a terminal."""

    def __init__(self, stream=sys.stderr, width=30):
        self.stream, self.width = stream, width
        self.tty = stream.isatty()
        self.start = time.perf_counter()
        self._last_pct = -1
        self._first = None  # steps done before this process (a resumed run), for the ETA

    def __call__(self, step, steps, t, row):
        frac = step / steps
        pct = int(100 * frac)
        if not self.tty and pct < 100 and pct // 10 == self._last_pct // 10:
            return  # in a log file, one line per 10 %
        self._last_pct = pct
        filled = int(self.width * frac)
        elapsed = time.perf_counter() - self.start
        if self._first is None:
            self._first = step - 1
        eta = elapsed / (step - self._first) * (steps - step)
        line = (
            f"[{'#' * filled}{'.' * (self.width - filled)}] {pct:3d}% step {step}/{steps} "
            f"t={t:.4g} newton={int(row['newton_iterations'])}"
            + (f" Fc={row['tool_force_x']:.4g}" if row.get("tool_force_x") else "")
            + (f" free={int(row['n_free_particles'])}" if row.get("n_free_particles") else "")
            + f" elapsed {elapsed:.1f}s eta {eta:.1f}s"
        )
        end = "\n" if (not self.tty or step == steps) else ""
        self.stream.write(("\r" if self.tty else "") + line + end)
        self.stream.flush()


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that a run closes its files and keeps its checkpoint."""


def _terminate(signum, frame):
    raise Terminated("SIGTERM")


def _main_thread():
    import threading

    return threading.current_thread() is threading.main_thread()


def _configure_logging(out, verbose, append=False):
    root = logging.getLogger("pfemkit")
    root.setLevel(logging.DEBUG)
    handler = logging.FileHandler(os.path.join(out, "run.log"), mode="a" if append else "w", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    handler.setLevel(logging.DEBUG)
    root.addHandler(handler)
    console = logging.StreamHandler(sys.stderr)
    console.setLevel(logging.INFO if verbose else logging.WARNING)
    console.setFormatter(logging.Formatter("pfemkit: %(levelname)s: %(message)s"))
    root.addHandler(console)
    return [handler, console]


def _run(args):
    from .driver import simulate
    from .io.records import prepare_output
    from .scene import load_scene

    scene = load_scene(args.scene, args.set)
    if args.resume:
        from .io.checkpoint import load_checkpoint

        if not os.path.isdir(args.out):
            raise PfemkitError(f"cannot resume: output directory {args.out} does not exist")
        load_checkpoint(args.out)  # refuse before the log of the earlier run is touched
    out = prepare_output(args.out, args.overwrite or args.resume)
    handlers = _configure_logging(out, args.verbose, append=args.resume)
    try:
        print(
            f"pfemkit {__version__}: scene '{scene.name}', {len(scene.domain.points)} particles, "
            f"{len(scene.domain.triangles)} elements, {scene.time.steps} steps -> {out}"
            + (" (resuming)" if args.resume else ""),
            file=sys.stderr,
        )
        result = simulate(
            scene, out, overwrite=True, resume=args.resume, progress=None if args.quiet else ProgressBar()
        )
    finally:
        for h in handlers:
            logging.getLogger("pfemkit").removeHandler(h)
            h.close()
    if not result.converged:
        print(f"pfemkit: solver stopped: {result.message}; results up to then are in {out}", file=sys.stderr)
        return 3
    print(f"pfemkit: done in {result.wall_time:.1f} s; results in {out}", file=sys.stderr)
    return 0


def _validate(args):
    from .scene import load_scene

    scene = load_scene(args.scene, args.set)
    print(
        f"scene '{scene.name}' is valid: {scene.material.name} material, {scene.formulation.name} formulation, "
        f"{len(scene.domain.points)} particles, {len(scene.domain.triangles)} elements, "
        f"{len(scene.boundaries)} boundaries, {scene.time.steps} steps"
    )
    if scene.strategy_names:
        print("strategies: " + ", ".join(f"{k} = {v}" for k, v in scene.strategy_names.items()))
    if scene.tool is not None:
        low = scene.tool.lowest_point
        print(f"tool: {len(scene.tool.vertices)} vertices, lowest point at [{low[0]:g}, {low[1]:g}]")
    return 0


def _plugins(args):
    from .plugins import PluginError, all_registries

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
    from .studies.compare import compare

    try:
        steps = [int(v) for v in args.steps.split(",") if v.strip()]
    except ValueError:
        raise PfemkitError(f"--steps must be comma-separated step numbers, got {args.steps!r}") from None
    os.makedirs(args.out, exist_ok=True)
    handlers = _configure_logging(args.out, False)

    def progress_factory(name):
        print(f"pfemkit compare: running {name}", file=sys.stderr)
        return None if args.quiet else ProgressBar()

    try:
        rows, checked = compare(args.scenes, args.out, rerun=args.rerun, picture_steps=steps,
                                progress_factory=progress_factory)  # fmt: skip
    finally:
        for h in handlers:
            logging.getLogger("pfemkit").removeHandler(h)
            h.close()
    with open(os.path.join(args.out, "comparison.md"), encoding="utf-8") as fh:
        print(fh.read())
    return 0


def _study(args):
    from .studies.work_precision import study

    key, sep, text = args.vary.partition("=")
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not sep or not key.strip() or len(values) < 2 or not all(math.isfinite(v) for v in values):
        raise PfemkitError(f"--vary must be KEY=V1,V2,... with at least two finite numbers, got {args.vary!r}")
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    os.makedirs(args.out, exist_ok=True)
    handlers = _configure_logging(args.out, True)
    try:
        rows, ref = study(args.scene, key.strip(), values, variants, args.out, scheduler=args.scheduler,
                          workers=args.workers)  # fmt: skip
    finally:
        for h in handlers:
            logging.getLogger("pfemkit").removeHandler(h)
            h.close()
    failed = [r for r in rows if not r.get("converged")]
    for r in rows:
        print(
            f"{r['variant']:>6} {key}={r['value']:<8g} particles={r.get('n_particles', '-')!s:>6} "
            f"wall={r.get('wall_time', float('nan')):8.1f}s Fc={r.get('cutting_force', float('nan')):8.2f} "
            f"err_F={r.get('force_error', float('nan')):.3g} err_sxx={r.get('sigma_error', float('nan')):.3g}"
            + ("" if r.get("converged") else f"  FAILED: {r.get('message')}")
        )
    print(f"study.csv and work_precision.png in {args.out}" + (f"; {len(failed)} runs failed" if failed else ""))
    return 0


def _bench(args):
    from .studies.bench import PRESETS, SCENES, bench

    names = []
    for item in args.scenes:
        if item in PRESETS:
            names += [n for n in PRESETS[item] if n not in names]
        elif item in SCENES:
            names.append(item)
        else:
            raise PfemkitError(
                f"unknown bench scene {item!r}; choose from {', '.join(list(PRESETS) + list(SCENES))}"
            )
    if args.steps is not None and args.steps < 1:
        raise PfemkitError(f"--steps must be positive, got {args.steps}")
    from .io.atomic import write_text
    from .studies.bench import markdown_table

    document = bench(names, steps=args.steps, json_path=args.json, report=lambda line: print(line, flush=True))
    table = os.path.splitext(args.json)[0] + ".md"
    write_text(table, markdown_table(document) + "\n")
    print(f"figures in {args.json} and {table}")
    return 0


def main(argv=None):
    """Entry point of the ``pfemkit`` command."""
    args = _parser().parse_args(argv)
    # SIGTERM like Ctrl-C: runs close their files and keep a checkpoint, worker pools are stopped
    previous = signal.signal(signal.SIGTERM, _terminate) if _main_thread() else None
    try:
        commands = {
            "run": _run,
            "validate": _validate,
            "plugins": _plugins,
            "compare": _compare,
            "study": _study,
            "bench": _bench,
        }
        return commands[args.command](args)
    except PfemkitError as exc:
        print(f"pfemkit: error: {exc}", file=sys.stderr)
        return exc.exit_code if exc.exit_code != 1 else 2
    except KeyboardInterrupt as exc:
        signame = "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
        hint = " (pfemkit run ... --resume continues it)" if args.command == "run" else ""
        print(f"pfemkit: interrupted by {signame}; results up to the last completed step are kept{hint}", file=sys.stderr)
        return 143 if signame == "SIGTERM" else 130
    except BrokenPipeError:  # output piped into e.g. head: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
