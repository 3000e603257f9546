"""Output helpers shared by the CLI and the figure/report modules: files are written atomically (to a temporary
file in the same directory, then renamed), so a failure never leaves a partial or corrupt output file."""

from __future__ import annotations

import os


def atomic_savefig(fig, path: str, dpi: int = 110) -> None:
    """Save a matplotlib figure atomically and close it."""
    import matplotlib.pyplot as plt

    tmp = f"{path}.tmp{os.getpid()}.png"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def format_row(row, full_precision: bool = False) -> str:
    """One CSV line: 8 significant digits (tables and figures), or the shortest text that reads back as the same
    double (full_precision: time series whose positions grow large)."""
    if full_precision:
        return ",".join(repr(float(v)) for v in row) + "\n"
    return ",".join(f"{v:.8g}" for v in row) + "\n"


def write_csv(rows, columns, stream, full_precision: bool = False) -> None:
    stream.write(",".join(columns) + "\n")
    for r in rows:
        stream.write(format_row(r, full_precision))


def atomic_write_csv(path: str, columns, rows, full_precision: bool = False) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            write_csv(rows, columns, fh, full_precision)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


class StreamingCsv:
    """A CSV written row by row to a temporary file beside `path` and renamed onto it when closed: the file at
    `path` is either the previous one or a complete CSV of whole rows. Leaving the block by an exception still
    publishes the rows written so far (a valid partial file: an interrupted long run keeps what it computed);
    `rows` counts them.

        with StreamingCsv("run.csv", columns) as w:
            for row in rows:
                w.write(row)
    """

    def __init__(self, path: str, columns, full_precision: bool = True):
        self.path, self.columns, self.full_precision = path, list(columns), full_precision
        self.tmp = f"{path}.tmp{os.getpid()}"
        self.rows = 0
        self._fh = None

    def __enter__(self):
        self._fh = open(self.tmp, "w", encoding="utf-8")
        self._fh.write(",".join(self.columns) + "\n")
        return self

    def write(self, row) -> None:
        self._fh.write(format_row(row, self.full_precision))
        self.rows += 1

    def __exit__(self, exc_type, exc, tb):
        try:
            self._fh.close()
            os.replace(self.tmp, self.path)
        finally:
            if os.path.exists(self.tmp):
                os.unlink(self.tmp)
        return False
