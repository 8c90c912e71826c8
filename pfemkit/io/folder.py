"""The output folder: created only where asked, written only inside, never through a link.

Every output file is either replaced atomically (:mod:`pfemkit.io.atomic`,
which renames over the name, so a link planted there is replaced, not
followed) or appended to by :func:`append_text` and :class:`LogFile`, which
refuse to open a link and write each piece with one system call (a line
is in the file whole or not at all). ``--overwrite`` removes the files of
the previous run (its known names and its VTK series) and nothing else.
"""

from __future__ import annotations

import json
import logging
import os
import re
import stat

from ..errors import OutputError, PfemkitError

RUN_FILES = ("history.csv", "summary.json", "checkpoint.npz", "scene.json")
"""The files a run writes besides its VTK series and ``run.log``."""

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


def prepare_output(out, overwrite: bool):
    """Create ``out`` (``None`` passes through); a non-empty one needs ``overwrite`` (or resume)."""
    if out is None:
        return None
    out = os.fspath(out)
    if os.path.lexists(out) and not os.path.isdir(out):
        raise PfemkitError(f"output path {out} exists and is not a directory")
    if os.path.isdir(out) and os.listdir(out) and not overwrite:
        raise PfemkitError(
            f"output directory {out} is not empty; pass --overwrite to replace its results or --resume to continue them"
        )
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the output directory {out}: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write into the output directory {out}: permission denied")
    return out


def previous_run_files(out: str, names) -> list[str]:
    """The files in ``out`` that a run of a scene called one of ``names`` wrote (links included, folders never)."""
    names = set(names)
    from .inputs import MAX_SCENE_BYTES, read_text

    for meta in ("summary.json", "scene.json"):  # the earlier run may have had another name
        try:
            recorded = json.loads(read_text(os.path.join(out, meta), "run record", 16 * MAX_SCENE_BYTES))
            names.add(str(recorded.get("scene") or recorded.get("name") or ""))
        except (PfemkitError, ValueError, AttributeError, RecursionError):
            pass
    names.discard("")
    series = re.compile(
        "(" + "|".join(re.escape(n) for n in sorted(names)) + r")(_particles|_tool)?(_\d{6})?\.(vtu|pvd)"
    )
    found = []
    for entry in os.listdir(out):
        path = os.path.join(out, entry)
        if stat.S_ISDIR(os.lstat(path).st_mode):
            continue
        if entry in RUN_FILES or entry.startswith(".tmp-") or (names and series.fullmatch(entry)):
            found.append(path)
    return sorted(found)


def clear_previous_run(out: str, names) -> None:
    """Remove the previous run's own files from ``out`` (see :func:`previous_run_files`)."""
    for path in previous_run_files(out, names):
        try:
            os.unlink(path)  # a link is removed itself, its target is untouched
        except FileNotFoundError:
            pass


def _open_append(path: str, *, truncate: bool = False) -> int:
    """A descriptor appending to ``path`` inside the output folder; a link there is removed, never followed."""
    if os.path.islink(path):
        os.unlink(path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | _NOFOLLOW | (os.O_TRUNC if truncate else 0)
    return os.open(path, flags, 0o666)


def append_text(path: str, text: str) -> None:
    """Append ``text`` to ``path`` in one write (never through a link)."""
    fd = _open_append(path)
    try:
        data = text.encode("utf-8")
        if os.write(fd, data) < len(data):  # a short write: the disk is full
            raise OutputError(f"cannot append to {path}: no space left on the device")
    finally:
        os.close(fd)


class LogFile(logging.Handler):
    """A logging handler for ``run.log``: opened without following a link, one write per record."""

    def __init__(self, path: str, *, append: bool = False):
        super().__init__()
        self.path = path
        self._fd = _open_append(path, truncate=not append)

    def emit(self, record: logging.LogRecord) -> None:
        try:
            os.write(self._fd, (self.format(record) + "\n").encode("utf-8"))
        except OSError:
            self.handleError(record)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        super().close()
