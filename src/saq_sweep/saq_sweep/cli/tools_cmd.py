"""``saq laws``, ``saq plot`` and ``saq live``: the law registry, any SAQ CSV overlaid, and the
running graph in Foxglove."""

from __future__ import annotations

import argparse
from typing import Any
from pathlib import Path
import sys

from saq_sweep.cli.common import CliError, count, nonneg

__all__ = ["register_laws", "run_laws", "register_plot", "run_plot", "register_live", "run_live"]


# ----------------------------------------------------------------------------- saq laws


def register_laws(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("laws", help="list the semi-active laws with their gains, defaults and units",
                              description="Every law of the registry (saq_controller.laws): name, equation or "
                                          "paper, condition function, signals, gains with defaults, ranges "
                                          "and units.")
    p.add_argument("--json", action="store_true", help="machine-readable: a JSON list, one object per law")
    p.set_defaults(func=run_laws)
    return p


def run_laws(args: argparse.Namespace) -> int:
    from saq_controller.laws import describe_laws, format_laws

    if args.json:
        import json

        print(json.dumps(describe_laws(), indent=2, ensure_ascii=False))
    else:
        print(format_laws(), end="")
    return 0


# ----------------------------------------------------------------------------- saq plot


#: Figure formats by ``--out`` suffix.
FORMATS = (".png", ".pdf", ".svg")


def register_plot(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "plot", help="overlay CSVs that SAQ writes (sweep, report, compare, road, design) in one figure",
        description="Overlay CSVs that SAQ writes, with defaults per kind: transmissibility (T_acc, T_susp, "
                    "T_tire vs omega, log-log), time history (x1'' vs t), road metrics (bars of a_w), any other "
                    "table (its second numeric column vs its first).")
    p.add_argument("csvs", nargs="+", type=Path, metavar="CSV", help="CSV files to overlay")
    p.add_argument("--out", type=Path, required=True, metavar="FIG",
                   help="figure to write: .png, .pdf or .svg (must not exist)")
    p.add_argument("--x", default=None, metavar="COL", help="x column (default: by the kind of the first CSV)")
    p.add_argument("--y", default=None, metavar="COL[,COL]",
                   help="y column(s), comma-separated: one panel each (default: by the kind of the first CSV)")
    p.add_argument("--logx", action=argparse.BooleanOptionalAction, default=None,
                   help="logarithmic x axis (default: by kind; transmissibility on)")
    p.add_argument("--logy", action=argparse.BooleanOptionalAction, default=None,
                   help="logarithmic y axis (default: by kind; transmissibility on)")
    p.add_argument("--label", action="append", default=[], metavar="TEXT",
                   help="legend label, one per CSV (repeat; default: the CSV's folder name, or its file name "
                        "where two share a folder)")
    p.set_defaults(func=run_plot)
    return p


def default_labels(paths: list[Path]) -> list[str]:
    """Each CSV's folder name (``run_a/transmissibility.csv`` -> ``run_a``), or its file
    stem where that names the files apart better."""
    folders = [p.resolve().parent.name or p.stem for p in paths]
    if len(set(folders)) == len(folders):
        return folders
    stems = [p.stem for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    return [f"{f}/{s}" for f, s in zip(folders, stems)]


def run_plot(args: argparse.Namespace) -> int:
    out: Path = args.out
    if out.suffix.lower() not in FORMATS:
        raise CliError(f"--out: {out} must end in {', '.join(FORMATS)} (got {out.suffix or 'no suffix'!r})")
    if out.exists() or out.is_symlink():
        raise CliError(f"--out: {out} exists (SAQ never overwrites results)")
    if args.label and len(args.label) != len(args.csvs):
        raise CliError(f"--label: give one label per CSV ({len(args.csvs)}), got {len(args.label)}")
    ys = None
    if args.y is not None:
        ys = [c.strip() for c in args.y.split(",")]
        if not all(ys):
            raise CliError(f"--y: expected COL[,COL...] (got {args.y!r})")

    from saq_sweep.plots.csv_overlay import overlay, read_table
    from saq_sweep.plots.transmissibility import plot_overlay

    tables = [read_table(p) for p in args.csvs]  # PlotInputError names its parameter: cli.main
    data = overlay(tables, args.label or default_labels(list(args.csvs)), x=args.x, y=ys,
                   logx=args.logx, logy=args.logy)
    plot_overlay(data, out)
    n = sum(len(p.series) for p in data.panels)
    print(f"saq plot: wrote {out} ({data.kind}: {', '.join(p.column for p in data.panels)} vs {data.x}; "
          f"{len(tables)} CSV, {n} series)")
    return 0


# ----------------------------------------------------------------------------- saq live


LAYOUT = "config/foxglove/saq_layout.json"


def register_live(subparsers: Any) -> argparse.ArgumentParser:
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
    p.set_defaults(func=run_live)
    return p


def run_live(args: argparse.Namespace) -> int:
    if args.port > 65535:
        raise CliError(f"--port: must be <= 65535 (got {args.port})")
    import time

    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.task import Future

    from saq_sweep.dds import ensure_loopback_dds
    from saq_sweep.nodes.foxglove import CHANNELS
    from saq_sweep.nodes.live import LiveNode
    from saq_plant.shared.ros_support import spin_events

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
