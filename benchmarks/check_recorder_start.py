#!/usr/bin/env python3
"""Issue 15, must-show 3: in three processes under load, the sweep's recorder has every
recorded topic from the start.

Per run: ``--hogs`` CPU-bound processes (default 2: both cores busy) are started, then the
plant and the controller executables, then the sweep executable with a bag (two
frequencies, passive); the order the processes start in is rotated from run to run so
that the sweep sometimes comes first.  From the finalized bag: the log time (sim time) of
the first message of each recorded topic against that of the first ``/saq/segment``
marker.  The plant holds sim time at t = 0 until the first segment arrives, so a topic's
first message cannot come before the marker; what must not happen is a topic starting
late, its first messages lost (before the recorder waited for its publishers, one bag had
no ``/saq/damper_cmd`` for the first 7 s of sim time).  A run passes when every topic of
``saq_plant.shared.protocol.GRAPH_TOPICS`` is in the bag and each starts within its own
publishing interval of the marker: one excitation period for ``/saq/period_peaks`` (the
first window), ``FIXED_RATE_ALLOWANCE_S`` for the rest (the plant's slowest fixed-rate
topics, joint states and IMU, come every 10 ms of sim time).

    FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/config/dds/shm_loopback.xml ROS_DOMAIN_ID=190 \\
        .venv/bin/python benchmarks/check_recorder_start.py [--runs 10] [--hogs 2]

Prints one line per run and a summary; exit status 1 if any run fails.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent
OMEGAS = (8.0, 30.0)
#: Sim time within which every fixed-rate topic must have its first message (2 x 10 ms).
FIXED_RATE_ALLOWANCE_S = 0.02
HOG = "import time\nwhile True:\n    pass\n"


def first_times(bag_dir: Path) -> dict[str, int]:
    from saq_sweep.io.bags import BagReader

    first: dict[str, int] = {}
    with BagReader(bag_dir) as bag:
        for topic, t, _raw, _type in bag.raw_messages():
            if topic not in first or t < first[topic]:
                first[topic] = t
    return first


def one_run(k: int, tmp: Path, hogs: int, timeout_s: float) -> tuple[bool, str]:
    from saq_plant.shared.protocol import GRAPH_TOPICS, TOPIC_PERIOD_PEAKS, TOPIC_SEGMENT

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    logs = {n: open(tmp / f"{k}_{n}.log", "w") for n in ("plant", "controller", "sweep")}
    bag = tmp / f"bag{k}"
    cmds = {
        "plant": [str(BIN / "plant")],
        "controller": [str(BIN / "controller"), "--ros-args", "-p", "law:=passive"],
        "sweep": [str(BIN / "sweep"), "--ros-args", "-p", "omegas:=" + ",".join(map(str, OMEGAS)), "-p", f"bag_path:={bag}",
                  "-p", f"csv_path:={tmp / f't{k}.csv'}"],
    }
    order = [("plant", "controller", "sweep"), ("sweep", "plant", "controller"), ("controller", "sweep", "plant")][k % 3]
    hog_procs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(hogs)]
    procs: dict[str, subprocess.Popen] = {}
    try:
        for name in order:
            procs[name] = subprocess.Popen(cmds[name], stdout=logs[name], stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True)
        try:
            rc = procs["sweep"].wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return False, f"run {k}: sweep did not finish within {timeout_s:g} s"
    finally:
        for p in hog_procs:
            p.kill()
            p.wait()
        for name, p in procs.items():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for f in logs.values():
            f.close()
    if rc != 0:
        return False, f"run {k}: sweep exit status {rc}"
    first = first_times(bag)
    if TOPIC_SEGMENT not in first:
        return False, f"run {k}: no segment marker in the bag"
    t_seg = first[TOPIC_SEGMENT]
    missing = sorted(set(GRAPH_TOPICS) - set(first))
    allowance = {t: FIXED_RATE_ALLOWANCE_S for t in GRAPH_TOPICS}
    allowance[TOPIC_PERIOD_PEAKS] = 1.01 * 2.0 * math.pi / OMEGAS[0]
    starts = {t: (v - t_seg) * 1e-9 for t, v in first.items() if t in allowance}
    late = {t: d for t, d in starts.items() if d > allowance[t]}
    ok = not missing and not late
    waited = "recorder waiting" in (tmp / f"{k}_sweep.log").read_text()
    latest = max(starts, key=lambda t: starts[t] / allowance[t])
    detail = (f"order {'/'.join(order)}; first segment at {t_seg * 1e-9:.3f} s sim; "
              f"missing {missing or 'none'}; late {', '.join(f'{t} +{d:.3f} s' for t, d in late.items()) or 'none'}; "
              f"closest to its allowance: {latest} +{starts[latest]:.3f} s of {allowance[latest]:.3f} s"
              f"{'; the recorder reported waiting' if waited else ''}")
    return ok, f"run {k}: {'ok' if ok else 'FAIL'} ({detail})"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--hogs", type=int, default=2, help="CPU-bound processes kept running (default 2)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per run (default 300)")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.hogs < 0:
        ap.error("--runs must be >= 1 and --hogs >= 0")
    for exe in ("plant", "controller", "sweep"):
        if not (BIN / exe).exists():
            print(f"check_recorder_start: error: {BIN / exe} not found (run scripts/setup_env.sh)", file=sys.stderr)
            return 2
    passed = 0
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="saq-recorder-start-") as tmp:
        for k in range(args.runs):
            ok, line = one_run(k, Path(tmp), args.hogs, args.timeout)
            passed += ok
            print(line, flush=True)
    print(f"{passed}/{args.runs} runs: every recorded topic from the first segment on "
          f"({args.hogs} CPU hogs, {time.monotonic() - t0:.0f} s)")
    return 0 if passed == args.runs else 1


if __name__ == "__main__":
    sys.exit(main())
