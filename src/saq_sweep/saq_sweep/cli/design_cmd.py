"""``saq design``: Pareto fronts over a law's gains, serially or on Dask distributed.

``saq design --law LAW (--grid GAIN=START:STOP:N[:log] ... | --sample GAIN=LO:HI[:log] ... --n N
[--seed S]) --preset P --objectives O1,O2[,O3] [--constraint EXPR ...] --scheduler local|none|tcp://HOST:PORT
[--workers N] --out DIR [--resume]`` writes ``designs.csv``, ``pareto.csv``,
``marks.csv``, ``reference.csv``, ``run.yaml``, ``front.png`` and ``gain_map.png``
(``saq_sweep.design``; docs/cli.md's "saq design" is the contract).
Module top level: the standard library and ``.common`` only.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from saq_sweep.cli.common import (CliError, add_car_options, add_law_options, add_scheduler_options, check_out, count, law_choice, omega_spec, positive,
                                  resolve_params, versions)
from saq_plant.model.params import DEFAULT_PRESET

__all__ = ["register", "run"]

RUN_YAML = "run.yaml"
MARKS_CSV = "marks.csv"
REFERENCE_CSV = "reference.csv"
#: the passive reference: ζ from 0.05 to 2, log-spaced
DEFAULT_REFERENCE = "0.05:2:16"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "design", help="Pareto fronts over a law's gains (sweep and road objectives), on Dask",
        description="Evaluate a grid or Latin-hypercube sample of a law's gains on sweep and road metrics; "
                    "writes designs.csv (row by row), pareto.csv, marks.csv, reference.csv, run.yaml and plots.")
    add_law_options(p)
    add_car_options(p, default_preset=DEFAULT_PRESET)
    space = p.add_mutually_exclusive_group(required=True)
    space.add_argument("--grid", action="append", metavar="GAIN=START:STOP:N[:log]",
                       help="a grid over one gain (registry name, e.g. zeta_on): N values, linear or (:log) "
                            "geometric; repeat for a full factorial grid")
    space.add_argument("--sample", action="append", metavar="GAIN=LO:HI[:log]",
                       help="a range of one gain for a Latin-hypercube sample (--n designs, --seed)")
    p.add_argument("--n", type=count("n", minimum=1), default=None, help="--sample: number of designs")
    p.add_argument("--seed", type=count("seed"), default=0, help="--sample: seed of the Latin hypercube (default 0)")
    p.add_argument("--objectives", required=True, metavar="O1,O2[,O3]",
                   help="metrics to minimise: acc_peak, susp_peak, tire_peak (peak T over --omega) or "
                        "NAME@ROAD:SPEED (e.g. acc_wk_rms@iso8608:C:20, tire_force_rms@..., susp_max@...)")
    p.add_argument("--constraint", action="append", default=[], metavar="METRIC<VALUE",
                   help="exclude designs breaking it (<, <=, >, >=), e.g. susp_max@iso8608:C:20<0.08")
    p.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 40), metavar="START:STOP:N",
                   help="sweep metrics: N log-spaced frequencies in rad/s (default 1:150:40)")
    p.add_argument("--amplitude", type=positive("amplitude"), default=0.01, metavar="A_m",
                   help="sweep metrics: base amplitude in m (default 0.01)")
    p.add_argument("--road-duration", dest="road_duration", type=positive("road-duration"), default=100.0,
                   metavar="S", help="road metrics: seconds ridden (length = speed x S; default 100)")
    p.add_argument("--road-seed", dest="road_seed", type=count("road-seed"), default=0,
                   help="road metrics: ISO 8608 random-phase seed, the same road for every design (default 0)")
    p.add_argument("--mark", action="append", default=[], metavar="GAIN=V[,GAIN=V]",
                   help="also place this design on the front (repeatable); the law's defaults are always marked")
    p.add_argument("--reference", default=DEFAULT_REFERENCE, metavar="START:STOP:N",
                   help=f"the passive reference curve: N log-spaced zeta (default {DEFAULT_REFERENCE}; 'none': "
                        "no reference)")
    add_scheduler_options(p, default="local")
    p.add_argument("--chunk", type=count("chunk", minimum=1), default=None,
                   help="designs per Dask task (default: sized from the first design's time)")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted search in --out (same options): finished designs are kept")
    p.set_defaults(func=run)
    return p


class _Complete(Exception):
    """``--resume`` of a search that completed."""


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)  # a DesignError names its parameter; cli.main prints it
    except _Complete:
        print(f"saq design: {args.out} is complete (run.yaml: completed: true); nothing to resume")
        return 0


def _problem(args: argparse.Namespace) -> tuple[Any, Any, list[tuple[str, dict[str, float]]]]:
    """The problem, the space and the labelled marks, every input checked."""
    from saq_controller.laws import LawError, law_class
    from saq_plant.model.road import RoadError
    from saq_plant.model.steady import log_omegas

    from saq_sweep.design.problem import (DesignProblem, DesignSpace, parse_constraint, parse_gains, parse_grid,
                                  parse_metric, parse_sample)

    flag = "--grid" if args.grid else "--sample"
    axes = tuple(parse_grid(t) for t in args.grid) if args.grid else tuple(parse_sample(t) for t in args.sample)
    if args.sample and args.n is None:
        raise CliError("--n: --sample needs the number of designs (--n N)")
    if args.grid and args.n is not None:
        raise CliError("--n: only with --sample (a grid's size is the product of its N)")
    cls = law_class(args.law)
    for a in axes:
        try:
            g = cls.gain(a.name)
            g.check(a.low)
            g.check(a.high)
        except LawError as exc:
            raise CliError(f"{flag}: {exc}") from None
    space = DesignSpace(axes, n_sample=args.n or 0, seed=args.seed)
    fixed = law_choice(args)  # the gain flags: gains held fixed
    for name, _ in fixed.gains:
        if name in space.gains:
            raise CliError(f"--{name.replace('_', '-')}: is also varied by {flag}")
    objectives = tuple(parse_metric(t) for t in args.objectives.split(",") if t.strip())
    if not 2 <= len(objectives) <= 3:
        raise CliError(f"--objectives: name two or three objectives (got {len(objectives)})")
    params = resolve_params(args)
    problem = DesignProblem(params, args.law, space.gains, fixed.gains, fixed.damper, fixed.capacity, objectives,
                            tuple(parse_constraint(t) for t in args.constraint),
                            tuple(float(w) for w in log_omegas(*args.omega)), args.amplitude, args.road_duration,
                            args.road_seed)
    try:
        problem.profiles()
    except RoadError as exc:
        raise CliError(f"--objectives/--constraint: {exc}") from None
    defaults = {g.name: g.default for g in cls.gain_schema if g.name in space.gains}
    marks = [("law default", defaults)]
    for text in args.mark:
        given = parse_gains(text, "--mark")
        for name, v in given.items():
            if name not in space.gains:
                raise CliError(f"--mark: {name} is not a varied gain (varied: {', '.join(space.gains)})")
            try:
                cls.gain(name).check(v)
            except LawError as exc:
                raise CliError(f"--mark: {exc}") from None
        marks.append((text, {**defaults, **given}))
    law = problem.choice([defaults[g] for g in space.gains]).build(params)  # LawError names the gain
    from saq_plant.model.signals import friction_refusal

    refusal = friction_refusal(law) if params.friction_N > 0 else None
    if refusal is not None:
        raise CliError(f"--friction: {refusal}")
    return problem, space, marks


def _reference_space(text: str) -> Any:
    """The passive reference's ζ values (``--reference START:STOP:N``, log-spaced)."""
    from saq_sweep.design.problem import DesignSpace, parse_grid
    from saq_sweep.design.search import REFERENCE_GAIN

    if text == "none":
        return None
    return DesignSpace((parse_grid(f"{REFERENCE_GAIN}={text}:log", "--reference"),))


