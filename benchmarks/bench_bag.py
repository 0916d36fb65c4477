"""Bag compression: bytes on disk and recording throughput, zstd and lz4 against none.

A ``saq demo``-like recording (``saq_sweep.runs.demo.DEMO_CASES``: passive, types 1, 2*
and 3 on ``chalasani``, the one-process node graph at 1 kHz with its in-process
recorder), once per ``--bag-compression`` and ``--repeat`` times, interleaved and in a
rotating order (the machine's speed drifts between runs; compare only ratios measured
in the same invocation).  Printed per compression:

* bytes on disk of the four bags, against the uncompressed bags (``none``) and against
  the sum of the recorded messages' CDR bytes;
* the graph's throughput with that bag (sim s per wall s over the four laws; best and
  every run) and its ratio to ``none``'s;
* the recorder alone: every message of the ``none`` bags written again through
  ``saq_sweep.io.bags.BagWriter`` with that compression (messages per second, best run).

    FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/config/dds/shm_loopback.xml ROS_DOMAIN_ID=226 \\
        .venv/bin/python benchmarks/bench_bag.py [--omega 10:60:3] [--max-periods 60] [--repeat 3]
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

COMPRESSIONS = ("none", "zstd", "lz4")


def bag_bytes(bag: Path) -> int:
    return sum(f.stat().st_size for f in bag.iterdir() if f.is_file())


def record(out: Path, compression: str, omegas: list[float], max_periods: int) -> tuple[float, float, int]:
    """The demo's four laws with ``compression``: (sim s, wall s, bytes on disk).  A
    frequency that does not settle ends after ``max_periods`` periods (the demo's
    120 s minimum of sim time per unsettled frequency is dropped: type 3 spends most of
    a demo there, recording the same message mix)."""
    from saq_plant.model.params import preset
    from saq_sweep.runs.demo import DEMO_CASES
    from saq_sweep.nodes.graph import GraphOptions, run_graph

    params = preset("chalasani")
    sim = wall = 0.0
    size = 0
    for choice, _label in DEMO_CASES:
        bag = out / choice.name
        options = GraphOptions(bag_compression=compression, max_periods=max_periods, min_segment_s=0.0)
        run = run_graph(params, choice, omegas, 0.01, options=options, bag_dir=bag)
        sim += run.sim_s
        wall += run.wall_s
        size += bag_bytes(bag)
    return sim, wall, size


def rewrite_rate(bags: list[Path], compression: str, tmp: Path) -> tuple[float, int]:
    """Messages per second of BagWriter writing every message of ``bags`` (read first)."""
    from saq_sweep.io.bags import BagReader, BagWriter

    data = []
    for bag in bags:
        with BagReader(bag) as r:
            data.append((r.topics(), list(r.raw_messages())))
    n = sum(len(msgs) for _, msgs in data)
    t0 = time.perf_counter()
    for k, (topics, msgs) in enumerate(data):
        with BagWriter(tmp / f"{compression}_{k}", compression=compression) as w:
            handles = {t: w.add_topic(t, ty) for t, ty in topics.items()}
            for topic, t, raw, _ in msgs:
                w.write_raw(handles[topic], t, raw)
    dt = time.perf_counter() - t0
    for k in range(len(data)):
        shutil.rmtree(tmp / f"{compression}_{k}")
    return n / dt, n


def payload_bytes(bags: list[Path]) -> int:
    from saq_sweep.io.bags import BagReader

    total = 0
    for bag in bags:
        with BagReader(bag) as r:
            total += sum(len(raw) for _, _, raw, _ in r.raw_messages())
    return total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--omega", default="10:60:3", help="START:STOP:N, log-spaced rad/s (default 10:60:3)")
    ap.add_argument("--max-periods", type=int, default=60, help="periods before a frequency ends unsettled")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    try:
        start, stop, n = (float(x) for x in a.omega.split(":"))
    except ValueError:
        print(f"bench_bag: error: --omega: expected START:STOP:N (got {a.omega!r})", file=sys.stderr)
        return 2
    if a.repeat < 1:
        print(f"bench_bag: error: --repeat: must be >= 1 (got {a.repeat})", file=sys.stderr)
        return 2
    from saq_plant.model.steady import log_omegas
    from saq_sweep.dds import ensure_loopback_dds

    ensure_loopback_dds()
    omegas = [float(w) for w in log_omegas(start, stop, int(n))]
    rate: dict[str, list[float]] = {c: [] for c in COMPRESSIONS}
    size: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        keep = tmp / "none_bags"
        for rep in range(a.repeat):
            order = COMPRESSIONS[rep % 3:] + COMPRESSIONS[:rep % 3]
            for c in order:
                out = tmp / f"{c}_{rep}"
                sim, wall, b = record(out, c, omegas, a.max_periods)
                rate[c].append(sim / wall)
                size[c] = b
                if c == "none" and not keep.exists():
                    out.rename(keep)
                else:
                    shutil.rmtree(out)
                print(f"  run {rep + 1} {c:>4}: {sim:.1f} sim s in {wall:.2f} s = {sim / wall:.2f} sim s/wall s, "
                      f"{b / 1e6:.1f} MB", flush=True)
        bags = sorted(p for p in keep.iterdir() if p.is_dir())
        payload = payload_bytes(bags)
        writer: dict[str, list[float]] = {c: [] for c in COMPRESSIONS}
        for rep in range(a.repeat):
            for c in COMPRESSIONS[rep % 3:] + COMPRESSIONS[:rep % 3]:
                r, n_msgs = rewrite_rate(bags, c, tmp)
                writer[c].append(r)
    load = os.getloadavg()
    print(f"\nsaq demo laws on {len(omegas)} frequencies {a.omega} rad/s (at most {a.max_periods} periods each), "
          f"one process, 1 kHz; {n_msgs} messages, "
          f"{payload / 1e6:.1f} MB of CDR payload; best of {a.repeat} (interleaved); load {load[0]:.2f} {load[1]:.2f}")
    print(f"{'compression':>11} | {'MB on disk':>10} | {'of none':>7} | {'of payload':>10} | "
          f"{'graph sim s/wall s':>18} | {'vs none':>7} | {'median vs none':>14} | {'writer msg/s':>12} | {'vs none':>7}")
    base, base_med, base_w = max(rate["none"]), statistics.median(rate["none"]), max(writer["none"])
    for c in COMPRESSIONS:
        best = max(rate[c])
        print(f"{c:>11} | {size[c] / 1e6:10.2f} | {size[c] / size['none']:7.1%} | {size[c] / payload:10.1%} | "
              f"{best:18.2f} | {best / base:7.3f} | {statistics.median(rate[c]) / base_med:14.3f} | "
              f"{max(writer[c]):12.0f} | {max(writer[c]) / base_w:7.3f}")
    print("graph runs: " + "; ".join(f"{c} " + ", ".join(f"{x:.2f}" for x in rate[c]) for c in COMPRESSIONS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
