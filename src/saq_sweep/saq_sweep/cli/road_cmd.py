"""``saq road`` and ``saq road-study``: a law (and others beside it) on an ISO 8608 road or a
discrete event, and every law on ISO 8608 roads (comfort against road holding)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from saq_plant.model.params import DEFAULT_PRESET
from saq_plant.shared.protocol import CONTROL_RATE_HZ
from saq_sweep.cli.common import (CliError, add_car_options, add_graph_options, add_law_options, check_out, count,
                                  law_choice, law_options_record, positive, require_graph_law, resolve_params,
                                  versions)

__all__ = ["register_road", "run_road", "register_road_study", "run_road_study"]


# ----------------------------------------------------------------------------- saq road


def _road(text: str) -> Any:
    from saq_plant.model.road import RoadError, parse_road

    try:
        return parse_road(text)
    except RoadError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("road: ")) from None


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
    p.add_argument("--road", type=_road, required=True, metavar="SPEC",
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


def _history_csv(h: Any, aw: Any) -> str:
    import io

    import numpy as np

    cols = np.column_stack([h.t_s, h.x1_m, h.x2_m, h.x3_m, h.x1dot_m_s, h.x2dot_m_s, h.x1ddot_m_s2, aw, h.fd_N,
                            h.z_m, h.tire_m])
    buf = io.StringIO()
    buf.write("t_s,x1_m,x2_m,x3_m,x1dot_m_s,x2dot_m_s,x1ddot_m_s2,a_wk_m_s2,fd_N,susp_m,tire_m\n")
    np.savetxt(buf, cols, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def _road_drive(args: argparse.Namespace, length_m: float) -> Any:
    """The road node's configuration (``saq_sweep.nodes.road_drive``) for ``--engine graph``."""
    from saq_plant.model.road import RoadError, graph_grid

    from saq_sweep.nodes.road_drive import RoadDriveConfig

    rate = args.control_rate if args.control_rate is not None else CONTROL_RATE_HZ
    try:
        dx, m = graph_grid(args.speed, 1.0 / rate, args.dx)
    except RoadError as exc:
        text = str(exc)
        raise CliError("--" + text if text.startswith("dx:") else text) from None
    return RoadDriveConfig(args.road, float(args.speed), float(length_m), int(args.seed), dx, m, 1.0 / rate)


def _graph_ride(args: argparse.Namespace, params: Any, choice: Any, drive: Any, profile: Any
                ) -> tuple[Any, dict[str, Any]]:
    """One law's ride in the node graph: (the history read back from its bag, run.yaml's
    ``graph`` entry).  The bag is ``DIR/bags/<law>/``."""
    import numpy as np

    from saq_sweep.nodes.graph import run_road_graph
    from saq_sweep.io.road_bag import read_road_bag
    from saq_sweep.cli.common import graph_options

    bags = args.out / "bags"
    bags.mkdir(exist_ok=True)
    options = graph_options(args)
    run_road = run_road_graph(params, choice, drive, options=options, bag_dir=bags / choice.name)
    rb = read_road_bag(bags / choice.name)
    if not np.array_equal(rb.profile_m, profile.z_m):
        raise RuntimeError(f"the road recorded in {bags / choice.name} is not the profile of {args.road.label}")
    o = options.resolved(params)
    return rb.history, {
        "bag": f"bags/{choice.name}", "control_period_s": drive.plant_period_s,
        "periods_per_sample": drive.periods_per_sample, "switch_time_s": float(o.switch_time_s or 0.0),
        "switch_timing": o.switch_timing, "v1_source": o.v1_source, "messages_recorded": int(run_road.recorded),
        "control_periods": int(run_road.steps), "sim_time_s": float(run_road.sim_s), "wall_time_s": float(run_road.wall_s),
        "realtime_factor": float(run_road.realtime_factor), "failsafe_entries": int(run_road.failsafe_entries),
        "damper_switches": int(rb.run["switches"]),
        "history": "read back from the bag: /saq/joint_states and /saq/measurements at every profile sample"}


