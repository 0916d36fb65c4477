"""``saq make-rig-bag --out PATH [--seed N]``: write the SYNTHETIC shaker-rig bags.

One rosbag2 (MCAP) bag per damper configuration (passive firm / normal / soft, type 4
firm/soft) under PATH, plus PATH/SYNTHETIC.md; see :mod:`saq_sweep.offline.rigbag`.  PATH must
not exist or be empty.  Only argparse/pathlib/typing at module level.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import CliError, check_out

__all__ = ['register', 'run']


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        'make-rig-bag', help='write SYNTHETIC shaker-rig bags (raw sensor channels, rig layout)',
        description='Simulate the §4.2 rig (Table 4.1, 8.6 N friction, 180 ms damper switching, '
                    'sensor noise) and write one SYNTHETIC rosbag2 bag per damper configuration.')
    p.add_argument('--out', type=Path, required=True, help='output folder (must not exist or be empty)')
    p.add_argument('--seed', type=int, default=0, help='noise seed (default 0)')
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    out: Path = args.out
    check_out(out)
    if args.seed < 0:
        raise CliError(f'--seed: must be >= 0 (got {args.seed})')
    from saq_sweep.offline.rigbag import generate_rig_bag

    summary = generate_rig_bag(out, seed=args.seed)
    for bag in summary.bags:
        n = sum(summary.message_counts[bag.name].values())
        print(f'saq make-rig-bag: {bag} ({summary.duration_s[bag.name]:.1f} s, {n} messages)')
    print(f'saq make-rig-bag: SYNTHETIC data, {summary.size_bytes / 1e6:.2f} MB in {out}')
    return 0
