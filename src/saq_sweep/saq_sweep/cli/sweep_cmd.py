"""``saq sweep``: a transmissibility sweep with the ideal engine or the node graph.

Writes ``DIR/transmissibility.csv`` and ``DIR/run.yaml`` (and, with ``--history``, one
steady-state period per requested frequency); the README's "saq sweep" is the contract.
Rows reach the CSV as each frequency finishes and ``--resume`` continues an interrupted
run (``saq_sweep.io.progress``).
Module top level: the standard library and ``.common`` only.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_sweep.cli.common import (CliError, add_car_options, add_graph_options, add_law_options, check_out, law_choice,
                     law_options_record, nonneg, omega_spec, positive, require_graph_law, resolve_params, versions)

__all__ = ["register", "run", "history_csv"]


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


def history_csv(hist: Any) -> str:
    """One steady-state period (``steady.TimeHistory``) as CSV."""
    cols = [
        ("t_s", hist.t_s), ("x1ddot_m_s2", hist.x1ddot_m_s2), ("z_m", hist.z_m), ("vr_m_s", hist.vr_m_s),
        ("phi", hist.phi), ("fd_N", hist.fd_N), ("fd_ref_N", hist.fd_ref_N), ("rf_N", hist.rf_N),
        ("x1_m", hist.x1_m), ("x2_m", hist.x2_m), ("x3_m", hist.x3_m), ("locked", hist.locked.astype(int)),
    ]
    lines = [",".join(c for c, _ in cols)]
    for i in range(len(hist.t_s)):
        lines.append(",".join(repr(float(v[i])) if c != "locked" else str(int(v[i])) for c, v in cols))
    return "\n".join(lines) + "\n"


def law_stage_record(law: Any, results: Any) -> dict[str, Any]:
    """``run.yaml``'s ``law_derived`` (what the law computed from the car: K1, the LQR
    gain), for laws that name their stages ``stage_fractions`` per converged frequency
    -- for ADD and SH-ADD the ``demand`` share is the Filippov sliding on
    x1'' = -alpha x1' (``saq_controller.laws.clipped``) -- and, where an on-off law
    slides on a switching surface (type 2 on x1' = 0), ``sliding``: the surface and the
    share of the period per frequency."""
    out: dict[str, Any] = {}
    derived = law.derived()
    if derived:
        out["law_derived"] = derived
    rows = [{"omega_rad_s": float(r.omega_rad_s), **{k: float(v) for k, v in r.stage_fractions.items()}}
            for r in results if getattr(r, "stage_fractions", None)]
    if rows:
        out["stage_fractions"] = rows
    sliding = [{"omega_rad_s": float(r.omega_rad_s), "surface": r.sliding_surface,
                "fraction_of_period": float(r.sliding_fraction)}
               for r in results if getattr(r, "sliding_fraction", 0.0) > 0.0]
    if sliding:
        out["sliding"] = sliding  # on-off Filippov sliding: the limit of infinitely fast switching
    return out


def subharmonic_record(results: Any) -> dict[str, Any]:
    """``run.yaml``'s ``subharmonics``: each converged frequency whose response repeats
    only after m > 1 excitation periods, with m and the m-period map's Floquet radius."""
    rows = [{"omega_rad_s": float(r.omega_rad_s), "period_multiple": int(r.period_multiple),
             "floquet_radius": float(r.floquet_radius)}
            for r in results if r.converged and getattr(r, "period_multiple", 1) > 1]
    return {"subharmonics": rows} if rows else {}


#: ``run.yaml`` keys whose flag is not ``--`` + the key with dashes (the resume check).
_FLAGS = {"engine": "--engine", "law": "--law", "omega": "--omega", "amplitude_m": "--amplitude",
          "history": "--history", "control_rate_hz": "--control-rate", "switch_time_s": "--switch-time",
          "friction_N": "--friction"}


def _flag(path: str) -> str:
    """The command-line flag behind a dotted ``run.yaml`` key (``options.zeta`` -> ``--zeta``)."""
    parts = path.split(".")
    if parts[0] == "params":
        return "--friction" if parts[-1] == "friction_N" else "--preset/--params"
    key = parts[1] if parts[0] == "options" and len(parts) > 1 else parts[0]
    return _FLAGS.get(key, "--" + key.replace("_", "-"))


def _resume_state(out: Path, now: dict[str, Any]) -> tuple[list[Any], list[Any]]:
    """The finished results and the earlier ``resumed`` entries of the interrupted run in
    ``out``; a CliError naming the first option that differs from ``now``."""
    from saq_sweep.io.progress import ResumeError, read_journal, recorded_run

    try:
        recorded = recorded_run(out, "saq sweep", now)
    except ResumeError as exc:
        if len(exc.args) > 1:  # an option differs: name its flag
            key = exc.args[1]
            raise CliError(f"{_flag(key)}: {exc.args[0]}") from None
        raise CliError(str(exc.args[0])) from None
    if recorded.get("completed", False):
        raise _Complete()
    return read_journal(out), list(recorded.get("resumed") or [])


class _Complete(Exception):
    """``--resume`` of a run that completed: nothing to do."""


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except _Complete:
        print(f"saq sweep: {args.out} is complete (run.yaml: completed: true); nothing to resume")
        return 0


def _run(args: argparse.Namespace) -> int:
    from saq_plant.shared.atomic import write_atomic
    from saq_plant.model.signals import friction_refusal

    from saq_sweep.io.runyaml import dump_yaml  # not PyYAML: its import alone is ~12 ms of start-up
    from saq_plant.model.steady import (DEFAULT_MAX_PERIODS, Transmissibility, log_omegas, steady_state, sweep_iter,
                                        sweep_order)
    from saq_sweep.analysis.windows import WindowCriteria

    from saq_sweep.io.progress import CSV_NAME, JOURNAL_NAME, RUN_YAML, RowSink, orbit_record

    if not args.resume:
        check_out(args.out)  # an existing non-empty --out is never overwritten
    params = resolve_params(args)
    choice = law_choice(args)
    law = choice.build(params)
    start, stop, n = args.omega
    max_periods = DEFAULT_MAX_PERIODS if args.max_periods is None else args.max_periods
    min_segment_s = WindowCriteria().min_segment_s if args.min_segment_s is None else args.min_segment_s
    if args.jobs < 0:
        raise CliError(f"--jobs: must be >= 0 (got {args.jobs})")
    if args.probe < 0:
        raise CliError(f"--probe: must be >= 0 (got {args.probe})")
    if args.engine == "graph" and args.probe:
        raise CliError("--probe: ideal engine only (the graph's plant starts each frequency from rest or from "
                       "the state the previous one left, --start)")
    start_mode = args.start or "rest"
    if args.engine == "graph" and args.resume and start_mode != "rest":
        raise CliError(f"--resume: a graph stepped sine (--start {start_mode}) cannot be continued: the plant's "
                       "state at the interruption is gone; run it again")
    if max_periods < 2:
        raise CliError(f"--max-periods: must be >= 2 (got {max_periods})")
    if args.steps_per_period is not None and args.steps_per_period < 8:
        raise CliError(f"--steps-per-period: must be >= 8 (got {args.steps_per_period})")
    refusal = friction_refusal(law) if params.friction_N > 0 else None
    if refusal is not None:
        raise CliError(f"--friction: {refusal}")
    omegas = sweep_order(log_omegas(start, stop, n), start_mode)
    if args.engine == "graph":
        require_graph_law(choice, "--engine")
    options_record: dict[str, Any] = {
        **law_options_record(args),
        "zero_finder": args.zero_finder, "steps_per_period": args.steps_per_period,
        "max_periods": max_periods, "amplitude_m": args.amplitude,
        "omega": {"start_rad_s": start, "stop_rad_s": stop, "n": n, "spacing": "log"},
        "history": [float(w) for w in args.history],
    }
    options_record["start"] = start_mode
    if args.engine == "ideal":
        options_record["probe"] = args.probe
    if args.engine == "graph":  # as given (None: the preset's hardware decides)
        options_record.update(control_rate_hz=args.control_rate, switch_time_s=args.switch_time,
                              switch_timing=args.switch_timing, v1_source=args.v1_source,
                              min_segment_s=min_segment_s)
    head: dict[str, Any] = {"engine": args.engine, "law": args.law,
                            "law_gains": {k: float(v) for k, v in law.gains().items()},
                            "options": options_record, "params": params.as_dict()}
    done: list[Any] = []
    resumed: list[Any] = []
    if args.resume:
        done, resumed = _resume_state(args.out, head)
        done = done[:n]
        if any(r.omega_rad_s != w for r, w in zip(done, omegas)):
            raise CliError(f"--resume: {args.out / JOURNAL_NAME} does not match --omega (its frequencies differ)")
    todo = omegas[len(done):]
    bag_name = ""
    if args.engine == "graph" and todo:
        from saq_sweep.io.bags import free_bag_name

        bag_name = free_bag_name(args.out, "bag")
    if args.resume:
        resumed.append({"from_frequency": len(done), "omega_rad_s": todo[0] if todo else None,
                        **({"bag": bag_name} if bag_name else {})})
    record_head = {
        "command": "saq sweep",
        "completed": False,
        **head,
        "omega1_rad_s": params.omega1_rad_s,
        "omega2_rad_s": params.omega2_rad_s,
        "natural_frequencies_rad_s": list(params.natural_frequencies_rad_s()),
    }
    if resumed:
        record_head["resumed"] = resumed  # each continuation: where it started (and its bag)
    # Written first, as incomplete, and replaced at the end: a killed run says so.
    write_atomic(args.out / RUN_YAML, dump_yaml({**record_head, "versions": versions()}), durable=True)
    from saq_sweep.runs.progress_bar import Progress

    with RowSink(args.out, done) as sink, Progress(len(todo), f"saq sweep {args.law}", unit="ω") as bar:
        def finished(r: Any) -> None:
            sink.append(r)
            bar.step(f"ω = {r.omega_rad_s:.4g} rad/s {r.status}")

        if args.engine == "graph":
            from saq_sweep.nodes.graph import graph_sweep_record  # ROS imports only for the graph engine
            from saq_sweep.cli.common import graph_options

            options = graph_options(args, max_periods=max_periods, min_segment_s=min_segment_s,
                                    start="rest" if start_mode == "rest" else "continuous")
            result, extra = graph_sweep_record(params, choice, todo, args.amplitude, options, args.out,
                                               bag_name=bag_name or "bag", on_result=finished, earlier=done)
        else:
            from saq_sweep.runs.forkmap import default_jobs, fork_imap

            kw: dict[str, Any] = dict(zero_finder=args.zero_finder, max_periods=max_periods,
                                      steps_per_period=args.steps_per_period, probe=args.probe)
            if start_mode == "rest":
                def solve(w: float) -> Any:
                    return next(sweep_iter(params, law, [w], args.amplitude, **kw))

                for r in fork_imap(solve, todo, args.jobs or default_jobs()):  # in order, each as soon as known
                    finished(r)
            else:  # a stepped sine: one frequency after the other, each from the state the last one left
                for r in sweep_iter(params, law, todo, args.amplitude, start=start_mode,
                                    previous=done[-1] if done else None, **kw):
                    finished(r)
            result = Transmissibility.from_results(sink.results, label=args.law)
            extra = {}
        files: dict[str, str] = {}
        for w in args.history:
            # A stepped sine's history starts where the sweep's own row at w ended (its orbit).
            same = [r for r in result.results if r.omega_rad_s == float(w) and r.final_state]
            frm = same[0].final_state if start_mode != "rest" and same else "rest"
            r = steady_state(params, law, float(w), args.amplitude, zero_finder=args.zero_finder, start=frm,
                             max_periods=max_periods, steps_per_period=args.steps_per_period, history=True)
            name = f"history_omega_{w:g}.csv"
            files[name] = history_csv(r.history) if r.history is not None else f"# status {r.status}: {r.reason}\n"
        orbit_rows = [{"omega_rad_s": float(r.omega_rad_s), "orbits": [orbit_record(o) for o in r.orbits]}
                      for r in result.results] if args.engine == "ideal" and args.probe else []
        notes = [
            {"omega_rad_s": float(r.omega_rad_s), "status": r.status, "reason": r.reason}
            for r in result.results if r.status != "converged"
        ]
        run_record = {
            **record_head,
            "completed": True,
            "converged": int(sum(1 for s in result.status if s == "converged")),
            "not_converged_notes": notes,
            **law_stage_record(law, result.results),
            **subharmonic_record(result.results),
            **({"orbits": orbit_rows} if orbit_rows else {}),
            "versions": versions(),
            **extra,
        }
        for name, text in files.items():
            write_atomic(args.out / name, text)
        write_atomic(args.out / RUN_YAML, dump_yaml(run_record), durable=True)
        sink.finish()
    again = f"; {len(done)} kept from the interrupted run" if args.resume else ""
    print(f"saq sweep: wrote {args.out / CSV_NAME} and {args.out / RUN_YAML} "
          f"({run_record['converged']}/{n} frequencies converged{again})")
    return 0
