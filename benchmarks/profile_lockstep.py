#!/usr/bin/env python3
"""Where a three-process lockstep period goes (issue 16): the plant's and the
controller's callback time per message and the time of each ``publish`` inside it,
beside the bare ping-pong's ``publish`` (``bench_graph.py``'s ceiling), all in one run.

The plant and controller run as their console scripts would (``saq_plant.node.main``,
``saq_controller.node.main``), each in a wrapper process that times, per message, the
lockstep callback (``PlantNode._on_cmd``, ``ControllerNode._on_meas``) and every
``rclpy`` ``Publisher.publish`` by topic, and prints the means when it is stopped.  The
sweep is the ``sweep`` console script, with or without a bag (``--bag``).  Printed:
sim s per wall s of the lockstep, the ping-pong's round trips per second and its
publish time, two null-work floors (``bench_graph.echo``: SAQ's two messages
forwarded unread, ``saq-bare``, and read and packed by the nodes' codec with no
physics and no law, ``saq-codec``), what 75 % of the ceiling leaves beyond the
null-work lockstep, the same plant and controller work without ROS in one process
(``PlantCore`` and ``ControllerCore`` alternating), and the table of means
(microseconds per call).

Nothing is changed in SAQ: the timing wraps the classes in the wrapper processes only.

    FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/shm_loopback.xml ROS_DOMAIN_ID=190 \\
        .venv/bin/python benchmarks/profile_lockstep.py [--law passive] [--omega 30] [--windows 100] [--bag]
            [--publish-every 10] [--pin] [--repeat 3]
    ... benchmarks/profile_lockstep.py --floors-only [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import sys
import tempfile
from pathlib import Path

WRAPPER = r"""
import atexit, json, sys, time
from rclpy.publisher import Publisher
role = sys.argv[1]
if role == "plant":
    from saq_plant.node import PlantNode as cls, main
    callback = "_on_cmd"
else:
    from saq_controller.node import ControllerNode as cls, main
    callback = "_on_meas"
stats = {}

def add(key, dt):
    s = stats.setdefault(key, [0.0, 0])
    s[0] += dt
    s[1] += 1

inner = getattr(cls, callback)

def timed_callback(self, raw):
    t0 = time.perf_counter()
    try:
        return inner(self, raw)
    finally:
        add(callback, time.perf_counter() - t0)

publish = Publisher.publish

def timed_publish(self, msg):
    t0 = time.perf_counter()
    try:
        return publish(self, msg)
    finally:
        add("publish " + self.topic_name, time.perf_counter() - t0)

setattr(cls, callback, timed_callback)  # before the node exists: its subscription binds this
Publisher.publish = timed_publish
atexit.register(lambda: print("# timing " + json.dumps({k: [v[0] / v[1] * 1e6, v[1]] for k, v in stats.items()}), flush=True))
sys.exit(main(sys.argv[2:]))
"""


def in_process_us(law: str, omega_rad_s: float, steps: int = 20000) -> tuple[float, float]:
    """(plant, controller) microseconds per control period when ``PlantCore`` and
    ``ControllerCore`` alternate in this process without ROS (decode and step; the law),
    after 2 000 warm-up periods: the work the callbacks do, on warm caches."""
    import time

    from saq_controller.node import ControllerConfig, ControllerCore
    from saq_plant.core import CommandDecoder, PlantConfig, PlantCore
    from saq_plant.model.engine import V1, V2, X1, X2

    plant = PlantCore(PlantConfig.from_values({}))
    controller = ControllerCore(ControllerConfig.from_values({"law": law}))
    decode = CommandDecoder(plant.config.damper_model, plant.config.failsafe_command())
    plant.start_segment(0, omega_rad_s, 0.01, 0.0, from_rest=True)

    def run(n: int) -> tuple[float, float]:
        tp = tc = 0.0
        for _ in range(n):
            y = plant.y
            t0 = time.perf_counter()
            data = controller.command(plant.stamp_ns, float(y[X1] - y[X2]), float(y[V1] - y[V2]), plant.last_acc,
                                      float(y[V1]), 0.0)
            t1 = time.perf_counter()
            cmd, switch = decode(data)
            plant.advance(cmd, switch=switch)
            t2 = time.perf_counter()
            tc, tp = tc + t1 - t0, tp + t2 - t1
        return tp / n * 1e6, tc / n * 1e6

    run(2000)
    return run(steps)


def floor_rounds(repeat: int, n: int = 5000) -> list[dict[str, float]]:
    """``repeat`` rounds of the ping-pong ceiling and the two null-work floors
    (``bench_graph.echo`` payloads), run one after the other in each round: round trips
    per second by payload, and the ping's publish time (s) as ``publish``."""
    import bench_graph

    rounds = []
    for _ in range(repeat):
        rate, publish_s = bench_graph.echo_ceiling(n, with_publish_time=True)
        rounds.append({"echo": rate, "publish": publish_s,
                       **{p: bench_graph.echo_ceiling(n, payload=p) for p in ("saq-bare", "saq-codec")}})
    return rounds


