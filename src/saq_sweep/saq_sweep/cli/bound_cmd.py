"""``saq bound``: the clairvoyant semi-active optimum on a road and every law's distance
to it (``saq_sweep.bound``)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from saq_plant.model.params import DEFAULT_PRESET
from saq_sweep.bound.objectives import DEFAULT_OBJECTIVE, OBJECTIVES
from saq_sweep.cli.common import (CliError, add_car_options, add_scheduler_options, check_out, count, nonneg,
                                  omega_spec, positive, resolve_params, road_spec, versions)

__all__ = ["register", "run"]

BOUND_CSV = "bound.csv"
OPTIMAL_CSV = "optimal.csv"
FIGURE = "bound.png"
LIMIT_CSV = "limit.csv"
LIMIT_FIGURE = "limit.png"
RUN_YAML = "run.yaml"
#: With several objectives or seeds: one row per case (its folder, J's and efficiencies).
CASES_CSV = "cases.csv"
#: The laws drawn above the periodic limit by default (the thesis' Fig. 3.25 set and type 4).
LIMIT_LAWS = "passive,type1,type2star,type4"


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "bound", help="the best any semi-active damper can do on a road (clairvoyant optimum), and each law's "
                      "efficiency against it",
        description="Solve for the damper schedule c(t) in [c_min, c_max] that minimises J = (1/T) int [rho_a x1''^2 + "
                    "rho_t (K2 zt/m1)^2 + rho_z (w1^2 z)^2] dt, optionally with |z| <= z_max, with full knowledge of the road (CasADi + IPOPT), "
                    "warm-started from the best passive damper and every law's ride; bracketed by the active "
                    "optimum below and the best passive damper above.")
    add_car_options(p, default_preset=DEFAULT_PRESET)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--road", type=road_spec, metavar="SPEC",
                      help="iso8608:CLASS (A-H) | bump:H_M:L_M | pothole:D_M:L_M | step:H_M (with --speed and "
                           "--length or --duration)")
    what.add_argument("--omega", type=omega_spec, metavar="START:STOP:N",
                      help="instead of a road: the periodic semi-active limit of T_acc = max|x1''|/(A w) under "
                           "x3 = A sin wt at N log-spaced frequencies (rad/s), beneath the laws' curves")
    p.add_argument("--speed", type=positive("speed"), help="vehicle speed in m/s (with --road)")
    span = p.add_mutually_exclusive_group()
    span.add_argument("--length", type=positive("length"), help="road length in m")
    span.add_argument("--duration", type=positive("duration"), help="ride duration in s (length = speed x duration)")
    p.add_argument("--seed", type=_seeds, default=(0,), metavar="S[,S...]",
                   help="random-phase seed(s) of an ISO 8608 profile (default 0); several: one case per seed")
    p.add_argument("--dx", type=positive("dx"), default=0.02,
                   help="profile sample spacing in m (default 0.02: 1 kHz at 20 m/s)")
    p.add_argument("--zeta-min", type=nonneg("zeta-min"), default=0.05,
                   help="softest damper, as a damping ratio: c_min = 2 zeta_min w1 m1 (default 0.05)")
    p.add_argument("--zeta-max", type=positive("zeta-max"), default=2.0,
                   help="firmest damper, as a damping ratio: c_max = 2 zeta_max w1 m1 (default 2)")
    p.add_argument("--objective", type=_objectives, default=(DEFAULT_OBJECTIVE,), metavar="NAME[,NAME...]",
                   help="the weights (rho_a, rho_t, rho_z): " + "; ".join(
                       f"{o.name} ({o.rho_a:g}, {o.rho_t:g}, {o.rho_z:g}): {o.about}" for o in OBJECTIVES.values())
                   + f" (default {DEFAULT_OBJECTIVE}); several: one case per objective")
    p.add_argument("--rho-a", type=nonneg("rho-a"), default=None, help="override the objective's weight on x1''^2")
    p.add_argument("--rho-t", type=nonneg("rho-t"), default=None,
                   help="override the objective's weight on the dynamic tyre force, as (K2 zt / m1)^2")
    p.add_argument("--rho-z", type=nonneg("rho-z"), default=None,
                   help="override the objective's weight on the suspension deflection, as (w1^2 z)^2")
    p.add_argument("--z-max", type=positive("z-max"), default=None, metavar="M",
                   help="working-space limit |z| <= M m, a constraint on the bound, the active optimum and the best "
                        "passive damper; a law that strokes further is flagged (default: none)")
    p.add_argument("--f-max", type=positive("f-max"), default=None, metavar="N",
                   help="the damper's force limit |F| <= N newtons, a constraint on the bound, the active optimum and "
                        "the best passive damper; a law whose force exceeds it is flagged (default: none)")
    p.add_argument("--laws", default=None, metavar="LAWS",
                   help="comma-separated registry laws at their default gains: with --road each ridden, a warm start "
                        f"and a row (default all; 'none': only the passive optimum); with --omega swept by the exact "
                        f"engine and drawn above the limit (default {LIMIT_LAWS})")
    p.add_argument("--horizon", type=positive("horizon"), default=None, metavar="S",
                   help="with --road: solve by receding horizon, windows of S seconds (for roads too long for one "
                        "NLP); the laws are then ridden for their J but not used as warm starts")
    p.add_argument("--preview", type=nonneg("preview"), default=1.0, metavar="S",
                   help="with --horizon: road seconds each window sees beyond what it keeps (default 1)")
    p.add_argument("--substeps", type=count("substeps", minimum=1), default=1,
                   help="transcription intervals per road sample (default 1; 2 halves the grid)")
    add_scheduler_options(p, default="none")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.set_defaults(func=run)
    return p


def _objectives(text: str) -> tuple[str, ...]:
    """argparse type of ``--objective``: names of ``OBJECTIVES``, comma-separated."""
    names = tuple(s.strip() for s in text.split(",") if s.strip())
    for n in names:
        if n not in OBJECTIVES:
            raise argparse.ArgumentTypeError(f"unknown objective {n!r} (one of {', '.join(OBJECTIVES)})")
    if not names or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"expected distinct names of {', '.join(OBJECTIVES)}, got {text!r}")
    return names


def _seeds(text: str) -> tuple[int, ...]:
    """argparse type of ``--seed``: integers >= 0, comma-separated, distinct."""
    parse = count("seed")
    seeds = tuple(parse(s.strip()) for s in text.split(","))
    if len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"expected distinct seeds, got {text!r}")
    return seeds


def _laws(text: str) -> list[Any]:
    from saq_controller.laws import LAWS, LawChoice, LawError

    if text.strip() == "none":
        return []
    names = list(LAWS) if text.strip() == "all" else [s.strip() for s in text.split(",") if s.strip()]
    try:
        return [LawChoice.of(n) for n in names]
    except LawError as exc:
        raise CliError(f"laws: {str(exc).removeprefix('law: ')}") from None


def _fmt(v: float | None) -> str:
    return "" if v is None or not math.isfinite(v) else repr(float(v))


def run(args: argparse.Namespace) -> int:
    import contextlib

    from saq_plant.model.road import RoadError, make_profile
    from saq_sweep.bound.problem import BoundError, BoundProblem, check_working_space, passive_range
    from saq_sweep.design.execute import open_executor, parse_scheduler

    check_out(args.out)
    if args.zeta_max <= args.zeta_min:
        raise CliError(f"zeta-max: must be > zeta-min {args.zeta_min:g} (got {args.zeta_max:g})")
    params = resolve_params(args)
    scheduler = parse_scheduler(args.scheduler)
    if args.omega is not None:
        for flag, value in (("speed", args.speed), ("length", args.length), ("duration", args.duration),
                            ("substeps", None if args.substeps == 1 else args.substeps), ("horizon", args.horizon),
                            ("z-max", args.z_max), ("f-max", args.f_max), ("seed", None if args.seed == (0,) else args.seed),
                            ("objective", None if args.objective == (DEFAULT_OBJECTIVE,) else args.objective)):
            if value is not None:
                raise CliError(f"{flag}: only with --road (--omega sweeps the harmonic base)")
        return _run_periodic(args, params, _laws(args.laws or LIMIT_LAWS))
    if args.speed is None:
        raise CliError("speed: required with --road")
    if args.length is None and args.duration is None:
        raise CliError("length: --length or --duration is required with --road")
    laws = _laws(args.laws or "all")
    length = args.length if args.length is not None else args.speed * args.duration
    cases = []
    for name in args.objective:
        o = OBJECTIVES[name]
        weights = {w: getattr(o, w) if getattr(args, w) is None else getattr(args, w) for w in ("rho_a", "rho_t", "rho_z")}
        for seed in args.seed:
            try:
                profile = make_profile(args.road, length, seed, dx_m=args.dx)
            except RoadError as exc:
                raise CliError(str(exc)) from None
            problem = BoundProblem(params, profile, args.speed, params.c_from_zeta(args.zeta_min),
                                   params.c_from_zeta(args.zeta_max), substeps=args.substeps, z_max_m=args.z_max,
                                   f_max_N=args.f_max, wk=o.wk, **weights)
            try:  # a limit no constant damper keeps: refused before anything is written
                check_working_space(problem)
                if problem.z_max_m is not None and problem.f_max_N is not None:
                    passive_range(problem, 1.0)  # the two limits together (each alone: checked above)
            except BoundError as exc:
                field, _, problem_text = str(exc).partition(":")  # z_max -> z-max: the flag's spelling
                raise CliError(f"{field.replace('_', '-')}:{problem_text}") from None
            folder = args.out if len(args.objective) * len(args.seed) == 1 else args.out / f"{name}_seed{seed}"
            cases.append((name, seed, problem, folder))
    with contextlib.ExitStack() as stack:
        executor = None if scheduler == "none" else stack.enter_context(open_executor(
            scheduler, args.workers, connect_timeout_s=args.connect_timeout,
            workers_timeout_s=6.0 * args.connect_timeout))
        return _run_cases(args, cases, laws, executor)


def _run_cases(args: argparse.Namespace, cases: list[Any], laws: list[Any], executor: Any) -> int:
    """Every case's references here, then all their warm-started solves as one batch of
    tasks on ``executor`` (``bounds_on_roads``); each case's files reach its folder as its
    last solve finishes, and with several cases ``cases.csv`` gains its row then too.
    By receding horizon (``--horizon``) the cases run one after the other."""
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import bounds_on_roads
    from saq_sweep.bound.receding import bound_receding

    args.out.mkdir(parents=True, exist_ok=True)
    header = ("folder,objective,seed,J_active,J_bound,J_passive_optimal,c_passive_optimal_N_s_m,status"
              + "".join(f",efficiency_{c.name}" for c in laws))
    heads = [_start_case(args, problem, laws, executor, folder, {"objective": name, "seed": seed})
             for name, seed, problem, folder in cases]
    prefixes = ["" if folder == args.out else f"{folder.name}: " for *_, folder in cases]
    if args.horizon is not None:
        results = ((k, bound_receding(problem, laws, args.horizon, args.preview,
                                      progress=lambda msg, k=k: print(f"saq bound: {prefixes[k]}{msg}", flush=True)))
                   for k, (_, _, problem, _) in enumerate(cases))
    else:
        results = bounds_on_roads([c[2] for c in cases], laws, executor=executor,
                                  progress=lambda k, msg: print(f"saq bound: {prefixes[k]}{msg}", flush=True))
    rows: dict[int, str] = {}
    failed = 0
    for k, result in results:
        name, seed, problem, folder = cases[k]
        _finish_case(problem, result, folder, prefixes[k], heads[k])
        if result.J_bound is None:
            failed += 1
        if folder != args.out:
            effs = "".join(f",{_fmt(result.efficiency(r.J))}" for r in result.laws)
            rows[k] = (f"{folder.name},{name},{seed},{_fmt(result.active.J)},{_fmt(result.J_bound)},"
                       f"{_fmt(result.J_passive)},{result.passive_c_N_s_m!r},{result.status}{effs}")
            write_atomic(args.out / CASES_CSV, "\n".join([header] + [rows[j] for j in sorted(rows)]) + "\n")
    if len(cases) > 1:
        print(f"saq bound: wrote {args.out}/{CASES_CSV} and one folder per case")
    return 1 if failed else 0


def _start_case(args: argparse.Namespace, problem: Any, laws: list[Any], executor: Any, folder: Path,
                case: dict[str, Any]) -> dict[str, Any]:
    """The case's ``run.yaml`` head, written (``completed: false``) before anything is solved."""
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import IPOPT_OPTIONS
    from saq_sweep.io.runyaml import dump_yaml

    head = {"command": "saq bound", **case, "problem": problem.as_dict(), "laws": [c.name for c in laws],
            "executor": executor.record() if executor is not None else {"scheduler": "none", "workers": 1},
            "solver": {"name": "ipopt (casadi)", "options": dict(IPOPT_OPTIONS),
                       "transcription": "trapezoidal collocation, c piecewise constant per interval"}}
    if args.horizon is not None:
        head["receding_horizon"] = {"window_s": args.horizon, "preview_s": args.preview}
    folder.mkdir(parents=True, exist_ok=True)
    write_atomic(folder / RUN_YAML, dump_yaml({**head, "completed": False, "versions": versions()}), durable=True)
    return head


