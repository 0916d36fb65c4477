"""``saq road`` and ``saq road-study``: a law (and others beside it) on an ISO 8608 road or a
discrete event, and every law on ISO 8608 roads (comfort against road holding)."""

from __future__ import annotations

import argparse
from pathlib import Path

from saq_plant.model.params import DEFAULT_PRESET
from saq_sweep.cli.common import (CliError, add_car_options, add_graph_options, add_law_options, check_out, count,
                                  graph_settings, law_choice, law_options_record, positive, resolve_params, road_spec,
                                  versions)

__all__ = ["register_road", "run_road", "register_road_study", "run_road_study"]


# ----------------------------------------------------------------------------- saq road


def register_road(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "road", help="ride a law over an ISO 8608 road or a bump/pothole/step: ISO 2631-1 comfort, travel, tire load",
        description="The car at a constant speed over a road profile (saq_plant.model.road), integrated exactly; "
                    "metrics of saq_sweep.analysis.ride per law.")
    p.add_argument("--engine", choices=("ideal", "graph"), default="ideal",
                   help="ideal: the exact event-driven engine; graph: plant/controller/road ROS 2 nodes in "
                        "lockstep, the ride recorded in DIR/bags/<law>/ and read back from there")
    add_law_options(p)
    add_car_options(p, default_preset=DEFAULT_PRESET)
    p.add_argument("--road", type=road_spec, required=True, metavar="SPEC",
                   help="iso8608:CLASS (A-H) | bump:H_M:L_M | pothole:D_M:L_M | step:H_M")
    p.add_argument("--speed", type=positive("speed"), required=True, help="vehicle speed in m/s")
    span = p.add_mutually_exclusive_group(required=True)
    span.add_argument("--length", type=positive("length"), help="road length in m")
    span.add_argument("--duration", type=positive("duration"), help="ride duration in s (length = speed x duration)")
    p.add_argument("--seed", type=count("seed"), default=0, help="random-phase seed of an ISO 8608 profile (default 0)")
    p.add_argument("--dx", type=positive("dx"), default=None,
                   help="profile sample spacing in m (default 0.025; graph engine: a whole number of control periods "
                        "at the speed, default the largest such multiple not over 0.025)")
    p.add_argument("--also", default="", metavar="LAWS",
                   help="comma-separated laws ridden on the same road at their default gains, compared in "
                        "metrics.csv and the bar chart")
    add_graph_options(p)
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.set_defaults(func=run_road)
    return p


def run_road(args: argparse.Namespace) -> int:
    """Parse the flags into a ``RoadRequest``, ride it, print each law's metrics."""
    from saq_sweep.runs.road import RoadRequest, run_road as ride_request

    check_out(args.out)
    request = RoadRequest(
        out=args.out, params=resolve_params(args), choice=law_choice(args), road=args.road, speed_m_s=args.speed,
        length_m=args.length if args.length is not None else args.speed * args.duration, seed=args.seed,
        dx_m=args.dx, engine=args.engine, also=tuple(s.strip() for s in args.also.split(",") if s.strip()),
        graph=graph_settings(args),
        law_options=law_options_record(args))
    record = ride_request(request, versions=versions)
    for r in record["runs"]:
        if r["status"] == "ok":
            m = r["metrics"]
            print(f"saq road: {r['law']:<11} a_w {m['rms_acc_wk_m_s2']:.4g} m/s², VDV {m['vdv_m_s1_75']:.4g}, "
                  f"susp max {m['max_susp_m'] * 1e3:.3g} mm, tire force RMS/static {m['tire_force_ratio']:.3g}")
        else:
            print(f"saq road: {r['law']:<11} {r['status']}: {r['reason']}")
    print(f"saq road: wrote {args.out}/metrics.csv, time_history.csv, run.yaml and plots")
    return 0


# ----------------------------------------------------------------------------- saq road-study


