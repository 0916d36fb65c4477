#!/usr/bin/env python3
"""How fast ``saq design``'s row sink makes rows durable: ``DesignSink.append`` (one
fsync per row) against ``DesignSink.append_rows`` with the rows of a task together (one
fsync per task), in one run, on the disk of ``--dir`` (README, design: "Scaling to
1 000 cores").  The rows are synthetic (no design is evaluated); the cases alternate
``--rounds`` times and the best rows/s of each is printed.

    .venv/bin/python benchmarks/bench_sink.py [--rows 1000] [--per-task 11] [--rounds 3] [--dir /tmp]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--per-task", type=int, default=11, help="rows per task (execute.chunk_size at 1 000 workers: 11)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--dir", type=Path, default=None, help="where the CSVs go (default: the system's temp folder)")
    a = ap.parse_args()
    for name in ("rows", "per_task", "rounds"):
        if getattr(a, name) < 1:
            print(f"bench_sink: error: --{name.replace('_', '-')}: must be >= 1", file=sys.stderr)
            return 2
    from saq_plant.model.params import preset
    from saq_sweep.design.problem import DesignProblem, DesignRow, parse_metric
    from saq_sweep.design.table import DesignSink

    problem = DesignProblem(params=preset("chalasani"), law="type4", gain_names=("zeta_on", "zeta_off"),
                            fixed_gains=(), damper="viscous", capacity=1.0,
                            objectives=(parse_metric("acc_peak"), parse_metric("tire_peak")))
    rows = [DesignRow(k, (0.1 + k * 1e-3, 0.05), {"acc_peak": 12.0 + k * 1e-4, "tire_peak": 0.025}, "ok")
            for k in range(a.rows)]
    tasks = [rows[i:i + a.per_task] for i in range(0, len(rows), a.per_task)]
    best = {"one fsync per row (append)": 0.0, f"one fsync per task of {a.per_task} (append_rows)": 0.0}
    with tempfile.TemporaryDirectory(dir=a.dir) as tmp:
        for r in range(a.rounds):
            for k, case in enumerate(best if r % 2 == 0 else reversed(list(best))):
                out = Path(tmp) / f"r{r}c{k}"
                out.mkdir()
                with DesignSink(out, problem) as sink:
                    t0 = time.perf_counter()
                    if case.startswith("one fsync per row"):
                        for row in rows:
                            sink.append(row)
                    else:
                        for task in tasks:
                            sink.append_rows(task)
                    dt = time.perf_counter() - t0
                best[case] = max(best[case], len(rows) / dt)
    print(f"bench_sink: {a.rows} rows, best of {a.rounds} alternating rounds, folder {a.dir or tempfile.gettempdir()}")
    for case, rate in best.items():
        print(f"  {case:<40} {rate:9.0f} rows/s  ({1e3 / rate:.3f} ms per row)")
    from results import write_results
    write_results("bench_sink", {
        "rows": a.rows, "rounds": a.rounds, "folder": str(a.dir or tempfile.gettempdir()),
        "cases": [{"case": case, "rows_per_s (best)": round(rate), "ms_per_row": round(1e3 / rate, 4)}
                  for case, rate in best.items()]}, script=__file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