def _finish_case(problem: Any, result: Any, folder: Path, prefix: str, head: dict[str, Any]) -> None:
    """A case's ``bound.csv``, ``optimal.csv``, ``bound.png`` and completed ``run.yaml``."""
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import GRID_TOL
    from saq_sweep.bound.problem import exact_objective
    from saq_sweep.io.runyaml import dump_yaml

    rows = ["name,kind,J,efficiency,in_set,outside_share,stroke_m,force_max_N,status"]
    rows.append(f"active-optimum,active,{_fmt(result.active.J)},,False,,,,{result.active.status}")
    rows.append(f"sa-bound,bound,{_fmt(result.J_bound)},{'1.0' if result.J_bound is not None else ''},True,0.0,,,"
                f"{result.status}")
    rows.append(f"passive-optimal,passive,{_fmt(result.J_passive)},0.0,True,0.0,,,ok")
    for r in result.laws:
        rows.append(f"{r.law},law,{_fmt(r.J)},{_fmt(result.efficiency(r.J))},{r.in_set},{r.outside_share!r},"
                    f"{r.stroke_m!r},{r.force_max_N!r},ok")
    files = {BOUND_CSV: "\n".join(rows) + "\n"}
    if result.J_bound is not None:
        import numpy as np

        best = result.best
        t = np.arange(problem.n_intervals + 1) * problem.h_s
        c = np.append(best.c_N_s_m, np.nan)
        f = np.append(best.force_N, np.nan)
        lines = ["t_s,c_N_s_m,force_N,z_m,zt_m,v1_m_s,v2_m_s"]
        lines += [",".join(_fmt(v) for v in (t[k], c[k], f[k], *best.states[k, :4])) for k in range(len(t))]
        files[OPTIMAL_CSV] = "\n".join(lines) + "\n"
    for name, text in files.items():
        write_atomic(folder / name, text)
    from saq_sweep.plots.bound import plot_bound

    plot_bound(result, folder / FIGURE, title=f"{problem.profile.spec.label} at {problem.speed_m_s:g} m/s, "
                                              f"objective {head['objective']}: J against the bracket")
    record = {**head, "completed": True, "versions": versions(),
              "active": {"status": result.active.status, "iterations": result.active.iterations,
                         "J": result.active.J, "J_resimulated_exact": None if result.active.J is None else
                         exact_objective(problem, 0.0 * result.active.c_N_s_m, force_N=result.active.c_N_s_m)[0]},
              "passive_optimal": {"c_N_s_m": result.passive_c_N_s_m, "J": result.J_passive},
              "bound": {"status": result.status, "J": result.J_bound,
                        "from": result.best.label if result.best else None,
                        "J_transcription": result.best.J if result.best else None},
              "grid_check": None if result.grid is None else {
                  "substeps": result.grid.substeps, "J_grid": result.grid.J_grid, "J_halved_grid": result.grid.J_halved,
                  "relative_change": result.grid.relative_change, "tolerance": GRID_TOL,
                  "converged": result.grid.converged, "status": result.grid.status,
                  "iterations": result.grid.iterations, "wall_s": round(result.grid.wall_s, 3)},
              "solves": [{"warm_start": s.label, "status": s.status, "converged": s.converged,
                          "iterations": s.iterations, "wall_s": round(s.wall_s, 3), "J_transcription": s.J,
                          "J": s.J_exact}
                         for s in result.solves],
              "solve_wall_s_per_km": sum(s.wall_s for s in result.solves) / (problem.profile.length_m / 1000.0)}
    write_atomic(folder / RUN_YAML, dump_yaml(record), durable=True)
    if result.status == "grid_not_converged":
        change = result.grid.relative_change
        print(f"saq bound: {prefix}no bound reported: the grid has not converged (J changed by "
              + ("n/a: the halved grid's solve failed" if change is None else f"{100 * change:.3g} %")
              + f" with {result.grid.substeps} intervals per sample, over {100 * GRID_TOL:g} %); rerun with "
              f"--substeps {result.grid.substeps}")
        return
    if result.J_bound is None:
        print(f"saq bound: {prefix}no solve converged: no bound reported (run.yaml has each solve's status)")
        return
    print(f"saq bound: {prefix}J active {result.active.J:.6g} <= bound {result.J_bound:.6g} <= passive-optimal "
          f"{result.J_passive:.6g} (c = {result.passive_c_N_s_m:.1f} N s/m); the transcription's J {result.best.J:.6g}"
          + ("" if result.grid is None else f"; on the halved grid J changes by {100 * result.grid.relative_change:.3g} %"))
    for r in result.laws:
        eff = result.efficiency(r.J)
        print(f"saq bound: {prefix}{r.law:<11} J {r.J:.6g}, efficiency " + ("n/a" if eff is None else f"{eff:.3f}")
              + ("" if r.in_set else f" (outside the set: force on {100 * r.outside_share:.0f} % of the samples, "
                 f"stroke {r.stroke_m:.4g} m, force up to {r.force_max_N:.4g} N)"))
    print(f"saq bound: {prefix}wrote {folder}/{BOUND_CSV}, {OPTIMAL_CSV}, {FIGURE} and {RUN_YAML}")


