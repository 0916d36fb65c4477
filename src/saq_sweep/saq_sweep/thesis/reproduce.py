"""``saq figures``' run: every thesis figure computed once, plotted, then the findings.

``run_all(out_dir, jobs)`` computes every distinct sweep of the figure registry
(``saq_sweep.thesis.figures``) and of the findings (``saq_sweep.thesis.findings``) once, in parallel
across processes, plots all figures in parallel, evaluates the findings and writes
``report.md`` / ``report.html``.  Apart from both modules so that neither imports the
other's caller.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from saq_sweep.thesis import findings as fmod
from saq_sweep.thesis.figures import FIGURES, FigureData, compute_figure, figure_filename, plot_figure

__all__ = ["RunResult", "run_all"]


@dataclass
class RunResult:
    out_dir: Path
    figures: dict[str, Path]  # fig id -> PNG
    findings: list[Any]
    report_md: Path
    report_html: Path | None
    elapsed_s: float
    n_tasks: int


def _compute_task(key: Any) -> Any:
    return key.compute()


def _plot_task(data: FigureData, path: Path) -> Path:
    return plot_figure(data, path)


def _strip(data: FigureData) -> FigureData:
    """Drop per-frequency results (only the arrays are plotted) to keep pickles small."""
    runs = tuple(dataclasses.replace(r, results=()) for r in data.runs)
    return dataclasses.replace(data, runs=runs)


def _progress(total: int, desc: str, quiet: bool | None) -> Any:
    from tqdm import tqdm

    disable = (not sys.stderr.isatty()) if quiet is None else quiet
    return tqdm(total=total, desc=desc, disable=disable, leave=False)


def run_all(
    out_dir: str | os.PathLike[str],
    *,
    jobs: int | None = None,
    figure_ids: Sequence[str] | None = None,
    quiet: bool | None = None,
    with_findings: bool = True,
) -> RunResult:
    """Compute and plot the figures (all, or ``figure_ids``), then the findings and the report."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ids = list(FIGURES) if figure_ids is None else list(figure_ids)
    unknown = [i for i in ids if i not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure id(s): {', '.join(unknown)}")
    specs = [FIGURES[i] for i in ids]
    keys: dict[Any, None] = {}
    for s in specs:
        for k in s.sweep_keys() + s.history_keys():
            keys[k] = None
    finding_inputs: dict[str, Any] = {}
    if with_findings:
        finding_inputs = fmod.required_inputs()
        for k in finding_inputs.values():
            keys[k] = None
    todo = sorted(keys, key=lambda k: -k.cost())
    jobs = jobs or os.cpu_count() or 1
    cache: dict[Any, Any] = {}
    paths: dict[str, Path] = {}
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        bar = _progress(len(todo) + len(specs), "saq figures", quiet)
        futs = {ex.submit(_compute_task, k): k for k in todo}
        damper_needed = any(s.kind == "damper" for s in specs)
        if damper_needed:
            compute_figure(FIGURES["A.7"], cache)  # cheap; fills cache["damper_fit"]
        plot_futs = {}
        pending_specs = list(specs)

        def submit_ready() -> None:
            for s in list(pending_specs):
                need = s.sweep_keys() + s.history_keys()
                if all(k in cache for k in need):
                    pending_specs.remove(s)
                    data = _strip(compute_figure(s, cache))
                    plot_futs[ex.submit(_plot_task, data, out / figure_filename(s.fig_id))] = s.fig_id

        submit_ready()
        for fut in as_completed(futs):
            cache[futs[fut]] = fut.result()
            bar.update(1)
            submit_ready()
        for fut in as_completed(plot_futs):
            paths[plot_futs[fut]] = fut.result()
            bar.update(1)
        bar.close()
    found: list[Any] = []
    md = out / "report.md"
    html: Path | None = None
    if with_findings:
        inputs = {name: cache[k] for name, k in finding_inputs.items()}
        found = fmod.compute_findings(inputs)
        ordered = {i: paths[i] for i in ids if i in paths}
        md, html = fmod.write_report(found, ordered, out, elapsed_s=time.perf_counter() - t0)
    return RunResult(out, {i: paths[i] for i in ids if i in paths}, found, md, html,
                     time.perf_counter() - t0, len(todo))
