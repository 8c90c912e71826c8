"""The one way pfemkit reads a file it is given: a scene, an ``extends`` base, a mesh, a checkpoint.

Before anything is opened, :func:`checked_input` refuses with one line (a
:class:`~pfemkit.errors.PfemkitError` naming what the file was for and its
path) anything that is not a regular, readable file of a sane size: a
directory, a FIFO (which would block), a device such as ``/dev/zero``
(which never ends), a missing or unreadable path. Text is UTF-8, a byte
order mark is accepted and dropped.
"""

from __future__ import annotations

import os
import stat

from ..errors import PfemkitError

MAX_SCENE_BYTES = 1 << 20  # 1 MiB of TOML is far beyond any scene
MAX_MESH_BYTES = 1 << 30  # a mesh file of 1 GiB holds some 10^7 triangles
MAX_CHECKPOINT_BYTES = 8 << 30


class InputError(PfemkitError):
    """A file pfemkit was asked to read is not what it must be."""

    exit_code = 2


def checked_input(path: str | os.PathLike, what: str, max_bytes: int) -> str:
    """``path`` if it names a regular, readable file of at most ``max_bytes``; :class:`InputError` otherwise."""
    path = os.fspath(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{what} {path} is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{what} {path} is not a regular file (a pipe, socket or device)")
    if info.st_size > max_bytes:
        raise InputError(f"{what} {path} is too large ({info.st_size} bytes; at most {max_bytes})")
    if not os.access(path, os.R_OK):
        raise InputError(f"cannot read {what} {path}: permission denied")
    return path


def read_bytes(path: str | os.PathLike, what: str, max_bytes: int) -> bytes:
    """The content of a checked input file (see :func:`checked_input`)."""
    path = checked_input(path, what, max_bytes)
    try:
        # O_NONBLOCK: should the file have been swapped for a FIFO since the check, do not hang
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    if len(data) > max_bytes:
        raise InputError(f"{what} {path} is too large (more than {max_bytes} bytes)")
    return data


def read_text(path: str | os.PathLike, what: str, max_bytes: int) -> str:
    """A checked input file as UTF-8 text (a byte order mark is dropped)."""
    data = read_bytes(path, what, max_bytes)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {os.fspath(path)} is not UTF-8 text (byte {exc.start})") from None
    return text[1:] if text.startswith("\ufeff") else text
