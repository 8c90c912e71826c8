"""Atomic file writes: the one way pfemkit replaces a file.

Each output is written to a temporary file beside its target, then renamed
over it, so a reader (or a run killed half-way) only ever sees the old file
or the new one, never a partial one.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def replacing(path: str, *, sync: bool = False) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on error it is removed.

    ``sync`` flushes the file to disk before the rename (for checkpoints).
    """
    tmp = _fresh_file(os.path.dirname(os.path.abspath(path)), os.path.splitext(path)[1])
    try:
        yield tmp
        if sync:
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _fresh_file(directory: str, suffix: str) -> str:
    """A new empty file in ``directory``, created with the user's umask (mkstemp's 0600 is for secrets)."""
    while True:
        tmp = os.path.join(directory, f".tmp-{secrets.token_hex(8)}{suffix}")
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666))
            return tmp
        except FileExistsError:
            continue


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
