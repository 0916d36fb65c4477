"""``saq damper-fit``: fit Tables A.1-A.3, compare with Table A.4, plot Figs. A.7-A.9."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import check_out

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("damper-fit", help="fit Tables A.1-A.3, compare with Table A.4, plot Figs. A.7-A.9")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from ..offline import damper_fit
    from saq_plant.atomic import write_atomic

    check_out(args.out)
    result = damper_fit.compare_with_table()
    report = damper_fit.format_fit_report(result)
    pngs = damper_fit.plot_damper_characteristics(result, args.out)
    write_atomic(args.out / "damper_fit.txt", report)
    print(report)
    print(f"saq damper-fit: wrote {args.out / 'damper_fit.txt'} and {', '.join(str(p) for p in pngs)}")
    return 0
