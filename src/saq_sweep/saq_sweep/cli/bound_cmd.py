"""``saq bound``: the clairvoyant semi-active optimum on a road and every law's distance
to it (``saq_sweep.bound``)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from saq_plant.model.params import DEFAULT_PRESET
from saq_sweep.cli.common import (CliError, add_car_options, check_out, count, nonneg, omega_spec, positive, resolve_params,
                                  road_spec, versions)

__all__ = ["register", "run"]

BOUND_CSV = "bound.csv"
OPTIMAL_CSV = "optimal.csv"
FIGURE = "bound.png"
LIMIT_CSV = "limit.csv"
LIMIT_FIGURE = "limit.png"
RUN_YAML = "run.yaml"
#: The laws drawn above the periodic limit by default (the thesis' Fig. 3.25 set and type 4).
LIMIT_LAWS = "passive,type1,type2star,type4"


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "bound", help="the best any semi-active damper can do on a road (clairvoyant optimum), and each law's "
                      "efficiency against it",
        description="Solve for the damper schedule c(t) in [c_min, c_max] that minimises J = (1/T) int [x1''^2 + "
                    "rho_t (K2 zt/m1)^2 + rho_z (w1^2 z)^2] dt with full knowledge of the road (CasADi + IPOPT), "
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
    p.add_argument("--seed", type=count("seed"), default=0, help="random-phase seed of an ISO 8608 profile (default 0)")
    p.add_argument("--dx", type=positive("dx"), default=0.02,
                   help="profile sample spacing in m (default 0.02: 1 kHz at 20 m/s)")
    p.add_argument("--zeta-min", type=nonneg("zeta-min"), default=0.05,
                   help="softest damper, as a damping ratio: c_min = 2 zeta_min w1 m1 (default 0.05)")
    p.add_argument("--zeta-max", type=positive("zeta-max"), default=2.0,
                   help="firmest damper, as a damping ratio: c_max = 2 zeta_max w1 m1 (default 2)")
    p.add_argument("--rho-t", type=nonneg("rho-t"), default=0.1,
                   help="weight on the dynamic tyre force, as (K2 zt / m1)^2 (default 0.1, as the LQR laws)")
    p.add_argument("--rho-z", type=nonneg("rho-z"), default=1.0,
                   help="weight on the suspension deflection, as (w1^2 z)^2 (default 1, as the LQR laws)")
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
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.set_defaults(func=run)
    return p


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
    from saq_plant.model.road import RoadError, make_profile
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import (IPOPT_MAX_ITER, IPOPT_TOL, BoundProblem, bound_on_road, bound_receding,
                                     exact_objective)
    from saq_sweep.io.runyaml import dump_yaml

    check_out(args.out)
    if args.zeta_max <= args.zeta_min:
        raise CliError(f"zeta-max: must be > zeta-min {args.zeta_min:g} (got {args.zeta_max:g})")
    params = resolve_params(args)
    if args.omega is not None:
        for flag, value in (("speed", args.speed), ("length", args.length), ("duration", args.duration),
                            ("substeps", None if args.substeps == 1 else args.substeps), ("horizon", args.horizon)):
            if value is not None:
                raise CliError(f"{flag}: only with --road (--omega sweeps the harmonic base)")
        return _run_periodic(args, params, _laws(args.laws or LIMIT_LAWS))
    if args.speed is None:
        raise CliError("speed: required with --road")
    if args.length is None and args.duration is None:
        raise CliError("length: --length or --duration is required with --road")
    laws = _laws(args.laws or "all")
    length = args.length if args.length is not None else args.speed * args.duration
    try:
        profile = make_profile(args.road, length, args.seed, dx_m=args.dx)
    except RoadError as exc:
        raise CliError(str(exc)) from None
    problem = BoundProblem(params, profile, args.speed, params.c_from_zeta(args.zeta_min),
                           params.c_from_zeta(args.zeta_max), rho_t=args.rho_t, rho_z=args.rho_z,
                           substeps=args.substeps)
    head = {"command": "saq bound", "problem": problem.as_dict(), "laws": [c.name for c in laws],
            "solver": {"name": "ipopt (casadi)", "tol": IPOPT_TOL, "max_iter": IPOPT_MAX_ITER,
                       "transcription": "trapezoidal collocation, c piecewise constant per interval"}}
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / RUN_YAML, dump_yaml({**head, "completed": False, "versions": versions()}), durable=True)
    say = (lambda msg: print(f"saq bound: {msg}", flush=True))
    if args.horizon is not None:
        head["receding_horizon"] = {"window_s": args.horizon, "preview_s": args.preview}
        result = bound_receding(problem, laws, args.horizon, args.preview, progress=say)
    else:
        result = bound_on_road(problem, laws, progress=say)

    rows = ["name,kind,J,efficiency,in_set,outside_share,status"]
    rows.append(f"active-optimum,active,{_fmt(result.active.J)},,False,,{result.active.status}")
    best_status = result.best.status if result.best is not None else "not_converged"
    rows.append(f"sa-bound,bound,{_fmt(result.J_bound)},1.0,True,0.0,{best_status}")
    rows.append(f"passive-optimal,passive,{_fmt(result.J_passive)},0.0,True,0.0,ok")
    for r in result.laws:
        rows.append(f"{r.law},law,{_fmt(r.J)},{_fmt(result.efficiency(r.J))},{r.in_set},{r.outside_share!r},ok")
    files = {BOUND_CSV: "\n".join(rows) + "\n"}
    resim = None
    if result.best is not None:
        import numpy as np

        best = result.best
        resim, _ = exact_objective(problem, best.c_N_s_m)
        t = np.arange(problem.n_intervals + 1) * problem.h_s
        c = np.append(best.c_N_s_m, np.nan)
        f = np.append(best.force_N, np.nan)
        lines = ["t_s,c_N_s_m,force_N,z_m,zt_m,v1_m_s,v2_m_s"]
        lines += [",".join(_fmt(v) for v in (t[k], c[k], f[k], *best.states[k])) for k in range(len(t))]
        files[OPTIMAL_CSV] = "\n".join(lines) + "\n"
    for name, text in files.items():
        write_atomic(args.out / name, text)
    from saq_sweep.plots.bound import plot_bound

    plot_bound(result, args.out / FIGURE)
    record = {**head, "completed": True, "versions": versions(),
              "active": {"status": result.active.status, "iterations": result.active.iterations,
                         "J": result.active.J},
              "passive_optimal": {"c_N_s_m": result.passive_c_N_s_m, "J": result.J_passive},
              "bound": {"J": result.J_bound, "from": result.best.label if result.best else None,
                        "J_resimulated_exact": resim},
              "solves": [{"warm_start": s.label, "status": s.status, "converged": s.converged,
                          "iterations": s.iterations, "wall_s": round(s.wall_s, 3), "J": s.J}
                         for s in result.solves],
              "solve_wall_s_per_km": sum(s.wall_s for s in result.solves) / (problem.profile.length_m / 1000.0)}
    write_atomic(args.out / RUN_YAML, dump_yaml(record), durable=True)
    if result.J_bound is None:
        print("saq bound: no solve converged: no bound reported (run.yaml has each solve's status)")
        return 1
    print(f"saq bound: J active {result.active.J:.6g} <= bound {result.J_bound:.6g} <= passive-optimal "
          f"{result.J_passive:.6g} (c = {result.passive_c_N_s_m:.1f} N s/m); re-simulated exactly {resim:.6g}")
    for r in result.laws:
        eff = result.efficiency(r.J)
        print(f"saq bound: {r.law:<11} J {r.J:.6g}, efficiency {eff:.3f}" + ("" if r.in_set else
              f" (force outside the set on {100 * r.outside_share:.0f} % of the samples)"))
    print(f"saq bound: wrote {args.out}/{BOUND_CSV}, {OPTIMAL_CSV}, {FIGURE} and {RUN_YAML}")
    return 0


def _run_periodic(args: argparse.Namespace, params: Any, laws: list[Any]) -> int:
    """``--omega``: the periodic limit per frequency (``periodic_limit``), each law's exact
    sweep, ``limit.csv`` rewritten as each frequency is done, ``limit.png``, ``run.yaml``."""
    from saq_plant.model.steady import log_omegas, sweep
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.bound.nlp import IPOPT_MAX_ITER, IPOPT_TOL, PERIODIC_INTERVALS, periodic_limit
    from saq_sweep.io.runyaml import dump_yaml
    from saq_sweep.plots.bound import plot_limit

    start, stop, n = args.omega
    omegas = log_omegas(start, stop, n)
    c_min, c_max = params.c_from_zeta(args.zeta_min), params.c_from_zeta(args.zeta_max)
    head = {"command": "saq bound --omega", "car": params.as_dict(), "omega_rad_s": [float(w) for w in omegas],
            "c_min_N_s_m": c_min, "c_max_N_s_m": c_max, "objective": "T_acc = max|x1''| / (A w) (epigraph)",
            "laws": [c.name for c in laws],
            "solver": {"name": "ipopt (casadi)", "tol": IPOPT_TOL, "max_iter": IPOPT_MAX_ITER,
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
