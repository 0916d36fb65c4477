"""Node-graph benchmarks: lockstep throughput and accuracy against the ideal engine.

Throughput (default): simulated seconds per wall second in lockstep at 1 kHz, one
process (three nodes, one EventsExecutor, ``saq_sweep.nodes.graph.run_graph``) and three
processes (the ``plant``, ``controller`` and ``sweep`` console scripts), beside the
ideal engine's rate (``saq_plant.model.steady.steady_state``: integrated periods / wall time).
Wall time runs from the first lockstep step (one process) or the first window report
(three processes) to the end: DDS discovery (~0.5-2 s) is excluded and printed.

A bare two-process rclpy ping-pong (same transport, QoS, executor and message, no
work) is printed beside the three-process rate: its round trips per second bound any
multi-process lockstep at 1 kHz on the machine.
The transport is the profile's (``FASTRTPS_DEFAULT_PROFILES_FILE``): run it once with
``config/dds/shm_loopback.xml`` (shared memory, SAQ's default) and once with
``config/dds/loopback.xml`` (UDP only) for the README's table of both.

Accuracy (``--table``): the graph's transmissibilities vs the ideal engine's per law,
frequency and control rate (no actuator delay), with both statuses.

    FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/shm_loopback.xml ROS_DOMAIN_ID=190 \\
        .venv/bin/python benchmarks/bench_graph.py [--windows 100] [--repeat 3] [--no-three] [--publish-every 10]
    ... benchmarks/bench_graph.py --table [--rates 250,1000,4000] [--laws passive,type1,...]
        [--switch-timing predicted|sampled] [--v1-source state|accelerometer] [--block-spread 1.0]
"""
from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _law(name: str):
    """The law with its default gains, as the graph takes it (``.build`` for the ideal engine)."""
    from saq_controller.laws import LawChoice

    return LawChoice.of(name)


