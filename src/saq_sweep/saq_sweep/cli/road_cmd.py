"""``saq road``: a law (and others beside it) on an ISO 8608 road or a discrete event.

``saq road --engine ideal|graph --law LAW [gains] --preset P --road iso8608:C|bump:H:L|pothole:D:L|step:H
--speed V (--length L | --duration S) [--seed N] [--also LAW,LAW] --out DIR`` writes
``metrics.csv`` (one row per law, ``saq_sweep.offline.ride.METRICS_HEADER``),
``time_history.csv`` (the ``--law`` run; ``time_history_<law>.csv`` for the others),
``run.yaml`` and the plots of ``saq_sweep.offline.road_plots``.

``--engine ideal`` rides the exact event-driven engine (``saq_plant.model.road.ride``);
``--engine graph`` the plant, controller and road nodes in lockstep
(``saq_sweep.graph.run_road_graph``): the road node drives the profile as the base,
the bag ``DIR/bags/<law>/`` records it, and the ride is read back from the bag
(``saq_sweep.offline.road_bag``) into the same metrics (ISO 2631-1, ISO 8608).  In
the graph a profile sample interval dx / V is a whole number of control periods
(``saq_plant.model.road.graph_grid``: ``--dx`` defaults to the largest such multiple
of V dt not over 0.025 m).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import (CliError, add_car_options, add_graph_options, add_law_options, check_out, count, law_choice,
                     law_options_record, positive, require_graph_law, resolve_params, versions)

__all__ = ["register", "run"]


def _road(text: str) -> Any:
    from saq_plant.model.road import RoadError, parse_road

    try:
        return parse_road(text)
    except RoadError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("road: ")) from None


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "road", help="ride a law over an ISO 8608 road or a bump/pothole/step: ISO 2631-1 comfort, travel, tire load",
        description="The car at a constant speed over a road profile (saq_plant.model.road), integrated exactly; "
                    "metrics of saq_sweep.offline.ride per law.")
    p.add_argument("--engine", choices=("ideal", "graph"), default="ideal",
                   help="ideal: the exact event-driven engine; graph: plant/controller/road ROS 2 nodes in "
                        "lockstep, the ride recorded in DIR/bags/<law>/ and read back from there")
    add_law_options(p)
    add_car_options(p, default_preset="chalasani")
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
    p.set_defaults(func=run)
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
    """The road node's configuration (``saq_sweep.road_drive``) for ``--engine graph``."""
    from saq_plant.model.road import RoadError, graph_grid

    from ..road_drive import RoadDriveConfig

    rate = args.control_rate if args.control_rate is not None else 1000.0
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

    from ..graph import run_road_graph
    from ..offline.road_bag import read_road_bag
    from .common import graph_options

    bags = args.out / "bags"
    bags.mkdir(exist_ok=True)
    options = graph_options(args)
    run = run_road_graph(params, choice, drive, options=options, bag_dir=bags / choice.name)
    rb = read_road_bag(bags / choice.name)
    if not np.array_equal(rb.profile_m, profile.z_m):
        raise RuntimeError(f"the road recorded in {bags / choice.name} is not the profile of {args.road.label}")
    o = options.resolved(params)
    return rb.history, {
        "bag": f"bags/{choice.name}", "control_period_s": drive.plant_period_s,
        "periods_per_sample": drive.periods_per_sample, "switch_time_s": float(o.switch_time_s or 0.0),
        "switch_timing": o.switch_timing, "v1_source": o.v1_source, "messages_recorded": int(run.recorded),
        "control_periods": int(run.steps), "sim_time_s": float(run.sim_s), "wall_time_s": float(run.wall_s),
        "realtime_factor": float(run.realtime_factor), "failsafe_entries": int(run.failsafe_entries),
        "damper_switches": int(rb.run["switches"]),
        "history": "read back from the bag: /saq/joint_states and /saq/measurements at every profile sample"}


def run(args: argparse.Namespace) -> int:
    from saq_controller.laws import LAWS, LawChoice, LawError
    from saq_plant.atomic import write_atomic
    from saq_plant.model.engine import ChatteringError
    from saq_plant.model.road import DEFAULT_DX_M, DEFAULT_N_BAND, RoadError, make_profile, ride

    from ..offline.ride import METRICS_HEADER, ride_metrics, wk_weight
    from ..offline.road_plots import plot_metrics_bars, plot_psd, plot_time_history
    from ..runyaml import dump_yaml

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
    laws = []
    for choice in choices:
        try:
            law = choice.build(params)
        except LawError as exc:
            raise CliError(str(exc)) from None
        if params.friction_N > 0 and law.needs_frictionless:
            raise CliError(f"--friction: guide friction is not supported with {choice.name} (its rule reads x1'')")
        laws.append((choice, law))
    args.out.mkdir(parents=True, exist_ok=True)
    rows = [METRICS_HEADER]
    runs = []
    seed = args.seed if args.road.kind == "iso8608" else ""
    from ..progress_bar import Progress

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
                     "n_max": profile.n_band_cycles_m[1], "n0": 0.1, "w": 2.0, "harmonics": profile.n_harmonics,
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
