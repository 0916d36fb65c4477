"""``designs.csv`` and the CSVs beside it, appended as designs finish.

Columns: ``design`` (the design's index in the space), the varied gains, every metric
by its text as given (objectives first, then the metrics only constraints name),
``status`` (``saq_sweep.design.problem.DESIGN_STATUSES``) and ``reason``.  Numbers are
``repr`` of the float (they read back exactly); a design whose numbers are withheld has
empty metric fields.

While a search runs, each finished task's rows (its chunk of designs,
``execute.chunk_size``) are appended at once, flushed and fsynced together, in the
order tasks finish.  One fsync per task: an fsync took 0.17-0.5 ms on a local disk
here (``benchmarks/bench_sink.py``) and takes milliseconds on a network file system,
where one per row would cap a 1 000-worker search at about its 1 000 rows/s.
``--resume`` reads the complete rows back (a row cut by a kill is dropped and computed
again).  When the search completes, the file is
rewritten in design order (atomically), so it does not depend on where or in which
order the designs ran.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from saq_plant.shared.atomic import fsync_dir, write_atomic

from saq_sweep.io.progress import durable_append
from saq_sweep.design.problem import DesignError, DesignProblem, DesignRow

__all__ = ["DESIGNS_CSV", "PARETO_CSV", "header", "rows_csv", "read_rows", "DesignSink"]

DESIGNS_CSV = "designs.csv"
PARETO_CSV = "pareto.csv"


def header(problem: DesignProblem, first: str = "design") -> list[str]:
    return [first, *problem.gain_names, *(m.text for m in problem.metrics), "status", "reason"]


def _cells(problem: DesignProblem, row: DesignRow, first: str | None = None) -> list[str]:
    vals = [repr(float(row.values[m.text])) if m.text in row.values else "" for m in problem.metrics]
    return [str(row.index) if first is None else first, *(repr(float(g)) for g in row.gains), *vals, row.status,
            row.reason]


def rows_csv(problem: DesignProblem, rows: Iterable[DesignRow], *, first: str = "design",
             labels: Sequence[str] | None = None) -> str:
    """The CSV text of ``rows`` (header first); ``labels`` replace the index column."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header(problem, first))
    for k, r in enumerate(rows):
        w.writerow(_cells(problem, r, None if labels is None else labels[k]))
    return buf.getvalue()


def read_rows(path: Path, problem: DesignProblem) -> list[DesignRow]:
    """The complete rows of ``path`` (the text after the last newline is a row cut by a
    kill and is dropped); ``DesignError`` if its header is not this problem's."""
    text = path.read_text(encoding="utf-8")
    complete = text[: text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(complete))
    want = header(problem)
    got = next(reader, None)
    if got != want:
        raise DesignError(f"--resume: {path} has columns {got}, this search writes {want}")
    ng, nm = len(problem.gain_names), len(problem.metrics)
    rows = []
    for cells in reader:
        if len(cells) != len(want):
            raise DesignError(f"--resume: {path}: a row has {len(cells)} fields, expected {len(want)}")
        try:
            gains = tuple(float(c) for c in cells[1:1 + ng])
            values = {m.text: float(c) for m, c in zip(problem.metrics, cells[1 + ng:1 + ng + nm]) if c != ""}
            rows.append(DesignRow(int(cells[0]), gains, values, cells[-2], cells[-1]))
        except ValueError:
            raise DesignError(f"--resume: {path}: unreadable row {cells[:1 + ng]}") from None
    if any(not math.isfinite(v) for r in rows for v in r.values.values()):
        raise DesignError(f"--resume: {path}: a metric is not finite")
    return rows


class DesignSink:
    """``OUT/designs.csv``, appended design by design.  ``done``: rows kept from an
    interrupted run; the file is first rewritten from them (atomically, fsynced)."""

    def __init__(self, out_dir: Path, problem: DesignProblem, done: Sequence[DesignRow] = ()) -> None:
        self.path = Path(out_dir) / DESIGNS_CSV
        self.problem = problem
        self.rows: list[DesignRow] = list(done)
        write_atomic(self.path, rows_csv(problem, self.rows), durable=True)
        self._fh: IO[str] | None = self.path.open("a", encoding="utf-8", newline="")

    def append(self, row: DesignRow) -> None:
        """One row, durable (flushed and fsynced) before this returns."""
        self.append_rows([row])

    def append_rows(self, rows: Sequence[DesignRow]) -> None:
        """Rows that finished together (one task's chunk), durable before this returns:
        one write and one fsync for all of them."""
        if self._fh is None:
            raise ValueError(f"{self.path}: rows appended after the search was closed")
        if not rows:
            return
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        for row in rows:
            writer.writerow(_cells(self.problem, row))
        durable_append(self._fh, buf.getvalue())
        self.rows.extend(rows)

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def finish(self) -> list[DesignRow]:
        """Close and rewrite in design order; the sorted rows."""
        self.close()
        rows = sorted(self.rows, key=lambda r: r.index)
        write_atomic(self.path, rows_csv(self.problem, rows), durable=True)
        fsync_dir(self.path.parent)
        return rows

    def __enter__(self) -> "DesignSink":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
