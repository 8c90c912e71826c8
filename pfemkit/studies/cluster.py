"""Where a study runs: a Dask cluster given by its scheduler's address, or a LocalCluster here.

The checks run before any work, so a bad ``--workers`` or ``--scheduler``
is a one-line error, not a failure after the first runs.
"""

import os
import re

SCHEDULER = re.compile(r"(tcp|tls|inproc|ucx)://[^\s/]+(:\d{1,5})?|[A-Za-z0-9.\-\[\]:]+:\d{1,5}")
"""What a ``--scheduler`` address looks like: ``tcp://host:port``, ``tls://host:port`` or ``host:port``."""


def check_cluster(scheduler, workers):
    """Refuse a ``--workers`` count or a ``--scheduler`` address that cannot work, before any work."""
    from ..errors import PfemkitError

    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256):
        raise PfemkitError(f"--workers must be a whole number from 1 to 256, got {workers!r}")
    if scheduler is not None and not SCHEDULER.fullmatch(scheduler):
        raise PfemkitError(f"--scheduler {scheduler!r} is not an address like tcp://host:8786 or tls://host:8786")


def client_for(scheduler, workers, n_members):
    """A Dask client: on an existing scheduler (reached within 10 s) or on a LocalCluster here."""
    from distributed import Client, LocalCluster

    from ..errors import PfemkitError

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise PfemkitError(f"cannot reach the Dask scheduler {scheduler}: {type(exc).__name__}: {exc}") from None
    n = workers or max(1, min(n_members, os.cpu_count() or 1))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster
