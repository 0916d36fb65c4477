#!/usr/bin/env python3
"""Design-search throughput of the ideal engine (issue 17, must-show 2): type 4
40-frequency sweeps per second per core, this working tree against an earlier revision,
in the same run.

The workload is what ``saq design`` evaluates per design: a steady-state sweep of type 4
(Eq. 2.12) from rest over 40 log-spaced frequencies 1-150 rad/s on ``chalasani``
(Table 3.1), A = 10 mm, for ``--designs`` (zeta_on, zeta_off) points spread over the
design benchmark's grid (0.1-2 x 0.01-0.5, log).  Each side runs in its own interpreter
(``PYTHONPATH`` at its ``src/``; the baseline is ``git archive REV src`` unpacked in a
temporary folder), one core, the loop timed by CPU time (``time.process_time``, imports
excluded), best of ``--repeat`` interleaved runs.  Printed: sweeps/s per core for each,
the ratio, and the largest relative difference of the T values between the two (the
faster engine must give the same numbers).

    python benchmarks/bench_throughput.py [--baseline-rev 367dffa] [--designs 6] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, sys, time
import numpy as np
from saq_controller.laws import make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import log_omegas, steady_state
designs = json.loads(sys.argv[1])
P = preset("chalasani")
omegas = [float(w) for w in log_omegas(1.0, 150.0, 40)]
laws = [make_law("type4", {"zeta_on": on, "zeta_off": off}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
        for on, off in designs]
t0 = time.process_time()
rows = [[[r.status, r.T_acc, r.T_susp, r.T_tire] for r in (steady_state(P, law, w, 0.01) for w in omegas)]
        for law in laws]
cpu = time.process_time() - t0
print(json.dumps({"cpu_s": cpu, "rows": rows}))
"""


def design_points(n: int) -> list[tuple[float, float]]:
    """``n`` points on the diagonal and anti-diagonal of the log grid 0.1-2 x 0.01-0.5."""
    pts = []
    for i in range(n):
        s = i / max(1, n - 1)
        t = s if i % 2 == 0 else 1.0 - s
        pts.append((round(0.1 * 20.0 ** s, 6), round(0.01 * 50.0 ** t, 6)))
    return pts


def run_side(src: Path, designs: list[tuple[float, float]]) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(src / p) for p in ("saq_plant", "saq_controller", "saq_sweep")),
               OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", WORKER, json.dumps(designs)], env=env, capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"bench_throughput: error: the run with {src} failed:\n{proc.stderr.strip()[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def max_rel_diff(a: list, b: list) -> tuple[float, int]:
    worst, status_diffs = 0.0, 0
    for da, db in zip(a, b):
        for ra, rb in zip(da, db):
            if ra[0] != rb[0]:
                status_diffs += 1
                continue
            for x, y in zip(ra[1:], rb[1:]):
                if x is not None and y is not None and math.isfinite(x) and math.isfinite(y):
                    worst = max(worst, abs(x - y) / max(abs(y), 1e-300))
    return worst, status_diffs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-rev", default="367dffa", help="git revision of the 'before' engine (default: 367dffa)")
    ap.add_argument("--designs", type=int, default=6, help="design points per run (default 6)")
    ap.add_argument("--repeat", type=int, default=3, help="interleaved runs per side, best taken (default 3)")
    args = ap.parse_args(argv)
    if args.designs < 1 or args.repeat < 1:
        ap.error("--designs and --repeat must be >= 1")
    designs = design_points(args.designs)
    with tempfile.TemporaryDirectory(prefix="saq-bench-throughput-") as tmp:
        archive = Path(tmp) / "base.tar"
        proc = subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive), args.baseline_rev, "src"],
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise SystemExit(f"bench_throughput: error: --baseline-rev: {proc.stderr.strip()}")
        with tarfile.open(archive) as tf:
            tf.extractall(tmp, filter="data")
        base_src, work_src = Path(tmp) / "src", ROOT / "src"
        best = {"before": math.inf, "after": math.inf}
        rows: dict[str, list] = {}
        for k in range(args.repeat):
            for side, src in (("before", base_src), ("after", work_src)):
                out = run_side(src, designs)
                best[side] = min(best[side], out["cpu_s"])
                rows[side] = out["rows"]
                print(f"  run {k + 1} {side:6s}: {out['cpu_s']:.3f} s CPU for {len(designs)} sweeps", flush=True)
    diff, status_diffs = max_rel_diff(rows["after"], rows["before"])
    rate = {s: len(designs) / best[s] for s in best}
    print(f"type 4, 40 frequencies 1-150 rad/s, {len(designs)} designs {designs}")
    print(f"before ({args.baseline_rev}): {rate['before']:.3f} sweeps/s per core (best {best['before']:.3f} s CPU)")
    print(f"after (working tree): {rate['after']:.3f} sweeps/s per core (best {best['after']:.3f} s CPU)")
    print(f"ratio after/before: {rate['after'] / rate['before']:.2f}x")
    print(f"largest relative T difference: {diff:.2e}; frequencies whose status differs: {status_diffs}")
    from results import write_results
    write_results("bench_throughput", {
        "workload": "type 4, 40 frequencies 1-150 rad/s, chalasani", "designs": designs, "repeat": args.repeat,
        "sides": [{"side": f"before ({args.baseline_rev})", "best_cpu_s": round(best["before"], 4),
                   "sweeps_per_s_per_core": round(rate["before"], 4)},
                  {"side": "after (working tree)", "best_cpu_s": round(best["after"], 4),
                   "sweeps_per_s_per_core": round(rate["after"], 4)}],
        "ratio_after_over_before": round(rate["after"] / rate["before"], 3),
        "largest_relative_T_difference": float(f"{diff:.3g}"), "status_differences": status_diffs},
        script=__file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
