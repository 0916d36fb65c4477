"""Issue 30, must-show 1: SIGINT and SIGTERM at random moments on every SAQ entry point.

For each entry point of ``tests/signal_stress.py`` (``ros2 run`` of the plant,
controller, sweep, road, replay and live nodes; ``saq sweep --engine graph``, ``saq road
--engine graph``, ``saq demo``, ``saq design --scheduler local``) ``--int`` SIGINTs and
``--term`` SIGTERMs, each in a trial of its own at a seeded random moment from 0 (the
interpreter's start-up) to the run's end, and the stop contract checked for each (the
module docstring of ``tests/signal_stress.py``): its own stop line and status, no
``Traceback`` / ``[FATAL]`` from any process, every bag begun readable (finalized or
after ``saq reindex``), a sweep's CSV holding every frequency the bag finished, the
plant under 5 % of a core after the sweep or road node stopped, no process left.

The run's end: for an entry point that ends by itself it is measured first, in the same
run (one trial without a signal: the ``ended first`` row of each), and the moments are
drawn up to 1.1 times that; the plant, controller and live nodes run until stopped and
get their own horizon (start-up, discovery, the running lockstep).

    ROOT=$PWD source scripts/ros_env.sh
    .venv/bin/python benchmarks/stress_signals.py [--entries saq-sweep,plant] [--int 20 --term 20] [--seed 30]

Writes ``benchmarks/results/stress_signals.json`` (``--name``; one row per entry point,
and every failed trial) and prints one line per trial; exit status 0 when every trial
passed.
Each trial's logs and bags stay under ``--out`` (default: a temporary directory,
removed when every trial passed).  About 1 h on the 2-core machine for 400 signals.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from signal_stress import (  # noqa: E402  (tests/ is not a package)
    ENTRY_POINTS, IDLE_SHARE, Fixtures, Trial, interpreter_floor_s, make_replay_bag, plan, run_trial)

def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--entries", default=",".join(ENTRY_POINTS),
                    help=f"comma-separated entry points (default all: {','.join(ENTRY_POINTS)})")
    ap.add_argument("--int", type=int, default=20, dest="n_int", help="SIGINTs per entry point (default 20)")
    ap.add_argument("--term", type=int, default=20, dest="n_term", help="SIGTERMs per entry point (default 20)")
    ap.add_argument("--seed", type=int, default=30)
    ap.add_argument("--exit-timeout", type=float, default=20.0, help="wait for each exit (s)")
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "231")))
    ap.add_argument("--out", type=Path, default=None, help="keep each trial's logs and bags here")
    ap.add_argument("--name", default="stress_signals",
                    help="results file name, benchmarks/results/NAME.json (default stress_signals; two runs of "
                         "disjoint --entries side by side on other domains take half the time)")
    ap.add_argument("--no-results", action="store_true", help="do not write the results file")
    a = ap.parse_args(argv)
    entries = [e.strip() for e in a.entries.split(",") if e.strip()]
    unknown = [e for e in entries if e not in ENTRY_POINTS]
    if unknown:
        print(f"stress_signals: error: --entries: unknown {', '.join(unknown)} (known: {', '.join(ENTRY_POINTS)})",
              file=sys.stderr)
        return 2
    out = a.out or Path(tempfile.mkdtemp(prefix="saq_stress_"))
    out.mkdir(parents=True, exist_ok=True)
    floor = interpreter_floor_s()
    fixtures = Fixtures(replay_bag=make_replay_bag(out, a.domain) if "replay" in entries else None)
    print(f"# seed {a.seed}, domain {a.domain}, interpreter floor {floor * 1e3:.0f} ms, logs in {out}", flush=True)

    t_all = time.monotonic()
    horizons: dict[str, float] = {}
    calibration = {}
    for name in entries:
        if ENTRY_POINTS[name].finite:  # one run without a signal: its duration is the horizon
            r = run_trial(Trial(-1, name, int(signal.SIGINT), 1e9), out / f"{name}_calibration", a.domain, fixtures,
                          exit_timeout_s=600.0)
            horizons[name] = round(1.1 * (r.target_s or ENTRY_POINTS[name].horizon_s), 2)
            calibration[name] = r
            print(f"# {name}: ran {r.target_s:.1f} s unsignalled ({r.outcome}, {'ok' if r.ok else 'FAIL'}): "
                  f"moments up to {horizons[name]:.1f} s", flush=True)
    trials = plan(entries, a.n_int, a.n_term, a.seed, horizons)
    print(f"{'#':>4} {'entry':11} {'signal':7} {'at_s':>6} {'outcome':12} {'rc':>4} {'idle':>5}  bags", flush=True)
    results = []
    for t in trials:
        r = run_trial(t, out / f"trial{t.index:03d}_{t.entry}", a.domain, fixtures, exit_timeout_s=a.exit_timeout)
        results.append(r)
        idle = "" if r.plant_idle_share is None else f"{r.plant_idle_share:.3f}"
        print(f"{t.index:4d} {t.entry:11} {signal.Signals(t.signum).name:7} {t.delay_s:6.2f} {r.outcome[:40]:12} "
              f"{str(r.returncode):>4} {idle:>5}  {'; '.join(r.bags) or '-'}" + ("" if r.ok else "  <-- FAIL"),
              flush=True)
        for m in (r.markers[:3] + ([r.work] if r.work else []) + r.leftovers):
            print(f"       {m}", flush=True)

    rows = []
    for name in entries:
        rs = [r for r in results if r.trial.entry == name]
        outcomes = Counter(r.outcome if not r.outcome.startswith("FAIL") else "FAIL" for r in rs)
        idles = [r.plant_idle_share for r in rs if r.plant_idle_share is not None]
        bags = [b for r in rs for b in r.bags]
        rows.append({
            "entry": name, "how": ENTRY_POINTS[name].how, "signals": len(rs),
            "SIGINT": sum(r.trial.signum == signal.SIGINT for r in rs),
            "SIGTERM": sum(r.trial.signum == signal.SIGTERM for r in rs),
            "horizon_s": horizons.get(name, ENTRY_POINTS[name].horizon_s),
            "passed": sum(r.ok for r in rs), "stopped": outcomes["stopped"], "ended_first": outcomes["ended first"],
            "interpreter": outcomes["interpreter"], "failed_outcome": outcomes["FAIL"],
            "tracebacks_or_fatal": sum(len(r.markers) for r in rs),
            "bags_begun": len(bags), "bags_finalized": sum(": ok (" in b for b in bags),
            "bags_reindexed": sum("reindexed ok" in b for b in bags),
            "bags_unreadable": sum(": FAIL" in b for b in bags),
            "work_on_disk_failures": sum(bool(r.work) for r in rs),
            "plant_idle_measured": len(idles), "plant_idle_max_share": max(idles) if idles else None,
            "plant_failsafe_then_held": sum(bool(r.plant_failsafe) and r.plant_idle_share is not None for r in rs),
            "leftovers": sum(len(r.leftovers) for r in rs),
            "calibration_ok": calibration[name].ok if name in calibration else None,
        })
    failed = [r for r in results if not r.ok] + [r for r in calibration.values() if not r.ok]
    elapsed = time.monotonic() - t_all
    print(f"# {len(results) - sum(not r.ok for r in results)}/{len(results)} passed in {elapsed:.0f} s "
          f"(interpreter floor {floor * 1e3:.0f} ms; plant idle bar {IDLE_SHARE:g} core)")
    if not a.no_results:
        from results import write_results

        write_results(a.name, {
            "seed": a.seed, "interpreter_floor_s": floor, "idle_share_bar": IDLE_SHARE, "elapsed_s": elapsed,
            "trials": len(results), "passed": len(results) - sum(not r.ok for r in results),
            "entry_points": rows,
            "failures": [{"index": r.trial.index, "entry": r.trial.entry, "signal": signal.Signals(r.trial.signum).name,
                          "at_s": r.trial.delay_s, "outcome": r.outcome, "rc": r.returncode,
                          "markers": "; ".join(r.markers[:3]), "bags": "; ".join(r.bags), "work": r.work,
                          "leftovers": "; ".join(r.leftovers)} for r in failed],
        }, script=__file__)
    if not failed and a.out is None:
        shutil.rmtree(out, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
