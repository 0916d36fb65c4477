"""``saq live [--host H] [--port P] [--max-rate HZ] [--duration S]``: the running graph in Foxglove.

Starts ``saq_sweep.live_node.LiveNode`` (a Foxglove WebSocket server, 127.0.0.1:8765 by
default) beside a running graph -- ``saq sweep --engine graph``, ``saq demo`` or the three
processes, in the same ``ROS_DOMAIN_ID`` with the same DDS profile -- and runs until
Ctrl-C (or ``--duration``).  Prints the URL and the layout file to open.  Only argparse,
pathlib and typing at module level.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .common import CliError, count, nonneg

__all__ = ["register", "run"]

LAYOUT = "config/foxglove/saq_layout.json"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "live", help="Foxglove WebSocket server showing the running graph live (127.0.0.1:8765)",
        description="Subscribe to the graph's topics and serve the quarter car's states, the damper command "
                    f"and force, the excitation and the window peaks to Foxglove (layout: {LAYOUT}).")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=count("port", minimum=0), default=8765,
                   help="TCP port (default 8765, Foxglove's; 0: a free one)")
    p.add_argument("--max-rate", dest="max_rate", type=nonneg("max-rate"), default=200.0, metavar="HZ",
                   help="most messages a second per per-period channel (states, acceleration, command; "
                        "default 200; 0: every one)")
    p.add_argument("--duration", type=nonneg("duration"), default=None, metavar="S",
                   help="stop after S seconds of wall time (default: at Ctrl-C)")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    if args.port > 65535:
        raise CliError(f"--port: must be <= 65535 (got {args.port})")
    import time

    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.task import Future

    from ..dds import ensure_loopback_dds
    from ..live import CHANNELS
    from ..live_node import LiveNode
    from saq_plant.ros_support import spin_events

    ensure_loopback_dds()
    ctx = Context()
    rclpy.init(context=ctx)
    node = None
    try:
        overrides = [Parameter("host", value=args.host), Parameter("port", value=int(args.port)),
                     Parameter("max_rate_hz", value=float(args.max_rate))]
        try:
            node = LiveNode(context=ctx, parameter_overrides=overrides)
        except ValueError as exc:
            raise CliError(f"--{exc}") from None
        bridge = node.bridge
        print(f"saq live: Foxglove WebSocket server on {bridge.url} ({len(CHANNELS)} channels: "
              f"{', '.join(CHANNELS)}); in Foxglove: Open connection -> Foxglove WebSocket -> {bridge.url}, "
              f"then Layouts -> Import from file -> {LAYOUT}; Ctrl-C stops", flush=True)
        stop = Future()
        if args.duration is not None:
            timer = node.create_timer(max(args.duration, 1e-3), lambda: stop.set_result(True))
        t0 = time.monotonic()
        try:
            spin_events(node, until=stop)
        except KeyboardInterrupt:
            pass
        sent = ", ".join(f"{t.rsplit('/', 1)[1]} {n}" for t, n in bridge.sent.items())
        print(f"saq live: stopped after {time.monotonic() - t0:.1f} s; messages sent: {sent}", file=sys.stderr)
        if args.duration is not None:
            timer.cancel()
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
