"""The per-step history: an in-memory table and its ``history.csv`` writer."""

import csv
import io

import numpy as np

from .atomic import write_text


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
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.columns)
        for r in self.rows:
            writer.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in r])
        return buf.getvalue()

    @classmethod
    def read_csv(cls, path):
        """Load a ``history.csv`` written by pfemkit."""
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            h = cls(next(reader))
            for r in reader:
                h.rows.append([float(v) for v in r])
        return h


class HistoryWriter:
    """Context manager keeping ``path`` equal to the history after every step."""

    def __init__(self, path, history):
        self.path = path
        self.history = history

    def __enter__(self):
        return self

    def flush(self):
        """Rewrite the file atomically with all rows so far."""
        write_text(self.path, self.history.to_csv())

    def __exit__(self, *exc):
        if self.history.columns:
            self.flush()
        return False