def run_road(args: argparse.Namespace) -> int:
    from saq_controller.laws import LAWS, LawChoice, LawError
    from saq_plant.shared.atomic import write_atomic
    from saq_plant.model.engine import ChatteringError
    from saq_plant.model.road import DEFAULT_DX_M, DEFAULT_N_BAND, N0_CYCLES_M, WAVINESS, RoadError, make_profile, ride

    from saq_sweep.analysis.ride import METRICS_HEADER, ride_metrics, wk_weight
    from saq_sweep.plots.road import plot_metrics_bars, plot_psd, plot_time_history
    from saq_sweep.io.runyaml import dump_yaml

    check_out(args.out)
    params = resolve_params(args)
    main_choice = law_choice(args)
    extra_names = [s.strip() for s in args.also.split(",") if s.strip()]
    for name in extra_names:
        if name not in LAWS:
            raise CliError(f"--also: unknown law {name!r} (choose from {', '.join(LAWS)})")
    choices = [main_choice] + [LawChoice.of(n) for n in extra_names if n != main_choice.name]
    length = args.length if args.length is not None else args.speed * args.duration
    drive = None
    if args.engine == "graph":
        for i, choice in enumerate(choices):
            require_graph_law(choice, "--engine" if i == 0 else "--also")
        drive = _road_drive(args, length)
        dx = drive.dx_m
    else:
        dx = DEFAULT_DX_M if args.dx is None else args.dx
    try:
        profile = make_profile(args.road, length, args.seed, dx_m=dx)
    except RoadError as exc:
        raise CliError(str(exc)) from None
    from saq_plant.model.signals import friction_refusal

    laws = []
    for choice in choices:
        try:
            law = choice.build(params)
        except LawError as exc:
            raise CliError(str(exc)) from None
        refusal = friction_refusal(law) if params.friction_N > 0 else None
        if refusal is not None:
            raise CliError(f"--friction: {refusal}")
        laws.append((choice, law))
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [METRICS_HEADER]
    runs = []
    seed = args.seed if args.road.kind == "iso8608" else ""
    from saq_sweep.runs.progress_bar import Progress

    def ride_one(i: int, choice: Any, law: Any) -> None:
        """One law's ride: its metrics row, its time history, its run.yaml entry."""
        graph: dict[str, Any] = {}
        try:
            if drive is None:
                h = ride(params, law, profile, args.speed)
            else:
                h, graph = _graph_ride(args, params, choice, drive, profile)
        except ChatteringError as exc:
            rows.append(f"{choice.name},{args.road.label},{args.speed!r},{profile.length_m!r},{seed},"
                        + ",".join([""] * 10) + ",chattering")
            runs.append({"law": choice.name, "status": "chattering", "reason": str(exc)})
            return
        m = ride_metrics(h, params)
        vals = ",".join(repr(float(v)) for v in m.as_dict().values())
        rows.append(f"{choice.name},{args.road.label},{args.speed!r},{profile.length_m!r},{seed},{vals},ok")
        aw = wk_weight(h.x1ddot_m_s2, float(h.t_s[1] - h.t_s[0]))
        name = "time_history.csv" if i == 0 else f"time_history_{choice.name}.csv"
        write_atomic(args.out / name, _history_csv(h, aw))
        runs.append({"law": choice.name, "status": "ok", "law_gains": {k: float(v) for k, v in law.gains().items()},
                     "damper_events": int(h.n_events), "metrics": m.as_dict(), "time_history": name,
                     **({"graph": graph} if graph else {}), "_history": h})

    with Progress(len(laws), "saq road", unit="law") as bar:
        for i, (choice, law) in enumerate(laws):
            ride_one(i, choice, law)
            bar.step(f"{choice.name} {runs[-1]['status']}")
    write_atomic(args.out / "metrics.csv", "\n".join(rows) + "\n")
    ok = [r for r in runs if r["status"] == "ok"]
    if ok:
        plot_time_history(ok[0]["_history"], args.out / "time_history.png", title=f"{ok[0]['law']} on "
                          f"{args.road.label} at {args.speed:g} m/s")
        if args.road.kind == "iso8608":
            plot_psd([(r["law"], r["_history"]) for r in ok], params, profile, args.speed, args.out / "psd_acc.png")
        if len(ok) > 1:
            plot_metrics_bars([(r["law"], r["metrics"]) for r in ok], args.out / "metrics.png")
    record = {
        "command": "saq road",
        "engine": args.engine,
        "law": main_choice.name,
        "options": {**law_options_record(args), "also": extra_names,
                    **({"control_rate_hz": args.control_rate, "switch_time_s": args.switch_time,
                        "switch_timing": args.switch_timing, "v1_source": args.v1_source}
                       if drive is not None else {})},
        "road": {"spec": args.road.label, "kind": args.road.kind, "seed": args.seed if seed != "" else None,
                 "length_m": profile.length_m, "dx_m": profile.dx_m, "speed_m_s": args.speed,
                 "duration_s": profile.length_m / args.speed,
                 **({"class": args.road.road_class, "n_min": profile.n_band_cycles_m[0],
                     "n_max": profile.n_band_cycles_m[1], "n0": N0_CYCLES_M, "w": WAVINESS, "harmonics": profile.n_harmonics,
                     "generator": "random-phase harmonics n_k = k/L (saq_plant.model.road)"}
                    if args.road.kind == "iso8608" else {"height_m": args.road.height_m,
                                                         "length_of_event_m": args.road.length_m})},
        "params": params.as_dict(),
        "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs],
        "versions": versions(),
    }
    if args.road.kind == "iso8608" and tuple(profile.n_band_cycles_m or ()) != DEFAULT_N_BAND:
        record["road"]["note"] = "non-default band"
    write_atomic(args.out / "run.yaml", dump_yaml(record))
    for r in runs:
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
