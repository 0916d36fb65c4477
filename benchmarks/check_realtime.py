"""Must-show 6 of issue 15: ``real_time_factor:=1.0`` -- sim time tracks wall time, late
periods reported, idle CPU measured.

Starts the three node processes (console scripts: plant with ``real_time_factor``,
controller, sweep) on one frequency that cannot become steady (``tol`` 0) and ends
after ``min_segment_s`` = ``--seconds`` + 5 s of sim time (this listener joins after
discovery: at least ``--seconds`` of it are observed), and listens itself (one more rclpy
node in this process) to ``/clock`` and ``/diagnostics``:

* drift: sim seconds over wall seconds between the first and the last ``/clock``
  received (wall = this process's monotonic clock at reception), as a percentage
  off the target factor;
* the plant's own report (``saq_plant.pacing.DIAGNOSTIC_KEYS``), the last one: late
  periods, worst lateness, its measured factor;
* CPU of plant and controller, % of one core (``/proc/<pid>/stat`` utime + stime over
  the interval): during the paced run, and *idle* -- after the sweep has ended, plant and controller
  still up with no schedule -- over ``--idle-seconds``.

``--idle-only --bin <other venv>/bin`` measures only the idle phase (plant and
controller, no sweep ever started) for another install, e.g. the main branch's
(before: the lockstep free-ran without a schedule).

    export ROS_DOMAIN_ID=231
    .venv/bin/python benchmarks/check_realtime.py [--seconds 60 --idle-seconds 20 --factor 1.0]

Exit status 0 when |drift| < 1 % and both idle nodes use < 5 % of a core.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from saq_sweep.dds import ensure_loopback_dds


def _cpu_s(pid: int) -> float:
    """utime + stime of ``pid`` in seconds (proc(5): fields 14 and 15)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class _CpuMeter:
    def __init__(self, procs: dict[str, subprocess.Popen]) -> None:
        self.procs = procs
        self.t0 = time.monotonic()
        self.c0 = {n: _cpu_s(p.pid) for n, p in procs.items()}

    def percent(self) -> dict[str, float]:
        dt = time.monotonic() - self.t0
        return {n: 100.0 * (_cpu_s(p.pid) - self.c0[n]) / dt for n, p in self.procs.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factor", type=float, default=1.0, help="the plant's real_time_factor")
    ap.add_argument("--seconds", type=float, default=60.0, help="sim seconds of the paced run")
    ap.add_argument("--idle-seconds", type=float, default=20.0)
    ap.add_argument("--omega", type=float, default=8.16, help="the sweep's one frequency (rad/s)")
    ap.add_argument("--law", default="type4")
    ap.add_argument("--bin", type=Path, default=Path(sys.executable).parent, help="where plant/controller/sweep are")
    ap.add_argument("--idle-only", action="store_true", help="only the idle phase (plant + controller, no sweep)")
    a = ap.parse_args(argv)

    ensure_loopback_dds()
    os.environ.setdefault("ROS_DOMAIN_ID", "231")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    work = Path(tempfile.mkdtemp(prefix="saq_rt_"))
    logs = {n: open(work / f"{n}.log", "w") for n in ("plant", "controller", "sweep")}
    plant_args = [] if a.idle_only else ["--ros-args", "-p", f"real_time_factor:={a.factor}"]
    procs = {
        "plant": subprocess.Popen([str(a.bin / "plant"), *plant_args], stdout=logs["plant"],
                                  stderr=subprocess.STDOUT, env=env),
        "controller": subprocess.Popen([str(a.bin / "controller"), "--ros-args", "-p", f"law:={a.law}"],
                                       stdout=logs["controller"], stderr=subprocess.STDOUT, env=env),
    }
    print(f"# domain {os.environ['ROS_DOMAIN_ID']}, bin {a.bin}, logs in {work}")
    status = 0
    try:
        if a.idle_only:
            time.sleep(5.0)  # start-up and discovery (not measured)
        else:
            status = _paced_run(a, procs, logs["sweep"], env)
        meter = _CpuMeter(procs)
        time.sleep(a.idle_seconds)  # the measurement interval itself
        idle = meter.percent()
        for n, pct in idle.items():
            print(f"idle_cpu_{n}_percent_of_a_core = {pct:.2f}")
        if any(p >= 5.0 for p in idle.values()):
            status = 1
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        for p in procs.values():
            p.wait(timeout=30)
        for f in logs.values():
            f.close()
    return status


def _paced_run(a: argparse.Namespace, procs: dict[str, subprocess.Popen], sweep_log, env) -> int:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    from saq_plant.pacing import DIAGNOSTIC_NAME
    from saq_plant.shared.protocol import TOPIC_CLOCK, TOPIC_DIAGNOSTICS

    ctx = Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("saq_check_realtime", context=ctx)
    clock: list[tuple[float, float]] = []  # (monotonic s at reception, sim s)
    diags: list[dict[str, float]] = []

    def on_clock(m: Clock) -> None:
        clock.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9))

    def on_diag(m: DiagnosticArray) -> None:
        for st in m.status:
            if st.name == DIAGNOSTIC_NAME:
                diags.append({kv.key: float(kv.value) for kv in st.values})

    node.create_subscription(Clock, TOPIC_CLOCK, on_clock, 100)
    node.create_subscription(DiagnosticArray, TOPIC_DIAGNOSTICS, on_diag, 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    sweep = subprocess.Popen(
        [str(a.bin / "sweep"), "--ros-args", "-p", f"omegas:={a.omega}", "-p", "max_periods:=2",
         "-p", f"min_segment_s:={a.seconds + 5.0}", "-p", "tol:=0.0", "-p", "block_tol:=1e-12"],
        stdout=sweep_log, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + 60.0
        while not any(s > 0.0 for _, s in clock) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        if not clock:
            print("no /clock received: the graph did not start")
            return 1
        meter = _CpuMeter(procs)  # (the sweep exits at the end: its /proc entry goes)
        deadline = time.monotonic() + a.seconds / a.factor * 3 + 60.0
        while sweep.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        run_cpu = meter.percent()
        t_end = time.monotonic() + 2.0  # the last report after the end
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.1)
    finally:
        if sweep.poll() is None:
            sweep.send_signal(2)
            sweep.wait(timeout=30)
        ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    moving = [(w, s) for w, s in clock if s > 0.0]
    (w0, s0), (w1, s1) = moving[0], moving[-1]
    measured = (s1 - s0) / (w1 - w0)
    drift = 100.0 * (measured / a.factor - 1.0)
    print(f"real_time_factor = {a.factor:g}")
    print(f"sim_s = {s1 - s0:.3f}  wall_s = {w1 - w0:.3f}  (/clock at this process)")
    print(f"drift_percent = {drift:+.3f}")
    if diags:
        d = diags[-1]
        print(f"plant_released_periods = {d['released_periods']:.0f}")
        print(f"plant_late_periods = {d['late_periods']:.0f}")
        print(f"plant_worst_lateness_ms = {d['worst_lateness_s'] * 1e3:.3f}")
        print(f"plant_measured_factor = {d['measured_factor']:.5f}")
        print(f"diagnostics_reports = {len(diags)}")
    else:
        print("no pacing report on /diagnostics")
    for n, pct in run_cpu.items():
        print(f"run_cpu_{n}_percent_of_a_core = {pct:.2f}")
    return 0 if abs(drift) < 1.0 and diags else 1


if __name__ == "__main__":
    sys.exit(main())
