"""``saq report``, ``saq reindex`` and ``saq make-rig-bag``: bags in, transmissibility out;
a finalized bag from a killed recording; the SYNTHETIC shaker-rig bags."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_sweep.cli.common import CliError, check_out

__all__ = ["register_report", "run_report", "register_reindex", "run_reindex", "register_make_rig_bag", "run_make_rig_bag"]


# ----------------------------------------------------------------------------- saq report


def register_report(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        'report', help='transmissibility and quality from recorded bags',
        description='Bags in, transmissibility out: writes DIR/transmissibility.csv, '
                    'DIR/segments.csv, DIR/report.yaml and plots.')
    p.add_argument('bags', nargs='+', type=Path, metavar='BAG',
                   help='rosbag2 bag directory or .mcap file (several: runs overlaid)')
    p.add_argument('--out', type=Path, required=True, help='output folder (must not exist or be empty)')
    p.add_argument('--mapping', type=Path, default=None,
                   help='YAML topic mapping for non-SAQ layouts (default: the SAQ topics)')
    p.add_argument('--label', action='append', default=[], metavar='TEXT',
                   help='legend label (one for all bags, or one per bag; default: bag name)')
    p.set_defaults(func=run_report)
    return p


def _labels(args: argparse.Namespace) -> list[str]:
    n = len(args.bags)
    if not args.label:
        names = [(b.name[:-5] if b.name.endswith('.mcap') else b.name) or str(b) for b in args.bags]
        return names
    if len(args.label) == n:
        return list(args.label)
    if len(args.label) == 1:
        if n == 1:
            return list(args.label)
        return [f'{args.label[0]}: {b.name}' for b in args.bags]
    raise CliError(f'--label: give one label or one per bag ({n}), got {len(args.label)}')


def _subdirs(bags: list[Path]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for b in bags:
        name = (b.name[:-5] if b.name.endswith('.mcap') else b.name) or 'bag'
        k = seen.get(name, 0)
        seen[name] = k + 1
        out.append(name if k == 0 else f'{name}_{k + 1}')
    return out


def run_report(args: argparse.Namespace) -> int:
    import sys
    import warnings

    from saq_sweep.io.bags import BagError, BagTruncatedWarning
    from saq_sweep.analysis.mapping import MappingError, ReportError, TopicMapping
    from saq_sweep.analysis.report import analyze_bag, write_report

    from saq_sweep.io.bags import find_bags

    out: Path = args.out
    check_out(out)
    # An output folder (saq sweep --out), a .partial folder or a bag: the bags it holds
    # (several for a resumed sweep: its parts, in order).
    expanded: list[Path] = []
    for b in args.bags:
        expanded.extend(find_bags(b) or [b])  # no bag found: BagReader names the problem
    if len(expanded) != len(args.bags) and args.label and len(args.label) not in (1, len(expanded)):
        raise CliError(f'--label: give one label or one per bag ({len(expanded)} bags found), '
                       f'got {len(args.label)}')
    args.bags = expanded
    labels = _labels(args)
    try:
        mapping = TopicMapping.from_yaml(args.mapping) if args.mapping is not None else TopicMapping.saq_default()
    except MappingError as exc:
        raise CliError(f'--mapping: {exc}') from None
    tty = sys.stderr.isatty()
    reports = []
    for bag, label in zip(args.bags, labels):
        bar = None
        progress = None
        if tty:
            from tqdm import tqdm

            bar = tqdm(total=0, unit='msg', unit_scale=True, desc=bag.name or str(bag),
                       file=sys.stderr, leave=False)

            def progress(done: int, total: int, bar: Any = bar) -> None:
                if bar.total != total:
                    bar.total = total
                bar.update(done - bar.n)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter('always', BagTruncatedWarning)
                report = analyze_bag(bag, mapping, progress=progress, label=label)
        except (BagError, ReportError) as exc:  # NotABagError names the path
            raise CliError(f'BAG: {exc}') from None
        finally:
            if bar is not None:
                bar.close()
        for w in caught:
            if issubclass(w.category, BagTruncatedWarning):
                continue
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if not report.segments:
            what = 'is truncated and has' if report.truncated else 'has'
            print(f'saq report: warning: {bag} {what} no complete segment; only the CSV headers are written',
                  file=sys.stderr)
        elif report.truncated:
            print(f'saq report: warning: {bag} is truncated; {len(report.segments)} complete segments reported',
                  file=sys.stderr)
        reports.append(report)
    if len(reports) == 1:
        dirs = [out]
    else:
        dirs = [out / d for d in _subdirs(list(args.bags))]
    for report, d in zip(reports, dirs):
        write_report(report, d)
    if len(reports) > 1:
        from saq_sweep.plots.transmissibility import plot_transmissibility

        plot_transmissibility([r.transmissibility for r in reports], out / 'transmissibility.png',
                              title='saq report')
    for report, d in zip(reports, dirs):
        conv = sum(1 for q in report.segments if q.converged)
        ref = ''
        diffs = [q.reference_max_rel_diff for q in report.segments if q.reference_max_rel_diff == q.reference_max_rel_diff]
        if diffs:
            ref = f'; max rel. difference to the bag reference {max(diffs):.2e}'
        print(f'saq report: {report.name}: {len(report.segments)} segments ({conv} converged), '
              f'{report.messages_read} messages -> {d / "transmissibility.csv"}{ref}')
    return 0


# ----------------------------------------------------------------------------- saq reindex


def register_reindex(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        'reindex', help='finalize a bag whose recorder was killed (metadata.yaml, MCAP summary)',
        description='Rewrite the readable messages of an unfinalized bag into a new, finalized rosbag2 MCAP bag.')
    p.add_argument('bag', type=Path, metavar='BAG',
                   help='unfinalized bag folder (e.g. OUT/.bag.partial/bag_0), its .partial folder, or OUT')
    p.add_argument('--out', type=Path, default=None, metavar='DEST',
                   help='new bag folder (must not exist; default: the name the recorder would have given it, '
                        'e.g. OUT/bag)')
    p.set_defaults(func=run_reindex)
    return p


def run_reindex(args: argparse.Namespace) -> int:
    from saq_sweep.io.bags import BagError, reindex_bag

    if args.out is not None and (args.out.exists() or args.out.is_symlink()):
        raise CliError(f'--out: {args.out} exists (SAQ never overwrites results)')
    try:
        dest, count, truncated = reindex_bag(args.bag, args.out)
    except FileExistsError as exc:  # BagExistsError: the default destination exists
        raise CliError(f'--out: {exc}') from None
    except BagError as exc:
        raise CliError(f'BAG: {exc}') from None
    what = 'the complete chunks of a truncated recording' if truncated else 'a complete recording'
    print(f'saq reindex: wrote {dest} ({count} messages, {what}); {args.bag} left as it was')
    return 0


# ----------------------------------------------------------------------------- saq make-rig-bag


def register_make_rig_bag(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        'make-rig-bag', help='write SYNTHETIC shaker-rig bags (raw sensor channels, rig layout)',
        description='Simulate the §4.2 rig (Table 4.1, 8.6 N friction, 180 ms damper switching, '
                    'sensor noise) and write one SYNTHETIC rosbag2 bag per damper configuration.')
    p.add_argument('--out', type=Path, required=True, help='output folder (must not exist or be empty)')
    p.add_argument('--seed', type=int, default=0, help='noise seed (default 0)')
    p.set_defaults(func=run_make_rig_bag)
    return p


def run_make_rig_bag(args: argparse.Namespace) -> int:
    out: Path = args.out
    check_out(out)
    if args.seed < 0:
        raise CliError(f'--seed: must be >= 0 (got {args.seed})')
    from saq_sweep.thesis.rigbag import generate_rig_bag

    summary = generate_rig_bag(out, seed=args.seed)
    for bag in summary.bags:
        n = sum(summary.message_counts[bag.name].values())
        print(f'saq make-rig-bag: {bag} ({summary.duration_s[bag.name]:.1f} s, {n} messages)')
    print(f'saq make-rig-bag: SYNTHETIC data, {summary.size_bytes / 1e6:.2f} MB in {out}')
    return 0