def _run_periodic(args: argparse.Namespace, params: Any, laws: list[Any]) -> int:
    """``--omega``: the periodic limit per frequency (``periodic_limit``), each law's exact
    sweep, ``limit.csv`` rewritten as each frequency is done, ``limit.png``, ``run.yaml``."""
    from saq_plant.model.steady import log_omegas, sweep
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import IPOPT_OPTIONS
    from saq_sweep.bound.periodic import PERIODIC_INTERVALS, periodic_limit
    from saq_sweep.io.runyaml import dump_yaml
    from saq_sweep.plots.bound import plot_limit

    start, stop, n = args.omega
    omegas = log_omegas(start, stop, n)
    c_min, c_max = params.c_from_zeta(args.zeta_min), params.c_from_zeta(args.zeta_max)
    head = {"command": "saq bound --omega", "car": params.as_dict(), "omega_rad_s": [float(w) for w in omegas],
            "c_min_N_s_m": c_min, "c_max_N_s_m": c_max, "objective": "T_acc = max|x1''| / (A w) (epigraph)",
            "laws": [c.name for c in laws],
            "solver": {"name": "ipopt (casadi)", "options": dict(IPOPT_OPTIONS),
                       "transcription": f"trapezoidal collocation, {PERIODIC_INTERVALS} intervals per period, "
                                        "periodic boundary condition, c piecewise constant"}}
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / RUN_YAML, dump_yaml({**head, "completed": False, "versions": versions()}), durable=True)
    rows = ["omega_rad_s,T_acc_limit,T_acc_passive_best,c_passive_best_N_s_m,status,iterations"]
    limits = []
    for w in omegas:
        lim = periodic_limit(params, float(w), c_min, c_max)
        limits.append(lim)
        rows.append(f"{lim.omega_rad_s!r},{_fmt(lim.T_acc)},{lim.T_acc_passive_best!r},{lim.c_passive_best_N_s_m!r},"
                    f"{lim.status},{lim.iterations}")
        write_atomic(args.out / LIMIT_CSV, "\n".join(rows) + "\n")  # as each frequency is done
        print(f"saq bound: w = {w:.4g} rad/s: limit " + (f"T_acc {lim.T_acc:.5g}" if lim.T_acc is not None else
              f"{lim.status} (no number)") + f", best passive {lim.T_acc_passive_best:.5g}", flush=True)
    curves = []
    for choice in laws:
        t = sweep(params, choice.build(params), omegas, 0.01, label=choice.name)
        write_atomic(args.out / f"{choice.name}_transmissibility.csv", t.to_csv())
        curves.append(t)

    plot_limit(omegas, [x.T_acc for x in limits], [x.T_acc_passive_best for x in limits], curves,
               args.out / LIMIT_FIGURE, natural_frequencies_rad_s=params.natural_frequencies_rad_s(),
               title=f"{params.name}: the periodic semi-active limit of T_acc, c(t) in [{c_min:.0f}, {c_max:.0f}] N s/m\n"
                     "(a law whose force leaves that range, e.g. type 1's force sky-hook, is not bounded by it)")
    record = {**head, "completed": True, "versions": versions(),
              "frequencies": [{"omega_rad_s": x.omega_rad_s, "status": x.status, "converged": x.converged,
                               "iterations": x.iterations, "wall_s": round(x.wall_s, 3), "T_acc": x.T_acc}
                              for x in limits]}
    write_atomic(args.out / RUN_YAML, dump_yaml(record), durable=True)
    bad = [x for x in limits if not x.converged]
    print(f"saq bound: wrote {args.out}/{LIMIT_CSV}, {LIMIT_FIGURE}, the laws' CSVs and {RUN_YAML}"
          + (f"; {len(bad)} frequencies did not converge (no number)" if bad else ""))
    return 1 if bad else 0