def _resume_check(out: Path, now: dict[str, Any]) -> None:
    from saq_sweep.io.progress import ResumeError, recorded_run

    try:
        recorded = recorded_run(out, "saq design", now)
    except ResumeError as exc:
        where = f"--resume: {exc.args[1]} " if len(exc.args) > 1 else ""
        raise CliError(where + str(exc.args[0])) from None
    if recorded.get("completed", False):
        raise _Complete()


def _run(args: argparse.Namespace) -> int:
    from saq_plant.shared.atomic import write_atomic

    from saq_sweep.design.execute import open_executor, parse_scheduler
    from saq_sweep.design.plots import plot_front, plot_gain_map
    from saq_sweep.design.problem import DesignRow
    from saq_sweep.design.search import DesignResult, marked, pareto_set, passive_reference, run_designs
    from saq_sweep.design.table import DESIGNS_CSV, PARETO_CSV, DesignSink, read_rows, rows_csv
    from saq_sweep.runs.progress_bar import Progress
    from saq_sweep.io.runyaml import dump_yaml

    if not args.resume:
        check_out(args.out)
    problem, space, marks = _problem(args)
    ref_space = _reference_space(args.reference)
    scheduler = parse_scheduler(args.scheduler)
    head = {"command": "saq design", "problem": problem.record(), "space": space.record(),
            "reference": None if ref_space is None else ref_space.record()}
    done: list[DesignRow] = []
    if args.resume:
        _resume_check(args.out, head)
        if (args.out / DESIGNS_CSV).is_file():
            done = read_rows(args.out / DESIGNS_CSV, problem)
    designs = space.designs()
    have = {r.index for r in done}
    todo = [(i, g) for i, g in enumerate(designs) if i not in have]
    with contextlib.ExitStack() as stack:  # the cluster closes before the plots are drawn
        executor = stack.enter_context(open_executor(scheduler, args.workers,  # SchedulerError: cli.main
                                                     connect_timeout_s=args.connect_timeout,
                                                     workers_timeout_s=6.0 * args.connect_timeout))
        args.out.mkdir(parents=True, exist_ok=True)
        write_atomic(args.out / RUN_YAML, dump_yaml({**head, "completed": False, "n_designs": len(designs),
                                                     "executor": executor.record(), "versions": versions()}),
                     durable=True)
        with DesignSink(args.out, problem, done) as sink, Progress(len(todo), f"saq design {args.law}",
                                                                  unit="design") as bar:
            def finished(rows: Sequence[DesignRow]) -> None:
                sink.append_rows(rows)  # one fsync for the task's rows
                for r in rows:
                    bar.step(f"#{r.index} {r.status}")

            try:
                stats = run_designs(problem, todo, executor, finished, chunk=args.chunk)
            except KeyboardInterrupt:
                print(f"saq design: interrupted: {len(sink.rows)} of {len(designs)} designs are in "
                      f"{args.out / DESIGNS_CSV}; --resume continues", flush=True)
                raise
            rows = sink.finish()
        extra: list[DesignRow] = []
        run_designs(problem, [(k, tuple(g[n] for n in problem.gain_names)) for k, (_, g) in enumerate(marks)],
                    executor, extra.extend, chunk=1)
        labelled = [(marks[r.index][0], r) for r in sorted(extra, key=lambda r: r.index)]
        reference: list[DesignRow] = []
        ref_problem = None
        if ref_space is not None:
            ref_problem = passive_reference(problem)
            ref_items = list(enumerate(ref_space.designs()))
            run_designs(ref_problem, ref_items, executor, reference.extend,
                        chunk=max(1, len(ref_items) // max(1, executor.workers)))
            reference.sort(key=lambda r: r.index)
    front = pareto_set(problem, rows)
    result = DesignResult(problem, tuple(rows), tuple(front), tuple(marked(problem, labelled, front)),
                          ref_problem, tuple(reference), tuple(a.log for a in space.axes))
    write_atomic(args.out / PARETO_CSV, rows_csv(problem, front))
    write_atomic(args.out / MARKS_CSV, rows_csv(problem, [m.row for m in result.marks], first="mark",
                                                labels=[m.label for m in result.marks]))
    if ref_problem is not None:
        write_atomic(args.out / REFERENCE_CSV, rows_csv(ref_problem, reference, first="point"))
    plot_front(result, args.out / "front.png")
    plot_gain_map(result, args.out / "gain_map.png")
    counts = {s: sum(1 for r in rows if r.status == s) for s in dict.fromkeys(r.status for r in rows)}
    write_atomic(args.out / RUN_YAML, dump_yaml({
        **head, "completed": True, "n_designs": len(designs), "statuses": counts, "pareto_designs": len(front),
        "marks": [m.record(problem) for m in result.marks], "executor": {**executor.record(), **stats},
        **({"resumed_with": len(done)} if args.resume else {}), "versions": versions()}), durable=True)
    print(f"saq design: {len(rows)} designs ({', '.join(f'{n} {s}' for s, n in counts.items())}), "
          f"{len(front)} on the Pareto front; wrote {args.out}/{DESIGNS_CSV}, {PARETO_CSV}, plots")
    for m in result.marks:
        if m.distance is None:
            print(f"saq design: {m.label} ({', '.join(f'{k}={v:g}' for k, v in zip(problem.gain_names, m.row.gains))})"
                  f": {m.row.status} {m.row.reason}".rstrip())
        elif m.dominates:
            print(f"saq design: {m.label} lies beyond the front found: it dominates {m.dominates} of its designs "
                  "(a finer grid would find a better front)")
        elif m.distance.on_front:
            print(f"saq design: {m.label} is on the front (no design beats it in every objective)")
        else:
            print(f"saq design: {m.label}: design #{m.front_design} beats it by at least "
                  f"{100 * m.distance.improvement:.1f} % in every objective")
    return 0