def print_floors(rounds: list[dict[str, float]], graph_period_us: float | None = None) -> None:
    """Print the floors against the ceiling, round by round (ratios within a round), and
    what 75 % of the median ceiling leaves beyond the median ``saq-codec`` round trip
    (and, with ``graph_period_us``, what the graph takes beyond it)."""
    for payload, what in (("saq-bare", "SAQ's measurement and command, unread"),
                          ("saq-codec", "the same read and packed by SAQ's codec, no physics, no law")):
        us = [1e6 / r[payload] for r in rounds]
        ratios = ", ".join(f"{r[payload] / r['echo']:.0%}" for r in rounds)
        print(f"  {payload + ':':<12} {statistics.median(us):.0f} us per round trip ({what}); "
              f"of the ceiling, by round: {ratios}")
    codec_us = statistics.median(1e6 / r["saq-codec"] for r in rounds)
    bare_us = statistics.median(1e6 / r["saq-bare"] for r in rounds)
    print(f"  the codec: {codec_us - bare_us:.0f} us per round trip in the lockstep (saq-codec - saq-bare), "
          f"{codec_warm_us():.1f} us per period in a warm timeit loop")
    at_target_us = statistics.median(1e6 / r["echo"] for r in rounds) / 0.75
    graph = "" if graph_period_us is None else f"; the graph takes {graph_period_us - codec_us:.0f} us"
    print(f"  75% of the ceiling is {at_target_us:.0f} us per period: {at_target_us - codec_us:.0f} us "
          f"beyond the null-work lockstep for the plant step, the law and the nodes' bookkeeping{graph}")


def codec_warm_us(n: int = 100000) -> float:
    """Microseconds per lockstep period of the nodes' codec alone in a warm ``timeit`` loop
    (best of 5): read and pack one measurement and one command, as ``saq-codec`` does."""
    import timeit

    from saq_plant.shared.cdr import read_float64_array, read_joint_state_position
    from saq_plant.shared.ros_support import command_layout, measurement_layout

    lay_meas, lay_cmd = measurement_layout(), command_layout(4)
    channels = (1e-3, 2e-4, -3e-2, 0.4, 5e-2, 0.0)
    meas, cmd = lay_meas.pack(123_000_000, channels), lay_cmd.pack((2.0, 1000.0, 0.0, 123_000_000.0))

    def period() -> None:
        read_joint_state_position(meas)
        lay_cmd.pack((2.0, 1000.0, 0.0, 123_000_000.0))
        read_float64_array(cmd)
        lay_meas.pack(124_000_000, channels)

    return min(timeit.repeat(period, number=n, repeat=5)) / n * 1e6


