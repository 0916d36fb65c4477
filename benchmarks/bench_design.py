#!/usr/bin/env python3
"""Speed benchmark of ``saq design``: the same design search serially and on a Dask
``LocalCluster`` (issue 13, must-show 3), in the same process, and Dask's per-task cost.

Case: type 4 on the chalasani car (Table 3.1), a 20 x 20 grid of zeta_on (0.1-2, log) x
zeta_off (0.01-0.5, log) = 400 designs, objectives ``acc_peak,tire_peak`` over
``--omega`` (default 1:150:10, a quarter of the 40-frequency band, to keep the
benchmark near 3 minutes on 2 cores; ``--omega 1:150:40`` is the full band).

* serial: ``saq_sweep.design.search.run_designs`` with the serial executor (no Dask).
* local: the same on ``saq_sweep.design.execute.open_executor("local", --workers)``
  (default 2 single-threaded worker processes of a ``distributed.LocalCluster`` on
  127.0.0.1, its ``LOCAL_CONFIG``), chunks sized by ``execute.chunk_size``;
  the cluster's start is timed apart and reported (it is paid once per command).
* Interleaved (``--rounds``, default 4): the designs are dealt into that many shares
  and each share is run by every case in turn (serial, local, ceiling), the order
  flipped each round, so that the machine's drift over the minutes of a run falls on
  every case alike (a serial run first and the cluster after it once gave a
  "ceiling" of 2.34x on 2 cores: the serial run had been slowed).
* The rows of both must be equal (the benchmark checks it).
* Per-task cost: ``--noop`` (default 2000) no-op tasks through the same cluster
  (``client.map`` + ``gather``), wall time / tasks: what a task costs the scheduler and
  workers beyond its work; and the round trip of one no-op task (median of 50).
* The design search's own overhead: local wall x workers - serial wall, per task.
* The machine's ceiling: the same designs split over ``--workers`` plain processes
  started at once (no Dask; ``--no-ceiling`` skips it): what two cores give two
  independent processes here, the most any scheduler can reach.

Prints one table and a scaling estimate to ``--cores`` cores (default 1000) from the
measured time per design and Dask's per-task cost (README "saq design").

Usage: .venv/bin/python benchmarks/bench_design.py [--workers 2] [--omega 1:150:10]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import statistics
import subprocess
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _noop(x: int) -> int:
    return x


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--omega", default="1:150:10")
    ap.add_argument("--n", type=int, default=20, help="grid points per gain (n x n designs)")
    ap.add_argument("--noop", type=int, default=2000)
    ap.add_argument("--cores", type=int, default=1000)
    ap.add_argument("--no-ceiling", action="store_true", help="skip the plain-processes ceiling")
    ap.add_argument("--rounds", type=int, default=4,
                    help="interleaved rounds: the designs dealt into this many shares, each share run by every "
                         "case in turn, the order flipped each round (the machine's speed drifts)")
    ap.add_argument("--share", type=int, default=None, help=argparse.SUPPRESS)  # a ceiling process
    ap.add_argument("--round", type=int, default=0, help=argparse.SUPPRESS)  # the ceiling process's round
    args = ap.parse_args()

    from saq_plant.model.params import preset
    from saq_plant.model.steady import log_omegas
    from saq_sweep.design.execute import Executor, chunk_size, open_executor
    from saq_sweep.design.problem import DesignProblem, DesignSpace, parse_grid, parse_metric
    from saq_sweep.design.search import run_designs

    start, stop, n = args.omega.split(":")
    space = DesignSpace((parse_grid(f"zeta_on=0.1:2:{args.n}:log"), parse_grid(f"zeta_off=0.01:0.5:{args.n}:log")))
    problem = DesignProblem(preset("chalasani"), "type4", space.gains, (), "", 1.0,
                            (parse_metric("acc_peak"), parse_metric("tire_peak")),
                            omegas_rad_s=tuple(float(w) for w in log_omegas(float(start), float(stop), int(n))))
    items = list(enumerate(space.designs()))
    if args.rounds < 1:
        print("bench_design: error: --rounds: must be >= 1", file=sys.stderr)
        return 2
    if args.share is not None:  # one of the ceiling's plain processes: every workers-th design of a round
        t0 = time.perf_counter()
        run_designs(problem, items[args.round::args.rounds][args.share::args.workers], Executor("none", 1),
                    lambda rows: None)
        print(f"# share {args.share} {time.perf_counter() - t0:.3f}")
        return 0
    print(f"bench_design: type4 on chalasani, {len(items)} designs, objectives acc_peak,tire_peak, "
          f"omega {args.omega}; {args.workers} workers; {args.rounds} interleaved rounds")

    def ceiling_round(r: int) -> float:
        """The round's designs split over ``--workers`` plain processes started at once."""
        cmd = [sys.executable, os.path.abspath(__file__), "--workers", str(args.workers), "--omega", args.omega,
               "--n", str(args.n), "--rounds", str(args.rounds), "--round", str(r)]
        procs = [subprocess.Popen([*cmd, "--share", str(k)], stdout=subprocess.PIPE, text=True)
                 for k in range(args.workers)]
        # each process times its own share (its interpreter start and imports left out)
        return max(float(p.communicate()[0].split()[-1]) for p in procs)

    serial_rows: list = []
    local_rows: list = []
    serial_s = local_s = 0.0
    ceiling_s = 0.0 if not args.no_ceiling else math.nan
    tasks = chunk = 0
    with contextlib.ExitStack() as stack:
        t0 = time.perf_counter()
        executor = stack.enter_context(open_executor("local", args.workers))  # saq design --scheduler local
        client = executor.client
        start_s = time.perf_counter() - t0
        # The machine's speed drifts over minutes (a serial run first and the cluster
        # after it compare two different machines): the designs are dealt into rounds,
        # each round runs every case on its share, and the order flips each round.
        for r in range(args.rounds):
            share = items[r::args.rounds]
            cases = ["serial", "local"] + ([] if args.no_ceiling else ["ceiling"])
            line = []
            for case in (cases if r % 2 == 0 else cases[::-1]):
                t0 = time.perf_counter()
                if case == "serial":
                    run_designs(problem, share, Executor("none", 1), serial_rows.extend)
                    dt = time.perf_counter() - t0
                    serial_s += dt
                elif case == "local":
                    stats = run_designs(problem, share, executor, local_rows.extend)
                    dt = time.perf_counter() - t0
                    local_s += dt
                    tasks += stats["tasks"]
                    chunk = stats["chunk_designs"]
                else:
                    dt = ceiling_round(r)
                    ceiling_s += dt
                line.append(f"{case} {dt:.1f} s")
            print(f"# round {r + 1}/{args.rounds} ({len(share)} designs): {', '.join(line)}", flush=True)
        same = sorted(serial_rows, key=lambda r: r.index) == sorted(local_rows, key=lambda r: r.index)

        client.gather(client.map(_noop, range(100), pure=False))  # warm
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(args.noop), pure=False))
        noop_s = (time.perf_counter() - t0) / args.noop
        trips = []
        for k in range(50):
            t0 = time.perf_counter()
            client.submit(_noop, k, pure=False).result()
            trips.append(time.perf_counter() - t0)
        trip_s = statistics.median(trips)
    per_design_s = serial_s / len(items)
    stats = {"tasks": tasks, "chunk_designs": chunk}

    speedup = serial_s / local_s
    overhead_task_s = max(0.0, local_s * args.workers - serial_s) / max(1, stats["tasks"])
    print()
    print("| run | wall s | designs/s | speed-up |")
    print("|---|---|---|---|")
    print(f"| serial (no Dask) | {serial_s:.2f} | {len(items) / serial_s:.2f} | 1.00 |")
    print(f"| LocalCluster, {args.workers} workers (start {start_s:.2f} s not included) | {local_s:.2f} | "
          f"{len(items) / local_s:.2f} | {speedup:.2f} |")
    print(f"| LocalCluster, start included | {local_s + start_s:.2f} | {len(items) / (local_s + start_s):.2f} | "
          f"{serial_s / (local_s + start_s):.2f} |")
    if math.isfinite(ceiling_s):
        print(f"| ceiling: {args.workers} plain processes at once, no Dask | {ceiling_s:.2f} | "
              f"{len(items) / ceiling_s:.2f} | {serial_s / ceiling_s:.2f} |")
        print(f"\nLocalCluster reaches {100 * ceiling_s / local_s:.0f} % of the machine's ceiling")
    print()
    print(f"rows equal (serial vs local): {same}")
    print(f"chunks: {stats['chunk_designs']} designs per task, {stats['tasks']} tasks; "
          f"{per_design_s * 1e3:.0f} ms per design (serial)")
    print(f"Dask per task: {noop_s * 1e3:.2f} ms throughput-bound ({args.noop} no-op tasks), "
          f"{trip_s * 1e3:.2f} ms one round trip (median of 50); the search's own overhead "
          f"{overhead_task_s * 1e3:.1f} ms per task (local wall x workers - serial wall)")
    # Scaling estimate: the scheduler is one process; Dask states about 1 ms per task
    # (distributed.dask.org), the no-op figure above is this machine's.
    per_task_s = max(noop_s, 1e-3)
    chunk = chunk_size(10 ** 9, args.cores, per_design_s)
    task_s = chunk * per_design_s
    demand = args.cores / task_s  # tasks per second the cores ask for
    busy = demand * per_task_s
    eff = 1.0 / (1.0 + per_task_s / task_s) if busy < 1.0 else 1.0 / busy
    print(f"scaling to {args.cores} cores: chunk_size gives {chunk} designs per task ({task_s:.1f} s of work); "
          f"the cores ask for {demand:.0f} tasks/s, the scheduler at {per_task_s * 1e3:.1f} ms per task is "
          f"{100 * min(busy, 1.0):.0f} % busy; estimated efficiency {100 * eff:.0f} %, "
          f"{args.cores * eff / per_design_s:.0f} designs/s")
    n_chunk1 = args.cores / per_design_s * per_task_s
    print(f"  (with one design per task the scheduler would need {100 * n_chunk1:.0f} % of its capacity: "
          f"{'the bottleneck' if n_chunk1 > 1 else 'fine'})")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
