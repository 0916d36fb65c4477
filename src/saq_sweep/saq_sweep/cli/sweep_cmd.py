"""``saq sweep``: a transmissibility sweep with the ideal engine or the node graph.

Parses the flags into a ``saq_sweep.runs.sweep.SweepRequest`` and runs it: the job, its
rules and its outputs (``DIR/transmissibility.csv``, ``DIR/run.yaml``, the ``--history``
periods, the graph's bag) are there.  Module top level: the standard library and
``.common`` only.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_sweep.cli.common import (add_car_options, add_graph_options, add_law_options, check_out, graph_settings,
                                  law_choice, law_options_record, nonneg, omega_spec, positive, resolve_params,
                                  versions)

__all__ = ["register", "run"]


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser("sweep", help="transmissibility sweep",
                              description="Transmissibility sweep: writes DIR/transmissibility.csv and DIR/run.yaml.")
    p.add_argument("--engine", choices=("ideal", "graph"), default="ideal",
                   help="ideal: event-accurate core engine; graph: plant/controller/sweep ROS 2 nodes")
    add_law_options(p)
    p.add_argument("--zero-finder", dest="zero_finder", choices=("exact", "secant", "none"), default="exact",
                   help="switching instants: exact root, one secant step on Φ (Eq. 2.14), or none (end of step)")
    p.add_argument("--steps-per-period", dest="steps_per_period", type=int, default=None,
                   help="integration grid per excitation period (minimum; default: automatic, >= 64)")
    add_car_options(p)
    p.add_argument("--omega", type=omega_spec, required=True, metavar="START:STOP:N",
                   help="N frequencies log-spaced from START to STOP, rad/s")
    p.add_argument("--amplitude", type=positive("amplitude"), default=0.01, metavar="A_m",
                   help="base displacement amplitude A in m, x3 = A sin ωt (default 0.01)")
    p.add_argument("--max-periods", dest="max_periods", type=int, default=None,
                   help="periods before a frequency is reported not_converged (default 400)")
    p.add_argument("--min-segment-s", dest="min_segment_s", type=nonneg("min-segment-s"), default=None,
                   metavar="S", help="graph engine: simulated seconds a frequency gets at least before it is "
                   "not_converged, whatever --max-periods says (default 120: slow transients decay in time)")
    p.add_argument("--start", choices=("rest", "up", "down"), default=None,
                   help="rest (default): every frequency from rest; up/down: a stepped sine, frequencies "
                        "ascending/descending, each from the previous one's final state (both engines)")
    p.add_argument("--probe", type=int, default=0, metavar="N",
                   help="ideal engine: N more deterministic starting states per frequency, to find coexisting "
                        "stable orbits (run.yaml: orbits; CSV: orbits)")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="ideal engine: frequencies are solved by N processes (default 0: one per CPU; 1: serial)")
    p.add_argument("--history", type=positive("history"), action="append", default=[], metavar="OMEGA",
                   help="also write one steady-state period at OMEGA rad/s (repeatable)")
    add_graph_options(p)
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted sweep in --out (same options): its finished frequencies are "
                        "kept, the rest are computed")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Parse the flags into a ``SweepRequest``, run it, say what was written."""
    from saq_sweep.io.progress import CSV_NAME, RUN_YAML
    from saq_sweep.runs.sweep import SweepRequest, run_sweep

    if not args.resume:
        check_out(args.out)  # an existing non-empty --out is never overwritten
    request = SweepRequest(
        out=args.out, params=resolve_params(args), choice=law_choice(args), omega=args.omega,
        amplitude_m=args.amplitude, engine=args.engine, start=args.start or "rest", zero_finder=args.zero_finder,
        max_periods=args.max_periods, steps_per_period=args.steps_per_period, min_segment_s=args.min_segment_s,
        probe=args.probe, jobs=args.jobs, history=tuple(args.history), resume=args.resume,
        graph=graph_settings(args),
        law_options=law_options_record(args))
    done = run_sweep(request, versions=versions)
    if done.already_complete:
        print(f"saq sweep: {args.out} is complete (run.yaml: completed: true); nothing to resume")
        return 0
    again = f"; {done.kept} kept from the interrupted run" if args.resume else ""
    print(f"saq sweep: wrote {args.out / CSV_NAME} and {args.out / RUN_YAML} "
          f"({done.converged}/{done.n} frequencies converged{again})")
    return 0
