"""``run.log``: every record of the ``pfemkit`` loggers during one run, DEBUG included.

:func:`run_log` is a context manager that :class:`~pfemkit.io.run.RunOutput`
enters, so a run writes its log from the Python API exactly as from the
command line. It lowers the ``pfemkit`` logger to DEBUG for the file only:
what reaches the application's own handlers is what reached them before
(records at or above the ``pfemkit`` logger's previous effective level),
so turning the file on does not flood a console.
"""

import contextlib
import logging
import os

from .folder import LogFile

FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"


class _Forward(logging.Handler):
    """Passes records at or above its level on to the root logger's handlers (what propagation did)."""

    def emit(self, record):
        root = logging.getLogger()
        if root.handlers:  # none: the file handler counts as one, so no last-resort print either
            root.handle(record)


@contextlib.contextmanager
def run_log(out, *, append=False):
    """Log the ``pfemkit`` loggers into ``out/run.log`` (appending on resume) while the block runs."""
    logger = logging.getLogger("pfemkit")
    file = LogFile(os.path.join(out, "run.log"), append=append)
    file.setFormatter(logging.Formatter(FORMAT))
    level, propagate = logger.level, logger.propagate
    forward = _Forward(logger.getEffectiveLevel()) if propagate else None
    logger.addHandler(file)
    if forward is not None:
        logger.addHandler(forward)
        logger.propagate = False
    logger.setLevel(logging.DEBUG)
    try:
        yield file
    finally:
        logger.setLevel(level)
        logger.propagate = propagate
        for handler in (file, forward):
            if handler is not None:
                logger.removeHandler(handler)
        file.close()