def _timing(text: str) -> dict[str, list[float]]:
    m = re.search(r"^# timing (.*)$", text, re.M)
    return json.loads(m.group(1)) if m else {}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--law", default="passive")
    ap.add_argument("--omega", type=float, default=30.0)
    ap.add_argument("--windows", type=int, default=100, help="excitation periods simulated")
    ap.add_argument("--bag", action="store_true", help="the sweep records a bag (it then receives the lockstep pair)")
    ap.add_argument("--publish-every", type=int, default=10,
                    help="the plant's publish_every (state topics every N periods; default 10, the plant's)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="rounds of the ping-pong and the two null-work floors, one after the other (medians printed)")
    ap.add_argument("--floors-only", action="store_true",
                    help="only the ping-pong and the null-work floors (no graph, no in-process step)")
    ap.add_argument("--pin", action="store_true",
                    help="pin the plant to CPU 0, the controller to CPU 1 and the sweep to CPU 0 (taskset)")
    a = ap.parse_args()
    if a.repeat < 1:
        raise SystemExit(f"profile_lockstep: error: --repeat must be >= 1 (got {a.repeat})")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_graph

    if a.floors_only:
        rounds = floor_rounds(a.repeat)
        print(f"profile {os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '(default)')}; ping-pong by round: "
              + ", ".join(f"{1e6 / r['echo']:.0f}" for r in rounds) + " us per round trip")
        print_floors(rounds)
        return 0

    pin = {"plant": ["taskset", "-c", "0"], "controller": ["taskset", "-c", "1"], "sweep": ["taskset", "-c", "0"]}
    pin = pin if a.pin else {r: [] for r in pin}
    nodes = {"plant": [*pin["plant"], sys.executable, "-c", WRAPPER, "plant", "--ros-args",
                       "-p", f"publish_every:={a.publish_every}"],
             "controller": [*pin["controller"], sys.executable, "-c", WRAPPER, "controller", "--ros-args",
                            "-p", f"law:={a.law}"]}
    with tempfile.TemporaryDirectory() as tmp:
        sweep = [*pin["sweep"], *bench_graph.sweep_command(a, Path(tmp) / "bag" if a.bag else None)]
        rate, _startup, logs = bench_graph.run_lockstep(nodes, sweep, Path(tmp))
        if math.isnan(rate):
            raise SystemExit("profile_lockstep: error: the sweep did not report its lockstep")
        timing = {r: _timing(logs[r].read_text()) for r in logs}
    rounds = floor_rounds(a.repeat)
    ceiling = statistics.median(r["echo"] for r in rounds)
    ping_publish_s = statistics.median(r["publish"] for r in rounds)
    print(f"law {a.law}, {a.omega:g} rad/s, {a.windows} periods, 1 kHz lockstep, bag {'yes' if a.bag else 'no'}, "
          f"publish_every {a.publish_every}, "
          f"{'pinned' if a.pin else 'not pinned'}; "
          f"profile {os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', '(default)')}")
    print(f"  3 processes: {rate:.2f} sim s / wall s = {1e3 / rate:.0f} us per period")
    print(f"  ping-pong:   {ceiling / 1e3:.2f} x 10^3 round trips/s = {1e6 / ceiling:.0f} us per round trip; "
          f"its publish {ping_publish_s * 1e6:.0f} us; 3 processes / ceiling {rate / (ceiling / 1e3):.0%}"
          + (f" (medians of {a.repeat} rounds)" if a.repeat > 1 else ""))
    print_floors(rounds, graph_period_us=1e3 / rate)
    plant_us, controller_us = in_process_us(a.law, a.omega)
    print(f"  without ROS, one process: plant step {plant_us:.1f} us, controller law {controller_us:.1f} us per period")
    print("| process | what | us per call | calls |")
    print("|---|---|---|---|")
    for role, stats in timing.items():
        for key, (us, n) in sorted(stats.items()):
            print(f"| {role} | {key} | {us:.1f} | {n} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
