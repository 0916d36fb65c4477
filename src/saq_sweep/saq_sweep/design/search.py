"""A design search from its problem to its result: evaluate, stream to disk, the Pareto
set, the marked designs against it, and the passive reference.

``run_designs`` is the one loop every scheduler goes through: the designs still to do
are chunked (``execute.chunk_size``), handed to the executor, and each finished chunk's
rows go to ``on_rows`` (``DesignSink.append_rows`` and the progress bar) at once: they
arrive together, in one task result, and are made durable with one fsync.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from saq_sweep.design.execute import Executor, chunk_size, chunks_of
from saq_sweep.design.pareto import FrontDistance, front_distance, non_dominated
from saq_sweep.design.problem import DesignProblem, DesignRow, evaluate

__all__ = ["run_designs", "pareto_set", "Mark", "marked", "passive_reference", "DesignResult",
           "REFERENCE_GAIN"]

#: the passive reference curve is drawn over this gain of law ``passive``
REFERENCE_GAIN = "zeta"


def run_designs(problem: DesignProblem, items: Sequence[tuple[int, tuple[float, ...]]], executor: Executor,
                on_rows: Callable[[Sequence[DesignRow]], None], *, chunk: int | None = None) -> dict[str, Any]:
    """Evaluate ``items`` (``(index, gains)``); the rows of each chunk go to ``on_rows``
    as the chunk finishes (``list.extend`` collects them).  Without ``chunk``, the first
    design is evaluated here to time one and size the chunks.  Returns what happened
    (chunk size, tasks, seconds)."""
    items = list(items)
    t0 = time.perf_counter()
    probe_s = None
    if items and chunk is None and executor.client is not None:
        first = evaluate(problem, *items[0])
        probe_s = time.perf_counter() - t0
        on_rows([first])
        items = items[1:]
        chunk = chunk_size(len(items), executor.workers, probe_s)
    chunk = chunk or 1
    chunks = chunks_of(items, chunk)
    for rows in executor.run(problem, chunks):
        on_rows(rows)
    out: dict[str, Any] = {"chunk_designs": chunk, "tasks": len(chunks), "wall_s": time.perf_counter() - t0}
    if probe_s is not None:
        out["first_design_s"] = probe_s
    return out


def pareto_set(problem: DesignProblem, rows: Sequence[DesignRow]) -> list[DesignRow]:
    """The non-dominated rows among the ``ok`` ones (feasible, every number known),
    ordered by the first objective."""
    ok = [r for r in rows if r.ok]
    if not ok:
        return []
    pts = [[r.values[m.text] for m in problem.objectives] for r in ok]
    mask = non_dominated(pts)
    front = [r for r, keep in zip(ok, mask) if keep]
    return sorted(front, key=lambda r: ([r.values[m.text] for m in problem.objectives], r.index))


@dataclass(frozen=True)
class Mark:
    """A design placed against the front: ``label`` (e.g. ``law default``), its row and
    its ``FrontDistance`` (None when it has no numbers or is infeasible)."""

    label: str
    row: DesignRow
    distance: FrontDistance | None
    front_design: int | None  # the design index of the front point that beats it most
    dominates: int = 0  # front designs it dominates: it lies beyond the front the search found

    def record(self, problem: DesignProblem) -> dict[str, Any]:
        out: dict[str, Any] = {"label": self.label, "gains": dict(zip(problem.gain_names, self.row.gains)),
                               "status": self.row.status, **({"reason": self.row.reason} if self.row.reason else {}),
                               "objectives": {m.text: self.row.values.get(m.text) for m in problem.objectives}}
        if self.distance is not None:
            out.update(on_front=self.distance.on_front, improvement=self.distance.improvement,
                       front_design=self.front_design, dominates_front_designs=self.dominates,
                       gaps={m.text: g for m, g in zip(problem.objectives, self.distance.gaps)})
        return out


def marked(problem: DesignProblem, labelled: Sequence[tuple[str, DesignRow]], front: Sequence[DesignRow]
           ) -> list[Mark]:
    """Each labelled design with its distance to ``front``."""
    pts = [[r.values[m.text] for m in problem.objectives] for r in front]
    out = []
    for label, row in labelled:
        if not row.ok or not pts:
            out.append(Mark(label, row, None, None))
            continue
        p = [row.values[m.text] for m in problem.objectives]
        d = front_distance(p, pts)
        beaten = sum(1 for q in pts if all(a <= b for a, b in zip(p, q)) and any(a < b for a, b in zip(p, q)))
        out.append(Mark(label, row, d, front[d.best].index, beaten))
    return out


def passive_reference(problem: DesignProblem) -> DesignProblem:
    """The problem's metrics for the passive law over its ζ (no constraints' verdicts
    are needed for a reference curve, but they are kept: the same columns)."""
    return problem.with_law("passive", (REFERENCE_GAIN,))


@dataclass(frozen=True)
class DesignResult:
    """What ``saq design`` draws and reports."""

    problem: DesignProblem
    rows: tuple[DesignRow, ...]
    front: tuple[DesignRow, ...]
    marks: tuple[Mark, ...]
    reference_problem: DesignProblem | None
    reference: tuple[DesignRow, ...]
    log_gains: tuple[bool, ...] = ()  # per varied gain: spaced in its logarithm (the plots' axes)
