"""``saq validate`` and ``saq replay-check``: a recording against the model (its base motion
replayed, Figs. 4.24-4.39) and against the unchanged controller node."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_plant.shared.protocol import CONTROL_RATE_HZ
from saq_sweep.cli.common import (CliError, add_graph_options, add_recording_options, graph_options, nonneg,
                                  recording_setup, versions)

__all__ = ["register_validate", "run_validate", "register_replay_check", "run_replay_check"]


# ----------------------------------------------------------------------------- saq validate


def register_validate(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "validate", help="replay a recording's base motion through the node graph and compare",
        description="Model validation: the steady segments of BAG (omega, amplitude fitted to the recorded base "
                    "displacement) drive the plant/controller/sweep graph; writes measured and model "
                    "transmissibility CSVs, their relative difference, and overlaid plots.")
    add_recording_options(p, mapping_required=False)
    add_graph_options(p, control_rate_default=CONTROL_RATE_HZ)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run_validate)
    return p


def run_validate(args: argparse.Namespace) -> int:
    from saq_plant.shared.atomic import write_atomic

    from saq_sweep.analysis.validate import validate_model

    params, law, mapping = recording_setup(args)  # the model runs on the node graph
    # BagError, ReportError and MappingError name their parameter; cli.main prints them
    v = validate_model(args.bag, params, law, args.out, mapping=mapping, options=graph_options(args))
    write_atomic(args.out / "measured_transmissibility.csv", v.measured.to_csv())
    write_atomic(args.out / "model_transmissibility.csv", v.model.to_csv())
    lines = ["omega_rad_s,rel_diff_T_acc,rel_diff_T_susp,rel_diff_T_tire"]
    diffs = [v.relative_difference(a) for a in ("T_acc", "T_susp", "T_tire")]
    for i, w in enumerate(v.measured.omega_rad_s):
        lines.append(",".join([repr(float(w))] + ["" if d[i] != d[i] else repr(float(d[i])) for d in diffs]))
    write_atomic(args.out / "model_vs_measured.csv", "\n".join(lines) + "\n")
    print(f"saq validate: amplitude {v.amplitude_m * 1e3:.3f} mm (segment spread {v.amplitude_spread:.1%}); "
          f"outputs in {args.out.resolve()}")
    return 0


# ----------------------------------------------------------------------------- saq replay-check


def register_replay_check(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "replay-check", help="run the controller node on a recording's measurements and compare with its damper",
        description="Replays BAG's mapped channels as /saq/measurements to the controller node (lockstep) and "
                    "compares its commands with the damper setting BAG recorded: agreement, switch-time "
                    "differences and switches per period per frequency; writes replay_check.csv, "
                    "commands.csv, replay_check.yaml and replay_check.png.")
    add_recording_options(p, mapping_required=True)
    p.add_argument("--input-filter", dest="input_filter", type=nonneg("input-filter"), action="append",
                   metavar="HZ", help="cut-off of the controller's first-order input low-pass filter in Hz "
                   "(0: off; repeat to compare several in one run; default 0)")
    p.add_argument("--switch-time", dest="switch_time", type=nonneg("switch-time"), default=None,
                   help="the valve's switching time in s for the modelled valve (default: the preset's "
                        "hardware, rig 0.18)")
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run_replay_check)
    return p


def run_replay_check(args: argparse.Namespace) -> int:
    import math

    from saq_plant.shared.atomic import write_atomic
    from saq_plant.model.params import hardware_profile

    from saq_sweep.analysis.replaycheck import check_csv, compare, controller_values, plot_check, read_measurements
    from saq_sweep.io.runyaml import dump_yaml

    params, law, mapping = recording_setup(args)
    filters = args.input_filter or [0.0]
    if len(set(filters)) != len(filters):
        raise CliError("--input-filter: each cut-off once")
    switch = hardware_profile(params.name).switch_time_s if args.switch_time is None else args.switch_time
    meas = read_measurements(args.bag, mapping)  # BagError, ReportError, MappingError: cli.main
    if not meas.segments:
        raise CliError(f"bag: {args.bag}: no frequency segment found in its base displacement")
    from saq_sweep.nodes.replay_check import run_controller_on

    runs: dict[str, Any] = {}
    summary: list[dict[str, Any]] = []
    for hz in filters:
        label = "no filter" if hz == 0 else f"low-pass {hz:g} Hz"
        command = run_controller_on(meas, controller_values(law, params, hz))
        rows, valve = compare(meas, command, switch)
        runs[label] = (rows, command, valve)
        n = sum(r.samples for r in rows)
        summary.append({
            "input_filter_hz": float(hz), "label": label,
            "agreement_command": sum(r.agreement_command * r.samples for r in rows) / n,
            "agreement_valve": sum(r.agreement_valve * r.samples for r in rows) / n,
            "switches_per_period_command": {f"{r.omega_rad_s / (2 * math.pi):.3g} Hz": r.switches_command
                                            for r in rows},
            "switches_per_period_valve": {f"{r.omega_rad_s / (2 * math.pi):.3g} Hz": r.switches_valve
                                          for r in rows},
        })
    args.out.mkdir(parents=True, exist_ok=True)
    for (label, (rows, _c, _v)), hz in zip(runs.items(), filters):
        name = "replay_check.csv" if len(filters) == 1 else f"replay_check_filter_{hz:g}hz.csv"
        write_atomic(args.out / name, check_csv(rows))
    t = meas.t_ns * 1e-9
    head = ["t_s", "recorded"] + [f"{k}_{lab.replace(' ', '_')}" for lab in runs for k in ("command", "valve")]
    lines = [",".join(head)]
    rec = meas.recorded_at(t)
    cols = [rec] + [a for (_r, c, v) in runs.values() for a in (c, v)]
    for i in range(len(t)):
        lines.append(",".join([repr(float(t[i]))] + ["" if math.isnan(c[i]) else str(int(c[i])) for c in cols]))
    write_atomic(args.out / "commands.csv", "\n".join(lines) + "\n")
    plot_check(runs, meas, args.out / "replay_check.png",
               title=f"{args.bag.name}: {law.name} controller node on the recorded measurements vs the "
                     f"recorded damper (valve {switch:g} s)")
    write_atomic(args.out / "replay_check.yaml", dump_yaml({
        "command": "saq replay-check", "bag": str(args.bag), "mapping": str(args.mapping), "law": law.name,
        "law_gains": {k: float(v) for k, v in law.build(params).gains().items()}, "preset": params.name,
        "switch_time_s": float(switch), "samples": int(len(t)), "segments": len(meas.segments),
        "controller": {"switch_timing": "sampled", "v1_source": "accelerometer",
                       "rate": "the bag's sample times (its DAQ rate per frequency)"},
        "runs": summary, "versions": versions()}))
    for s in summary:
        print(f"saq replay-check: {s['label']}: command agrees with the recorded setting "
              f"{s['agreement_command']:.1%} of samples, modelled valve {s['agreement_valve']:.1%}")
    print(f"saq replay-check: outputs in {args.out.resolve()}")
    return 0
