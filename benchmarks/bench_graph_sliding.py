"""Issue 14, must-show 4 (graph half): the node graph against type 2's Filippov numbers
where type 2 slides on x1' = 0, by control rate.

The ideal engine integrates the sliding exactly (its equivalent force keeps x1' = 0,
``steady.SteadyState.sliding_fraction``).  A sampled on-off controller can only switch
the damper on and off at its control instants, so about x1' = 0 it chatters: the graph's
windows never repeat and its steady test (``saq_sweep.analysis.windows``) reports
``not_converged`` there.  This benchmark therefore compares the graph's *envelope* --
the largest per-period maximum of |x1''|, |x1 - x2|, |x2 - x3| (the plant's continuous
``/saq/period_peaks``, read back from the run's bag) over the last ``--last`` windows,
divided by A w -- with the ideal engine's T_acc, T_susp, T_tire, and prints the spread
of those windows ((max - min) / max: how much the chatter moves the peaks).

Each frequency runs ``--min-s`` simulated seconds and at least ``--windows`` periods
(no steady-state exit); the plant, controller and sweep nodes are in lockstep in one
process (``saq_sweep.nodes.graph.run_graph``), default options otherwise.

    FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/config/dds/shm_loopback.xml ROS_DOMAIN_ID=<id> \\
        .venv/bin/python benchmarks/bench_graph_sliding.py [--omegas 15,40,90] [--rates 250,1000,4000]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from saq_controller.laws import LawChoice
from saq_plant.model.params import preset
from saq_plant.model.steady import steady_state
from saq_sweep.nodes.graph import GraphOptions, run_graph
from saq_sweep.analysis.bagdata import build_series, read_bags
from saq_sweep.analysis.mapping import TopicMapping

_PEAKS = ("pp_acc", "pp_z", "pp_tire")


def envelopes(bag: Path, last: int) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per segment (frequency index): (T envelope over its last ``last`` windows,
    spread of those windows), from the bag's ``/saq/period_peaks``."""
    series, _, _ = build_series(read_bags([bag], TopicMapping.saq_default(), None)["data"])
    idx = series["pp_index"].v
    out = {}
    for i in np.unique(idx):
        sel = np.flatnonzero(idx == i)[-last:]
        vin = series["pp_amplitude"].v[sel[0]] * series["pp_omega"].v[sel[0]]
        vals = np.array([series[k].v[sel] for k in _PEAKS])  # (3, last)
        hi = vals.max(axis=1)
        out[int(i)] = (hi / vin, (hi - vals.min(axis=1)) / hi)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--law", default="type2")
    ap.add_argument("--omegas", default="15,40,90")
    ap.add_argument("--rates", default="250,1000,4000")
    ap.add_argument("--windows", type=int, default=60, help="periods per frequency at least")
    ap.add_argument("--min-s", dest="min_s", type=float, default=20.0, help="simulated s per frequency at least")
    ap.add_argument("--last", type=int, default=10, help="windows the envelope is taken over")
    a = ap.parse_args(argv)
    p = preset("chalasani")
    law = LawChoice.of(a.law)
    omegas = [float(w) for w in a.omegas.split(",")]
    rates = [float(r) for r in a.rates.split(",")]
    ideal = [steady_state(p, law.build(p), w, 0.01) for w in omegas]
    env = {}
    for rate in rates:
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            # tol 0 and block_tol 1e-12: no window or block pair passes, so every frequency runs its budget
            run_graph(p, law, omegas, 0.01, bag_dir=Path(tmp) / "bag", options=GraphOptions(
                control_rate_hz=rate, max_periods=a.windows, min_segment_s=a.min_s, tol=0.0, block_tol=1e-12))
            env[rate] = envelopes(Path(tmp) / "bag", a.last)
        print(f"# {rate:g} Hz: wall {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    print(f"| ω (rad/s) | ideal: status, sliding share, T_acc, T_susp, T_tire | "
          + " | ".join(f"{r:g} Hz: graph envelope − ideal (%), window spread (%)" for r in rates) + " |")
    print("|---|---|" + "---|" * len(rates))
    for i, (w, r) in enumerate(zip(omegas, ideal)):
        cells = []
        for rate in rates:
            T, spread = env[rate][i]
            if r.converged:
                d = [100.0 * (t / v - 1.0) for t, v in zip(T, (r.T_acc, r.T_susp, r.T_tire))]
                cells.append(", ".join(f"{x:+.2f}" for x in d) + " (" + ", ".join(f"{100 * s:.1f}" for s in spread) + ")")
            else:
                cells.append("ideal not converged")
        ref = (f"{r.status}, {r.sliding_fraction:.1%}, {r.T_acc:.4g}, {r.T_susp:.4g}, {r.T_tire:.4g}"
               if r.converged else r.status)
        print(f"| {w:g} | {ref} | " + " | ".join(cells) + " |", flush=True)
    return 0 if all(math.isfinite(r.T_acc) for r in ideal) else 1


if __name__ == "__main__":
    sys.exit(main())
