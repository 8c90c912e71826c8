"""The per-step history: an in-memory table and its ``history.csv`` writer."""

import csv
import hashlib
import io
import re

import numpy as np

from .atomic import write_text
from .folder import append_text

_INTEGER = re.compile(r"-?[0-9]+")


class History:
    """Rows of scalars, one per step, with a fixed column order."""

    def __init__(self, columns=None):
        self.columns = list(columns or [])
        self.rows = []

    def append(self, row):
        """Add a row (a dict); the first row fixes the columns."""
        if not self.columns:
            self.columns = list(row)
        missing = set(self.columns) ^ set(row)
        if missing:
            raise KeyError(f"history row keys differ from the columns: {sorted(missing)}")
        self.rows.append([row[c] for c in self.columns])

    def __len__(self):
        return len(self.rows)

    def __getitem__(self, column):
        """A column as a float array."""
        i = self.columns.index(column)
        return np.array([r[i] for r in self.rows], dtype=float)

    def to_csv(self):
        """The table as CSV text (floats written with full precision)."""
        return _csv([self.columns]) + self.csv_rows()

    def csv_rows(self, start=0):
        """CSV text of the rows from index ``start`` on, without the header."""
        return _csv(
            [repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in r] for r in self.rows[start:]
        )

    @classmethod
    def read_csv(cls, path, max_rows=None):
        """Load a ``history.csv`` written by pfemkit (its first ``max_rows`` rows, if given).

        Integers come back as ``int`` and the rest as ``float``, so the rows
        write out again character for character.
        """
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            h = cls(next(reader))
            for r in reader:
                if max_rows is not None and len(h.rows) >= max_rows:
                    break
                h.rows.append([int(v) if _INTEGER.fullmatch(v) else float(v) for v in r])
        return h


class HistoryWriter:
    """Context manager keeping ``path`` equal to the history after every step.

    The first flush writes the whole table atomically; later ones append the
    rows added since in one write (never through a link), so a run of many
    steps writes each row once. The checkpoint records how many rows are
    its own, and a resumed run rewrites the file with exactly those.
    """

    def __init__(self, path, history):
        self.path = path
        self.history = history
        self._written = None  # rows in the file, once this writer has written it
        self._digest = None  # sha256 of the file's text, kept up to date as it grows

    def __enter__(self):
        return self

    def flush(self):
        """Bring the file up to date with the history."""
        rows = len(self.history.rows)
        if self._written is None or rows < self._written:
            text = self.history.to_csv()
            write_text(self.path, text)
            self._digest = hashlib.sha256(text.encode("utf-8"))
        elif rows > self._written:
            text = self.history.csv_rows(self._written)
            append_text(self.path, text)
            self._digest.update(text.encode("utf-8"))
        self._written = rows

    @property
    def digest(self):
        """The sha256 (hex) of the file as written so far (what a checkpoint records), in O(1)."""
        return self._digest.hexdigest() if self._digest is not None else None

    def __exit__(self, *exc):
        if self.history.columns:
            self.flush()
        return False


def _csv(rows):
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()
