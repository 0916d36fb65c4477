"""Must-show 4 of issue 15: 20 SIGINTs and 20 SIGTERMs on the three-process graph.

Each of the 40 trials starts the plant, controller and sweep console scripts, sends
one signal to a randomly chosen node at a random moment (seeded: start-up, discovery
or the running lockstep), stops the rest with SIGINT, and checks every process's
output for ``Traceback`` and ``[FATAL]``, that the signalled node exited by itself and
printed its one stop line, and that the bag is finalized (``tests/signal_stress.py``).
Bounded: each trial waits at most ``--max-delay`` s before its signal and
``--exit-timeout`` s for each exit, so 40 trials take at most about 40 x (6 + 2 x 15) s;
typically ~6 s each.

    export PYTHONPATH=$PWD/tests ROS_DOMAIN_ID=231
    .venv/bin/python benchmarks/stress_signals.py [--int 20 --term 20 --seed 15 --max-delay 6]

Exit status 0 when every trial passed; the table goes to stdout, each trial's logs stay
under ``--out`` (default: a temporary directory, removed when all passed).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from signal_stress import plan, run_trial  # noqa: E402  (tests/ is not a package)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--int", type=int, default=20, dest="n_int", help="SIGINTs (default 20)")
    ap.add_argument("--term", type=int, default=20, dest="n_term", help="SIGTERMs (default 20)")
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--max-delay", type=float, default=6.0, help="latest signal moment after start (s)")
    ap.add_argument("--exit-timeout", type=float, default=15.0, help="wait for each exit (s)")
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "231")))
    ap.add_argument("--out", type=Path, default=None, help="keep each trial's logs and bag here")
    a = ap.parse_args(argv)
    out = a.out or Path(tempfile.mkdtemp(prefix="saq_stress_"))
    trials = plan(a.n_int, a.n_term, a.seed, a.max_delay)
    print(f"# {len(trials)} trials, seed {a.seed}, domain {a.domain}, logs in {out}")
    print(f"{'#':>3} {'signal':7} {'node':10} {'at_s':>6} {'exit':>5} {'rc':>4} {'lines':>5} {'stop':>4} {'markers':>7}  bag")
    failed = 0
    t_all = time.monotonic()
    for t in trials:
        r = run_trial(t, out / f"trial{t.index:02d}", a.domain, exit_timeout_s=a.exit_timeout)
        failed += not r.ok
        print(f"{t.index:3d} {signal.Signals(t.signum).name:7} {t.node:10} {t.delay_s:6.2f} "
              f"{'yes' if r.exited else 'NO':>5} {str(r.returncode):>4} {r.lines_after:5d} {r.stop_lines:4d} {len(r.markers):7d}  {r.bag}"
              + ("" if r.ok else "  <-- FAIL") + (f" killed={r.killed}" if r.killed else ""), flush=True)
        for m in r.markers[:3]:
            print(f"      {m}")
    print(f"# {len(trials) - failed}/{len(trials)} passed in {time.monotonic() - t_all:.0f} s")
    if not failed and a.out is None:
        shutil.rmtree(out, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
