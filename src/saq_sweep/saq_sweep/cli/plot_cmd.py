"""``saq plot CSV [CSV ...] --out FIG.png|.pdf|.svg [--x COL] [--y COL[,COL]] [--logx] [--logy] [--label TEXT ...]``.

Overlays CSVs that SAQ writes (sweep, report, compare, road, road-study, design) in the
thesis figures' style; defaults per kind of CSV (``saq_sweep.offline.csvplot``).  Every
CSV is read and checked before anything is written; an existing ``--out`` is refused
(SAQ never overwrites results); the figure is saved atomically.  Only argparse, pathlib
and typing at module level.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import CliError

__all__ = ["register", "run", "FORMATS"]

#: Figure formats by ``--out`` suffix.
FORMATS = (".png", ".pdf", ".svg")


def register(subparsers: Any) -> argparse.ArgumentParser:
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
    p.set_defaults(func=run)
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


def run(args: argparse.Namespace) -> int:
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

    from ..offline.csvplot import PlotInputError, overlay, read_table
    from ..plotting import plot_overlay

    try:
        tables = [read_table(p) for p in args.csvs]
        data = overlay(tables, args.label or default_labels(list(args.csvs)), x=args.x, y=ys,
                       logx=args.logx, logy=args.logy)
    except PlotInputError as exc:
        raise CliError(str(exc)) from None
    plot_overlay(data, out)
    n = sum(len(p.series) for p in data.panels)
    print(f"saq plot: wrote {out} ({data.kind}: {', '.join(p.column for p in data.panels)} vs {data.x}; "
          f"{len(tables)} CSV, {n} series)")
    return 0
