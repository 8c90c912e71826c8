"""What a run shows while it works: the progress line, the log handlers, SIGTERM as an interrupt."""

import logging
import sys
import time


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
            f"t={t:.4g} s newton={int(row['newton_iterations'])}"
            + (f" Fc={row['tool_force_x']:.4g} N/mm" if row.get("tool_force_x") else "")
            + (f" free={int(row['n_free_particles'])}" if row.get("n_free_particles") else "")
            + f" elapsed {elapsed:.1f}s eta {eta:.1f}s"
        )
        end = "\n" if (not self.tty or step == steps) else ""
        self.stream.write(("\r" if self.tty else "") + line + end)
        self.stream.flush()


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that a run closes its files and keeps its checkpoint."""


def terminate(signum, frame):
    raise Terminated("SIGTERM")


def configure_logging(verbose):
    """The console handler of the ``pfemkit`` loggers (each run writes its own ``run.log``: :mod:`pfemkit.io.runlog`)."""
    logger = logging.getLogger("pfemkit")
    level = logging.INFO if verbose else logging.WARNING
    logger.setLevel(level)
    console = logging.StreamHandler(sys.stderr)
    console.setLevel(level)
    console.setFormatter(logging.Formatter("pfemkit: %(levelname)s: %(message)s"))
    logger.addHandler(console)
    return [console]


def remove_handlers(handlers):
    """Detach and close the handlers :func:`configure_logging` added."""
    for h in handlers:
        logging.getLogger("pfemkit").removeHandler(h)
        h.close()
