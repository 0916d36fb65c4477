"""``saq laws [--json]``: every law of the registry with its gains, defaults and units."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("laws", help="list the semi-active laws with their gains, defaults and units",
                              description="Every law of the registry (saq_controller.laws): name, equation or "
                                          "paper, condition function, signals, gains with defaults, ranges "
                                          "and units.")
    p.add_argument("--json", action="store_true", help="machine-readable: a JSON list, one object per law")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from saq_controller.laws import describe_laws, format_laws

    if args.json:
        import json

        print(json.dumps(describe_laws(), indent=2, ensure_ascii=False))
    else:
        print(format_laws(), end="")
    return 0