def _list(kind: type, name: str):  # type: ignore[no-untyped-def]
    def parse(text: str):  # type: ignore[no-untyped-def]
        try:
            vals = [kind(s) for s in text.split(",") if s.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a comma-separated list of {name} (got {text!r})") from None
        if not vals:
            raise argparse.ArgumentTypeError(f"expected at least one {name}")
        return vals
    return parse


def register_road_study(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser("road-study", help="every law on ISO 8608 roads: comfort vs road holding, rankings",
                              description="Rides every law of saq compare over one seeded ISO 8608 profile per "
                                          "class and speed (exact engine) and compares the thesis laws' ranking "
                                          "with the one their harmonic sweeps predict.")
    add_car_options(p, default_preset=DEFAULT_PRESET)
    p.add_argument("--classes", type=_list(str, "classes"), default=list("ABCDE"), help="ISO 8608 classes (A,B,...)")
    p.add_argument("--speeds", type=_list(float, "speeds"), default=[10.0, 20.0, 30.0, 40.0], help="speeds in m/s")
    p.add_argument("--duration", type=positive("duration"), default=60.0, help="seconds per ride (default 60)")
    p.add_argument("--seed", type=int, default=1, help="profile seed (default 1)")
    p.add_argument("--jobs", type=int, default=0, help="worker processes (0: one per CPU)")
    p.add_argument("--out", type=Path, required=True, help="output folder (must not exist or be empty)")
    p.set_defaults(func=run_road_study)
    return p


def run_road_study(args: argparse.Namespace) -> int:
    from saq_plant.shared.atomic import write_atomic
    from saq_plant.model.road import ROAD_CLASSES

    from saq_sweep.runs.forkmap import default_jobs, fork_imap
    from saq_sweep.runs.progress_bar import tracked
    from saq_sweep.analysis.road_study import plot_road_study, rankings, road_study, road_study_csv, road_study_markdown
    from saq_sweep.io.runyaml import dump_yaml

    check_out(args.out)
    classes = [c.upper() for c in args.classes]
    bad = [c for c in classes if c not in ROAD_CLASSES]
    if bad:
        raise CliError(f"--classes: unknown ISO 8608 class(es) {', '.join(bad)} (A-H)")
    if "C" not in classes:
        raise CliError("--classes: must include C (the table, the figure and the rankings are on class C)")
    if any(not (v > 0) for v in args.speeds):
        raise CliError(f"--speeds: every speed must be > 0 m/s (got {args.speeds})")
    if args.jobs < 0 or args.seed < 0:
        raise CliError("--jobs: must be >= 0" if args.jobs < 0 else "--seed: must be >= 0")
    params = resolve_params(args)
    if params.friction_N > 0:
        raise CliError("--friction: the study rides laws (ADD, SH-ADD, PDD) that refuse guide friction")
    jobs = args.jobs or default_jobs()
    study = road_study(params, classes, args.speeds, args.duration, args.seed,
                       map_fn=lambda f, xs: tracked(fork_imap(f, xs, jobs), len(xs), "saq road-study"))
    args.out.mkdir(parents=True, exist_ok=True)
    text = "# Every law on ISO 8608 roads\n\n" + road_study_markdown(study)
    write_atomic(args.out / "road_study.csv", road_study_csv(study))
    write_atomic(args.out / "road_study.md", text)
    plot_road_study(study, args.out / "road_study.png")
    record = {"command": "saq road-study", "params": params.as_dict(), "classes": classes, "speeds_m_s": args.speeds,
              "duration_s": args.duration, "seed": args.seed,
              "cases": [{"key": c.key, "law": c.law, "gains": dict(c.gains), "role": c.role} for c in study.cases],
              "rankings": {f"{v:g}": dict(zip(("road", "sweep"), rankings(study, v))) for v in study.speeds_m_s},
              "sweep_prediction_rms_acc_wk_m_s2": {f"{k}@{v:g}": r for (k, v), r in study.sweep_rms.items()},
              "failed": [{"case": r.case, "class": r.road_class, "speed_m_s": r.speed_m_s, "status": r.status}
                         for r in study.runs if r.metrics is None],
              "versions": versions()}
    write_atomic(args.out / "run.yaml", dump_yaml(record))
    print(text, end="")
    print(f"saq road-study: wrote {args.out}/road_study.csv, road_study.md, road_study.png, run.yaml")
    return 0