def throughput(a: argparse.Namespace) -> int:
    """Each case ``--repeat`` times, interleaved (the machine's speed drifts between
    runs); the best run is the least disturbed estimate, the range shows the noise."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    law = _law(a.law)
    ideal_law = law.build(p)
    # tol 0, block > windows and no minimum segment time: exactly `windows`
    # periods (not_converged expected)
    kw = dict(options=GraphOptions(max_periods=a.windows, min_segment_s=0.0, tol=0.0, block=a.windows + 1,
                                   publish_every=a.publish_every))
    runs: dict[str, list[float]] = {k: [] for k in ("ideal", "one", "one_nobag", "three", "ceiling")}
    startup = three_start = math.nan
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        r = steady_state(p, ideal_law, a.omega, 0.01, newton=False, tol=0.0, max_periods=a.windows)
        runs["ideal"].append(r.periods * 2 * math.pi / a.omega / (time.perf_counter() - t0))
        with tempfile.TemporaryDirectory() as tmp:
            run = run_graph(p, law, [a.omega], 0.01, bag_dir=Path(tmp) / "bag", **kw)
            runs["one"].append(run.realtime_factor)
            startup = run.startup_s
            runs["one_nobag"].append(run_graph(p, law, [a.omega], 0.01, bag_dir=None, **kw).realtime_factor)
            if not a.no_three:
                three, three_start = three_processes(a, Path(tmp))
                runs["three"].append(three)
                runs["ceiling"].append(echo_ceiling() / 1000.0)

    def cell(key: str, fmt: str = ".2f") -> str:
        v = [x for x in runs[key] if math.isfinite(x)]
        if not v:
            return f"{'nan':>10}"
        return f"{max(v):10{fmt}}   (runs {', '.join(format(x, fmt) for x in runs[key])})"

    load = os.getloadavg()
    print(f"law {a.law}, omega {a.omega} rad/s, {a.windows} periods, 1 kHz lockstep, publish_every "
          f"{a.publish_every} (sim s per wall s, best of {a.repeat}); load {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f}, {os.cpu_count()} CPUs:")
    print(f"  ideal engine         {cell('ideal', '.0f')}")
    print(f"  graph, 1 process     {cell('one')}   target >= 10; start-up {startup:.2f} s")
    print(f"  1 process, no bag    {cell('one_nobag')}")
    if not a.no_three:
        print(f"  graph, 3 processes   {cell('three')}   target >= 5; start-up + first window {three_start:.2f} s")
        print(f"  ceiling, 2 processes {cell('ceiling')}   bare rclpy ping-pong (x 1000 round trips/s), no physics, "
              "law or recorder: the most any multi-process lockstep at 1 kHz can reach here")
    from results import write_results
    from saq_plant.shared.protocol import CONTROL_RATE_HZ

    labels = {"ideal": "ideal engine, periods' sim s per wall s", "one": "graph, 1 process, bag recorded",
              "one_nobag": "graph, 1 process, no bag", "three": "graph, 3 processes, bag recorded",
              "ceiling": "ceiling: bare 2-process rclpy ping-pong, 10^3 round trips/s"}
    cases = [{"case": labels[k], "best": round(max(v), 3), "runs": [round(x, 3) for x in v]}
             for k, v in runs.items() if [x for x in v if math.isfinite(x)]]
    profile = Path(os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")).name or None
    write_results("bench_graph", {"law": a.law, "omega_rad_s": a.omega, "windows": a.windows,
                                  "control_rate_hz": CONTROL_RATE_HZ,
                                  "publish_every": a.publish_every, "repeat": a.repeat, "dds_profile": profile,
                                  "sim_s_per_wall_s": cases, "one_process_startup_s": round(startup, 3)},
                  script=__file__)
    return 0


def sweep_command(a: argparse.Namespace, bag_dir: Path | None) -> list[str]:
    """The ``sweep`` console script for ``a.windows`` periods at ``a.omega`` (no steady
    exit), recording a bag in ``bag_dir`` (None: no bag)."""
    cmd = [str(Path(sys.executable).parent / "sweep"), "--ros-args", "-p", f"omegas:={a.omega}",
           "-p", f"max_periods:={a.windows}", "-p", "min_segment_s:=0.0", "-p", "tol:=1e-12",
           "-p", f"block:={a.windows + 1}"]
    return cmd + (["-p", f"bag_path:={bag_dir}"] if bag_dir is not None else [])


def run_lockstep(nodes: dict[str, list[str]], sweep: list[str], tmp: Path) -> tuple[float, float, dict[str, Path]]:
    """Start the ``nodes`` (name -> command line; output to ``tmp/<name>.log``), run the
    ``sweep`` command to its end, stop the nodes (SIGINT; killed after 30 s, their last
    lines printed).  Returns (sim s per wall s of the lockstep, start-up s, the logs);
    nan, nan when the sweep did not report its lockstep."""
    logs = {name: tmp / f"{name}.log" for name in nodes}
    files = {name: open(path, "w") for name, path in logs.items()}
    procs = {name: subprocess.Popen(cmd, stdout=files[name], stderr=subprocess.STDOUT) for name, cmd in nodes.items()}
    try:
        t0 = time.perf_counter()
        out = subprocess.run(sweep, capture_output=True, text=True, timeout=900)
        total = time.perf_counter() - t0
    finally:
        for pr in procs.values():
            pr.send_signal(2)
        for name, pr in procs.items():
            try:
                pr.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pr.kill()
                pr.wait(timeout=10)
                files[name].close()
                tail = logs[name].read_text(errors="replace").splitlines()[-5:]
                print(f"# {name} ignored SIGINT for 30 s and was killed; its last lines:", *tail, sep="\n", file=sys.stderr)
        for f in files.values():
            f.close()
    m = re.search(r"# lockstep sim_s=([0-9.]+) wall_s=([0-9.]+)", out.stdout)
    if m and float(m.group(2)) > 0:
        return float(m.group(1)) / float(m.group(2)), total - float(m.group(2)), logs
    return math.nan, math.nan, logs


def three_processes(a: argparse.Namespace, tmp: Path) -> tuple[float, float]:
    """(sim s per wall s, start-up s) of the plant, controller and sweep console scripts."""
    bindir = Path(sys.executable).parent
    nodes = {"plant": [str(bindir / "plant"), "--ros-args", "-p", f"publish_every:={a.publish_every}"],
             "controller": [str(bindir / "controller"), "--ros-args", "-p", f"law:={a.law}"]}
    rate, startup, _logs = run_lockstep(nodes, sweep_command(a, tmp / "bag3"), tmp)
    return rate, startup


#: ``echo`` payloads: the bare ping-pong, and two null-work lockstep floors with SAQ's messages.
ECHO_PAYLOADS = ("echo", "saq-bare", "saq-codec")


def echo(role: str, n: int, payload: str = "echo") -> int:
    """Bare lockstep ceiling: a two-process rclpy ping-pong with nothing else to do.

    The same transport, QoS, EventsExecutor and raw subscriptions as the
    plant/controller exchange, but no physics, no law, no recorder: ``n`` round trips
    per wall second is the most lockstep periods per second any three-process graph
    can reach here, i.e. the real-time-factor ceiling at 1 kHz is n_per_s / 1000.

    ``payload`` (issue 16's floors under the graph, ``profile_lockstep.py``):

    * ``echo``: a 4-double Float64MultiArray forwarded both ways unread (the ceiling);
    * ``saq-bare``: the ping sends the plant's ``/saq/measurements`` JointState (six
      named channels, ``saq_plant.shared.protocol``) and the pong the controller's 4-value
      ``/saq/damper_cmd``, both pre-packed and unread: the cost of SAQ's message types;
    * ``saq-codec``: as ``saq-bare``, but each side reads what it receives and packs
      what it sends with the nodes' codec (``saq_plant.shared.cdr``: the pong reads the
      measurement's stamp and channels and answers its stamp; the ping checks the
      answer's ``seq`` and packs the next stamp): the lockstep with zero physics and
      zero law, the floor of any plant step and law behind SAQ's messages.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.serialization import serialize_message
    from rclpy.task import Future
    from saq_plant.shared.cdr import read_float64_array, read_joint_state_position
    from saq_plant.shared.ros_support import command_layout, lockstep_qos, measurement_layout
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = Node(f"saq_bench_{role}")
    q = lockstep_qos()
    out_topic, in_topic = ("/saq_bench/ping", "/saq_bench/pong") if role == "ping" else ("/saq_bench/pong", "/saq_bench/ping")
    saq = payload != "echo"
    ping_type = JointState if saq else Float64MultiArray  # what the ping (the plant's side) sends
    lay_meas, lay_cmd = measurement_layout(), command_layout(4)  # the nodes' own templates
    channels = (1e-3, 2e-4, -3e-2, 0.4, 5e-2, 0.0)
    period_ns = 1_000_000
    first = (lay_meas.pack(0, channels) if saq else
             serialize_message(Float64MultiArray(data=[1.0, 2.0, 3.0, 4.0])))
    pub = node.create_publisher(ping_type if role == "ping" else Float64MultiArray, out_topic, q)
    done = Future()
    count = [0, 0.0, 0.0]  # messages, start of the timed round trips, time inside publish
    warm = 50
    answer = lay_cmd.pack((2.0, 1000.0, 0.0, 0.0)) if saq else first

    def reply(raw: bytes) -> bytes:
        """The pong's answer (the controller's side)."""
        if payload == "saq-codec":
            stamp, p = read_joint_state_position(raw)  # as saq_controller.node
            return lay_cmd.pack((2.0, 1000.0 + p[2], 0.0, float(stamp)))
        return answer

    def next_ping(raw: bytes, k: int) -> bytes | None:
        """The ping's next message (the plant's side); None: not the answer awaited."""
        if payload == "saq-codec":
            if int(read_float64_array(raw)[3]) != (k - 1) * period_ns:  # as saq_plant.node
                return None
            return lay_meas.pack(k * period_ns, channels)
        return first

    def on_msg(raw: bytes) -> None:
        if role == "pong":
            pub.publish(reply(raw) if saq else raw)
            return
        out = next_ping(raw, count[0] + 1) if saq else raw
        if out is None:
            return
        count[0] += 1
        if count[0] == warm:
            count[1] = time.perf_counter()
        if count[0] == warm + n:
            dt = time.perf_counter() - count[1]
            print(f"# echo round_trips={n} wall_s={dt:.6f} publish_s={count[2] / n:.9f}", flush=True)
            done.set_result(True)
            return
        t0 = time.perf_counter()
        pub.publish(out)
        if count[0] > warm:
            count[2] += time.perf_counter() - t0

    node.create_subscription(Float64MultiArray if role == "ping" else ping_type, in_topic, on_msg, q, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        if role == "ping":
            deadline = time.monotonic() + 30.0
            while (pub.get_subscription_count() == 0 or node.count_publishers(in_topic) == 0) and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            executor.spin_once(timeout_sec=0.5)  # let the match settle both ways
            pub.publish(first)
        deadline = time.monotonic() + 120.0  # the pong runs until SIGINT (or this)
        while not done.done() and time.monotonic() < deadline and rclpy.ok():
            executor.spin_until_future_complete(done, timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def echo_ceiling(n: int = 5000, *, with_publish_time: bool = False,
                 payload: str = "echo") -> float | tuple[float, float]:
    """Round trips per second of :func:`echo` (with ``payload``) between two fresh
    processes (nan on failure); ``with_publish_time``: also the ping's mean time inside
    ``publish`` (s)."""
    me = [sys.executable, os.path.abspath(__file__)]
    pong = subprocess.Popen(me + ["--echo", "pong", "--echo-payload", payload],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        out = subprocess.run(me + ["--echo", "ping", "--echo-n", str(n), "--echo-payload", payload],
                             capture_output=True, text=True, timeout=180)
    finally:
        pong.send_signal(2)
        try:
            pong.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pong.kill()
    m = re.search(r"# echo round_trips=(\d+) wall_s=([0-9.]+) publish_s=([0-9.]+)", out.stdout)
    rate = int(m.group(1)) / float(m.group(2)) if m else math.nan
    if with_publish_time:
        return rate, float(m.group(3)) if m else math.nan
    return rate


def accuracy_table(a: argparse.Namespace) -> int:
    """Graph vs ideal, per law and control rate (markdown table on stdout)."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    omegas = [float(w) for w in a.omegas.split(",")]
    rates = [float(r) for r in a.rates.split(",")]
    table: list[dict] = []
    print(f"| law | omega (rad/s) | ideal status | ideal T_acc | " +
          " | ".join(f"{r:g} Hz: status, dT_acc, dT_susp, dT_tire" for r in rates) + " |")
    print("|---|---|---|---|" + "---|" * len(rates))
    for name in a.laws.split(","):
        law = _law(name)
        ideal_law = law.build(p)
        ideal = [steady_state(p, ideal_law, w, 0.01) for w in omegas]
        runs = {}
        for rate in rates:
            t0 = time.perf_counter()
            runs[rate] = run_graph(p, law, omegas, 0.01, options=GraphOptions(
                control_rate_hz=rate, max_periods=a.max_periods, switch_timing=a.switch_timing,
                v1_source=a.v1_source, block_spread=a.block_spread))
            print(f"# {name} {rate:g} Hz: wall {time.perf_counter() - t0:.1f} s, rtf {runs[rate].realtime_factor:.2f}",
                  file=sys.stderr, flush=True)
        for i, w in enumerate(omegas):
            id_ = ideal[i]
            cells = []
            for rate in rates:
                g = runs[rate].results[i]
                if g.converged and id_.converged:
                    d = [100 * (gv / iv - 1) for gv, iv in ((g.T_acc, id_.T_acc), (g.T_susp, id_.T_susp),
                                                             (g.T_tire, id_.T_tire))]
                    cells.append(f"{g.status} ({g.periods}), {d[0]:+.3f} %, {d[1]:+.3f} %, {d[2]:+.3f} %")
                else:
                    cells.append(f"{g.status} ({g.periods})")
            slide = f" (sliding {id_.sliding_fraction:.1%})" if id_.sliding_fraction > 0.0 else ""
            print(f"| {name} | {w:g} | {id_.status}{slide} | {id_.T_acc:.5g} | " + " | ".join(cells) + " |", flush=True)
            table.append({"law": name, "omega_rad_s": w, "ideal": f"{id_.status}{slide}, T_acc {id_.T_acc:.5g}",
                          **{f"{r:g} Hz: status (periods), dT_acc, dT_susp, dT_tire": c for r, c in zip(rates, cells)}})
    print(f"load {os.getloadavg()[0]:.2f}", file=sys.stderr)
    from results import write_results
    write_results("bench_graph_table", {"preset": "chalasani", "amplitude_m": 0.01, "rates_hz": rates,
                                        "switch_timing": a.switch_timing, "v1_source": a.v1_source,
                                        "block_spread": a.block_spread, "graph minus ideal, %": table},
                  script=__file__)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--omega", type=float, default=30.0)
    ap.add_argument("--windows", type=int, default=100, help="excitation periods simulated")
    ap.add_argument("--law", default="passive")
    ap.add_argument("--publish-every", type=int, default=10)
    ap.add_argument("--no-three", action="store_true")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each throughput case (best and all printed)")
    ap.add_argument("--table", action="store_true", help="graph vs ideal per law and control rate")
    ap.add_argument("--laws", default=None, help="comma-separated (default: every law of the registry)")
    ap.add_argument("--omegas", default="8.16,30")
    ap.add_argument("--rates", default="250,1000,4000")
    ap.add_argument("--max-periods", type=int, default=400)
    ap.add_argument("--switch-timing", choices=("predicted", "sampled"), default=None,
                    help="--table: the controller's switch timing (default: the graph's default, predicted)")
    ap.add_argument("--v1-source", choices=("state", "accelerometer"), default=None,
                    help="--table: where the controller's x1' comes from (default: state)")
    ap.add_argument("--block-spread", dest="block_spread", type=float, default=None,
                    help="--table: the sweep's block_spread (default: the graph's; 1.0 takes a sampled on-off "
                         "law's chatter about its sliding surface as steady once the block maxima stop changing)")
    ap.add_argument("--echo", choices=("ping", "pong"), help=argparse.SUPPRESS)  # echo_ceiling's processes
    ap.add_argument("--echo-n", type=int, default=5000, help=argparse.SUPPRESS)
    ap.add_argument("--echo-payload", choices=ECHO_PAYLOADS, default="echo", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.echo:
        return echo(a.echo, a.echo_n, a.echo_payload)
    if a.laws is None:
        from saq_controller.laws import LAWS

        a.laws = ",".join(LAWS)
    return accuracy_table(a) if a.table else throughput(a)


if __name__ == "__main__":
    sys.exit(main())
