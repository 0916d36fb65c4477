"""``saq demo``: the main job -- passive against SA types 1, 2*, 3 at the Fig. 3.25 settings."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import add_bag_compression_option, check_out, omega_spec

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("demo", help="the main job: passive vs types 1, 2*, 3 at the Fig. 3.25 settings")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder (default out/demo)")
    p.add_argument("--engine", choices=("ideal", "graph"), default="graph",
                   help="graph (default): plant/controller/sweep nodes, bags recorded; ideal: core engine")
    p.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 12), metavar="START:STOP:N",
                   help="frequencies, rad/s, log-spaced (default 1:150:12)")
    add_bag_compression_option(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from ..demo import run_demo

    check_out(args.out)
    return run_demo(args.out, engine=args.engine, omega=args.omega, bag_compression=args.bag_compression)
