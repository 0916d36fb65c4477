"""Lockstep throughput of the node graph at 1 kHz: simulated seconds per wall second.

One process (three nodes, one EventsExecutor, ``saq_sweep.graph.run_graph``) and three
processes (the ``plant``, ``controller`` and ``sweep`` console scripts), beside the ideal
engine's rate (``saq_sweep.steady.steady_state``, simulated periods / wall time).

    FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/loopback.xml ROS_DOMAIN_ID=190 \
        .venv/bin/python benchmarks/bench_graph.py [--windows 20] [--no-three]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--omega", type=float, default=30.0)
    ap.add_argument("--windows", type=int, default=20, help="excitation periods simulated")
    ap.add_argument("--law", default="passive")
    ap.add_argument("--no-three", action="store_true")
    a = ap.parse_args()
    from saq_controller.laws import LawSettings, make_law
    from saq_plant.params import preset
    from saq_sweep.graph import run_graph
    from saq_sweep.steady import steady_state

    p = preset("chalasani")
    law = make_law(a.law, LawSettings(), omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    t0 = time.perf_counter()
    r = steady_state(p, law, a.omega, 0.01, newton=False, tol=0.0, max_periods=a.windows)
    ideal = r.periods * 2 * 3.141592653589793 / a.omega / (time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        # max_periods = windows and tol 0: exactly `windows` periods (not_converged is expected)
        from saq_sweep import node as sweep_node  # noqa: F401

        run = run_graph(p, law, [a.omega], 0.01, bag_dir=Path(tmp) / "bag", max_periods=a.windows, tol=1e-300)
        one = run.realtime_factor
        one_nobag = run_graph(p, law, [a.omega], 0.01, bag_dir=None, max_periods=a.windows, tol=1e-300).realtime_factor
        three = float("nan")
        if not a.no_three:
            bindir = Path(sys.executable).parent
            procs = [subprocess.Popen([str(bindir / "plant")], stderr=subprocess.DEVNULL),
                     subprocess.Popen([str(bindir / "controller"), "--ros-args", "-p", f"law:={a.law}"],
                                      stderr=subprocess.DEVNULL)]
            try:
                t0 = time.perf_counter()
                out = subprocess.run([str(bindir / "sweep"), "--ros-args", "-p", f"omegas:={a.omega}",
                                      "-p", f"max_periods:={a.windows}", "-p", "tol:=1e-12", "-p", "block:=1",
                                      "-p", f"bag_path:={tmp}/bag3"], capture_output=True, text=True, timeout=900)
                wall = time.perf_counter() - t0  # includes start-up and discovery (~1-2 s)
                sim = a.windows * int(-(-2 * 3.141592653589793 / a.omega // 0.001)) * 0.001
                three = sim / wall
            finally:
                for pr in procs:
                    pr.send_signal(2)
                for pr in procs:
                    pr.wait(timeout=30)
    print(f"law {a.law}, omega {a.omega} rad/s, {a.windows} periods, 1 kHz lockstep (sim s per wall s):")
    print(f"  ideal engine         {ideal:10.1f}")
    print(f"  graph, 1 process     {one:10.2f}   (without bag: {one_nobag:.2f})   target >= 10")
    print(f"  graph, 3 processes   {three:10.2f}   target >= 5")
    return 0


if __name__ == "__main__":
    sys.exit(main())
