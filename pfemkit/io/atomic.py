"""Atomic file writes: the one way pfemkit replaces a file.

Each output is written to a temporary file beside its target, then renamed
over it, so a reader (or a run killed half-way) only ever sees the old file
or the new one, never a partial one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager

# read once (reading it means setting it): files get the permissions the user's umask gives
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextmanager
def replacing(path: str, *, sync: bool = False) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on error it is removed.

    ``sync`` flushes the file to disk before the rename (for checkpoints).
    """
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=os.path.splitext(path)[1])
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp's 0600 is for secrets, not results
    try:
        yield tmp
        if sync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_with(path: str, write: Callable[[str], None], *, sync: bool = False) -> None:
    """Replace ``path`` atomically with what ``write(temporary_path)`` writes."""
    with replacing(path, sync=sync) as tmp:
        write(tmp)


def write_bytes(path: str, data: bytes, *, sync: bool = False) -> None:
    """Replace ``path`` with ``data`` atomically."""
    with replacing(path, sync=sync) as tmp, open(tmp, "wb") as fh:
        fh.write(data)


def write_text(path: str, text: str) -> None:
    """Replace ``path`` with ``text`` (UTF-8) atomically."""
    with replacing(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
