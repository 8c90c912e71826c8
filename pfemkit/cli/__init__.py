"""Command line: ``pfemkit run | plot | validate | plugins | compare | study | bench | oxley``.

Exit codes: 0 success, 2 invalid input (scene, options, output directory),
3 the solver stopped (results up to the last converged step are kept), 4 the output
cannot be written (read-only, denied, full; likewise, and ``run --resume`` continues once fixed),
130 / 143 interrupted by SIGINT / SIGTERM (likewise; ``run --resume`` continues).
"""

import argparse
import os
import signal
import sys

from .. import __version__
from ..errors import OutputError, PfemkitError
from . import commands
from .progress import ProgressBar, Terminated, terminate

__all__ = ["ProgressBar", "main"]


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
    run.add_argument("--no-figures", action="store_true", help="no quick-look figures at the end")

    plot = sub.add_parser("plot", help="quick-look figures of a run: forces, the mesh with a field, the area")
    plot.add_argument("run", help="a run's output directory")
    plot.add_argument("--step", type=int, default=None, help="the output step to draw (default: the last)")
    plot.add_argument("--field", default="eq_plastic_strain", help="field of the mesh picture (default %(default)s)")
    plot.add_argument("--out", default=None, help="folder for the figures (default RUN/figures)")

    val = sub.add_parser("validate", help="check a scene without running it")
    val.add_argument("scene", help="scene file (TOML)")
    val.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")

    cmp = sub.add_parser("compare", help="run scenes and compare them (the paper's section 4: table and figures)")
    cmp.add_argument("scenes", nargs="+", help="scene files (TOML)")
    cmp.add_argument("--out", required=True, help="output directory (one sub-directory per scene)")
    cmp.add_argument("--rerun", action="store_true", help="run every scene again even if a finished run matches")
    cmp.add_argument("--steps", default="", help="steps for the mesh pictures, e.g. 50,100,145")
    cmp.add_argument("--quiet", action="store_true", help="no progress bars")
    cmp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key of every scene")

    stu = sub.add_parser("study", help="error against run time over spacings, PFEM and A-PFEM, on Dask")
    stu.add_argument("scene", help="scene file (TOML)")
    stu.add_argument("--vary", required=True, metavar="KEY=V1,V2,...", help="e.g. domain.spacing=0.15,0.12,0.1,0.08")
    stu.add_argument("--variants", default="pfem,apfem", help="comma-separated: pfem, apfem, adaptive (size-field)")
    stu.add_argument(
        "--out", required=True, help="output directory (runs are cached there by scene hash; interrupted ones resume)"
    )
    stu.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    stu.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")
    stu.add_argument("--rerun", action="store_true", help="run every member again even if a finished run matches")

    ben = sub.add_parser("bench", help="step time by phase against the Delaunay + factorisation floor")
    ben.add_argument("scenes", nargs="*", default=["paper"], help="scene names or presets: paper, large, all")
    ben.add_argument("--steps", type=int, default=None, help="steps per scene (default: each scene's own)")
    ben.add_argument("--out", default=None, help="folder for bench.json and bench.md (default: the current one)")
    ben.add_argument("--json", default=None, help="path of the JSON figures (default OUT/bench.json)")
    ben.add_argument(
        "--examples", default=None, help="folder of the example scenes (default: ./examples or the checkout's)"
    )

    oxl = sub.add_parser("oxley", help="Oxley's analytical machining theory for a cutting scene's conditions")
    oxl.add_argument("scene", help="scene file (TOML)")
    oxl.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scene key")
    oxl.add_argument("--eta", type=float, default=0.9, help="primary-zone temperature factor (default %(default)s)")
    oxl.add_argument("--psi", type=float, default=0.9, help="interface temperature factor (default %(default)s)")
    oxl.add_argument("--json", default=None, help="also write the answer to this JSON file")

    plug = sub.add_parser("plugins", help="list the registered strategies, materials and formulations")
    plug.add_argument("--check", action="store_true", help="also load each one and report failures")
    return p


def _main_thread():
    import threading

    return threading.current_thread() is threading.main_thread()


def main(argv=None):
    """Entry point of the ``pfemkit`` command."""
    args = _parser().parse_args(argv)
    # SIGTERM like Ctrl-C: runs close their files and keep a checkpoint, worker pools are stopped
    previous = signal.signal(signal.SIGTERM, terminate) if _main_thread() else None
    try:
        return commands.COMMANDS[args.command](args)
    except PfemkitError as exc:
        print(f"pfemkit: error: {exc}", file=sys.stderr)
        return exc.exit_code if exc.exit_code != 1 else 2
    except KeyboardInterrupt as exc:
        signame = "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
        hint = " (pfemkit run ... --resume continues it)" if args.command == "run" else ""
        print(
            f"pfemkit: interrupted by {signame}; results up to the last completed step are kept{hint}", file=sys.stderr
        )
        return 143 if signame == "SIGTERM" else 130
    except BrokenPipeError:  # output piped into e.g. head: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:  # the inputs are checked before use: this is the output (read-only, full, denied)
        where = f" {exc.filename}" if exc.filename else ""
        hint = "; once that is fixed, pfemkit run ... --resume continues" if args.command == "run" else ""
        print(f"pfemkit: error: cannot write{where}: {exc.strerror or exc}{hint}", file=sys.stderr)
        return OutputError.exit_code
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
