"""Issue 30: how long a fresh ``ros2`` command needs to discover SAQ's nodes.

``ros2 param get`` and ``ros2 topic echo`` without a running daemon (``--no-daemon``,
or the daemon's own first seconds) create a node, spin ``--spin-time`` seconds (ros2cli
jazzy ``ros2cli.node.direct.DirectNode``: default 0.5 s) and then ask the graph; what
has not been discovered by then is "Node not found" or "does not appear to be
published yet".  This starts the plant (paced at real time: its ``/diagnostics``
exists only then) and controller node processes (the ``ros2 run`` launchers, SAQ's
loopback Fast DDS profile), waits until they are discoverable, and
then ``--probes`` times starts a fresh process that does what ``DirectNode`` does --
``rclpy.init``, one node, spin -- and records, from the moment its node exists, when it
first sees:

* the node ``/saq_plant`` (``ros2 node list``, the first check of ``ros2 param get``);
* the service ``/saq_plant/get_parameters`` (what ``ros2 param get`` then calls);
* a publisher of ``/diagnostics`` and of ``/saq/joint_states`` (``ros2 topic echo``).

    ROOT=$PWD source scripts/ros_env.sh
    .venv/bin/python benchmarks/check_discovery.py [--probes 10]

Writes ``benchmarks/results/check_discovery.json``: per item the median and the worst
time, and the spin time that covers the worst case twice over (rounded up to 0.5 s),
which the docs recommend (``docs/ros-interface.md``).  Exit status 0 when every probe saw
everything within ``--limit`` s.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from signal_stress import node_env, ros2_run, stop_processes  # noqa: E402  (tests/ is not a package)

ITEMS = ("node /saq_plant", "service /saq_plant/get_parameters", "publisher /diagnostics",
         "publisher /saq/joint_states")

# The probe: a fresh process doing what ros2cli's DirectNode does, polling its graph.
_PROBE = r"""
import json, sys, time
import rclpy
limit = float(sys.argv[1])
rclpy.init()
node = rclpy.create_node("saq_discovery_probe", start_parameter_services=False)
t0 = time.monotonic()
seen = {}
checks = {
    "node /saq_plant": lambda: "saq_plant" in node.get_node_names(),
    "service /saq_plant/get_parameters": lambda: any(
        n == "/saq_plant/get_parameters" for n, _ in node.get_service_names_and_types()),
    "publisher /diagnostics": lambda: node.count_publishers("/diagnostics") > 0,
    "publisher /saq/joint_states": lambda: node.count_publishers("/saq/joint_states") > 0,
}
while len(seen) < len(checks) and time.monotonic() - t0 < limit:
    rclpy.spin_once(node, timeout_sec=0.005)
    for name, check in checks.items():
        if name not in seen and check():
            seen[name] = time.monotonic() - t0
print(json.dumps(seen))
node.destroy_node()
rclpy.try_shutdown()
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--probes", type=int, default=10, help="fresh probe processes (default 10)")
    ap.add_argument("--limit", type=float, default=10.0, help="longest a probe looks (s)")
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "231")))
    ap.add_argument("--no-results", action="store_true")
    a = ap.parse_args(argv)
    env = node_env(a.domain)
    # paced (real_time_factor 1), as /diagnostics exists only then
    procs = {"plant": subprocess.Popen(ros2_run("saq_plant", "plant", "real_time_factor:=1.0"), env=env, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL, start_new_session=True),
             "controller": subprocess.Popen(ros2_run("saq_controller", "controller"), env=env,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                            start_new_session=True)}
    probes: list[dict[str, float]] = []
    try:
        # the graph is up once a probe sees everything (not timed: the nodes' own start-up)
        warm = subprocess.run([sys.executable, "-c", _PROBE, "60"], env=env, capture_output=True, text=True,
                              timeout=120)
        if len(json.loads(warm.stdout or "{}")) < len(ITEMS):
            print(f"check_discovery: error: the nodes were not discoverable within 60 s: {warm.stdout}{warm.stderr}",
                  file=sys.stderr)
            return 1
        for i in range(a.probes):
            proc = subprocess.run([sys.executable, "-c", _PROBE, str(a.limit)], env=env, capture_output=True,
                                  text=True, timeout=a.limit + 60)
            seen = json.loads(proc.stdout)
            probes.append(seen)
            print(f"probe {i}: " + ", ".join(f"{k} {seen.get(k, math.inf):.3f} s" for k in ITEMS), flush=True)
    finally:
        stop_processes(procs, 20.0)
    rows = []
    for item in ITEMS:
        times = [p.get(item, math.inf) for p in probes]
        worst = max(times)
        rows.append({"item": item, "probes": len(times), "seen": sum(math.isfinite(t) for t in times),
                     "median_s": statistics.median(times), "worst_s": worst})
    worst_all = max(r["worst_s"] for r in rows)
    spin = math.ceil(2 * worst_all / 0.5) * 0.5 if math.isfinite(worst_all) else math.inf
    print(f"# worst {worst_all:.3f} s over {a.probes} probes: recommended --spin-time {spin:g}")
    if not a.no_results:
        from results import write_results

        write_results("check_discovery", {"probes": a.probes, "ros2cli_default_spin_time_s": 0.5,
                                          "recommended_spin_time_s": spin, "items": rows}, script=__file__)
    return 0 if worst_all <= a.limit else 1


if __name__ == "__main__":
    sys.exit(main())
