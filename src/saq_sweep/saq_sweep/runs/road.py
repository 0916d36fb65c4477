"""``saq road`` as a job: a ride of one law (and others beside it) over an ISO 8608 road
or a discrete event, in the ideal engine or the node graph.

``RoadRequest`` says what to ride and where (``out``); :meth:`RoadRequest.check` applies
every rule before anything is written (``RequestError`` naming the field, or the road's
and the law's own errors) and returns the ``RoadPlan`` it implies (the laws built for the
car, the profile, the road node's configuration for the graph); :func:`run_road` rides
each law, writing ``metrics.csv`` (``saq_sweep.analysis.ride.metrics_row``), each time
history, the plots and ``run.yaml``, and returns the ``run.yaml`` record.  The command
line (``saq_sweep.cli.road_cmd``) only parses its flags into a request and prints.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from saq_controller.laws import LAWS, LawChoice, LawError, law_class
from saq_plant.model.params import QuarterCarParams
from saq_plant.model.road import RoadError, RoadSpec
from saq_plant.shared.errors import RequestError
from saq_plant.shared.protocol import CONTROL_RATE_HZ
from saq_sweep.runs.sweep import ENGINES, GraphSettings

__all__ = ["RoadRequest", "RoadPlan", "run_road", "history_csv"]


@dataclass(frozen=True)
class RoadPlan:
    """What a checked request rides: each (law choice, law), the profile, and the road
    node's configuration (None in the ideal engine)."""

    laws: tuple[tuple[LawChoice, Any], ...]
    profile: Any
    drive: Any = None


@dataclass(frozen=True)
class RoadRequest:
    """A ride (``saq road``).  ``also``: further laws by name, with their defaults;
    ``dx_m`` None: the default spacing (ideal) or the largest whole number of control
    periods not over it (graph); ``law_options``: the law as the user gave it (what
    ``run.yaml``'s ``options`` records)."""

    out: Path
    params: QuarterCarParams
    choice: LawChoice
    road: RoadSpec
    speed_m_s: float
    length_m: float
    seed: int = 0
    dx_m: float | None = None
    engine: str = "ideal"
    also: tuple[str, ...] = ()
    graph: GraphSettings = field(default_factory=GraphSettings)
    law_options: Mapping[str, Any] = field(default_factory=dict)

    def choices(self) -> list[LawChoice]:
        """The main law, then every law of ``also`` (``RequestError`` for an unknown name)."""
        for name in self.also:
            if name not in LAWS:
                raise RequestError(f"unknown law {name!r} (choose from {', '.join(LAWS)})", parameter="also")
        return [self.choice] + [LawChoice.of(n) for n in self.also if n != self.choice.name]

    def check(self) -> RoadPlan:
        """Every rule, before anything is written; the plan it implies."""
        from saq_plant.model.road import DEFAULT_DX_M, make_profile
        from saq_plant.model.signals import friction_refusal

        if self.engine not in ENGINES:
            raise RequestError(f"must be one of {', '.join(ENGINES)} (got {self.engine!r})", parameter="engine")
        choices = self.choices()
        drive = None
        if self.engine == "graph":
            for i, choice in enumerate(choices):
                try:
                    law_class(choice.name).require_graph()
                except LawError as exc:
                    raise RequestError(str(exc), parameter="engine" if i == 0 else "also") from None
            drive = self.road_drive()
            dx = drive.dx_m
        else:
            dx = DEFAULT_DX_M if self.dx_m is None else self.dx_m
        profile = make_profile(self.road, self.length_m, self.seed, dx_m=dx)  # RoadError names its parameter
        laws = []
        for choice in choices:
            law = choice.build(self.params)  # LawError names its parameter
            refusal = friction_refusal(law) if self.params.friction_N > 0 else None
            if refusal is not None:
                raise RequestError(refusal, parameter="friction_N")
            laws.append((choice, law))
        return RoadPlan(tuple(laws), profile, drive)

    def road_drive(self) -> Any:
        """The road node's configuration (``saq_sweep.nodes.road_drive``) for the graph."""
        from saq_plant.model.road import graph_grid
        from saq_sweep.nodes.road_drive import RoadDriveConfig

        g = self.graph
        rate = g.control_rate_hz if g.control_rate_hz is not None else CONTROL_RATE_HZ
        try:
            dx, m = graph_grid(self.speed_m_s, 1.0 / rate, self.dx_m)
        except RoadError as exc:
            if exc.parameter == "dx":
                raise RequestError(exc.problem, parameter="dx") from None
            raise
        return RoadDriveConfig(self.road, float(self.speed_m_s), float(self.length_m), int(self.seed), dx, m,
                               1.0 / rate)

def history_csv(h: Any, aw: Any) -> str:
    import io

    import numpy as np

    cols = np.column_stack([h.t_s, h.x1_m, h.x2_m, h.x3_m, h.x1dot_m_s, h.x2dot_m_s, h.x1ddot_m_s2, aw, h.fd_N,
                            h.z_m, h.tire_m])
    buf = io.StringIO()
    buf.write("t_s,x1_m,x2_m,x3_m,x1dot_m_s,x2dot_m_s,x1ddot_m_s2,a_wk_m_s2,fd_N,susp_m,tire_m\n")
    np.savetxt(buf, cols, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def _graph_ride(request: RoadRequest, choice: Any, drive: Any, profile: Any) -> tuple[Any, dict[str, Any]]:
    """One law's ride in the node graph: (the history read back from its bag, run.yaml's
    ``graph`` entry).  The bag is ``DIR/bags/<law>/``."""
    import numpy as np

    from saq_sweep.nodes.graph import run_road_graph
    from saq_sweep.io.road_bag import read_road_bag

    params = request.params
    bags = request.out / "bags"
    bags.mkdir(exist_ok=True)
    options = request.graph.options()
    run_road = run_road_graph(params, choice, drive, options=options, bag_dir=bags / choice.name)
    rb = read_road_bag(bags / choice.name)
    if not np.array_equal(rb.profile_m, profile.z_m):
        raise RuntimeError(f"the road recorded in {bags / choice.name} is not the profile of {request.road.label}")
    o = options.resolved(params)
    return rb.history, {
        "bag": f"bags/{choice.name}", "control_period_s": drive.plant_period_s,
        "periods_per_sample": drive.periods_per_sample, "switch_time_s": float(o.switch_time_s or 0.0),
        "switch_timing": o.switch_timing, "v1_source": o.v1_source, "messages_recorded": int(run_road.recorded),
        "control_periods": int(run_road.steps), "sim_time_s": float(run_road.sim_s), "wall_time_s": float(run_road.wall_s),
        "realtime_factor": float(run_road.realtime_factor), "failsafe_entries": int(run_road.failsafe_entries),
        "damper_switches": int(rb.run["switches"]),
        "history": "read back from the bag: /saq/joint_states and /saq/measurements at every profile sample"}


def run_road(request: RoadRequest, *, versions: Callable[[], Mapping[str, str]]) -> dict[str, Any]:
    """Ride ``request`` into ``request.out`` (checked first) and return ``run.yaml``'s record
    (its ``runs``: each law's status, metrics and files)."""
    from saq_plant.model.engine import ChatteringError
    from saq_plant.model.road import DEFAULT_N_BAND, N0_CYCLES_M, WAVINESS, ride
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.analysis.ride import METRICS_HEADER, metrics_row, ride_metrics, wk_weight
    from saq_sweep.io.runyaml import dump_yaml
    from saq_sweep.plots.road import plot_metrics_bars, plot_psd, plot_time_history
    from saq_sweep.runs.progress_bar import Progress

    plan = request.check()
    params, profile, drive, road, out = request.params, plan.profile, plan.drive, request.road, request.out
    out.mkdir(parents=True, exist_ok=True)
    rows = [METRICS_HEADER]
    runs: list[dict[str, Any]] = []
    seed = request.seed if road.kind == "iso8608" else ""

    def ride_one(i: int, choice: Any, law: Any) -> None:
        """One law's ride: its metrics row, its time history, its run.yaml entry."""
        graph: dict[str, Any] = {}
        try:
            if drive is None:
                h = ride(params, law, profile, request.speed_m_s)
            else:
                h, graph = _graph_ride(request, choice, drive, profile)
        except ChatteringError as exc:
            rows.append(metrics_row(choice.name, road.label, request.speed_m_s, profile.length_m, seed, None,
                                    "chattering"))
            runs.append({"law": choice.name, "status": "chattering", "reason": str(exc)})
            return
        m = ride_metrics(h, params)
        rows.append(metrics_row(choice.name, road.label, request.speed_m_s, profile.length_m, seed, m, "ok"))
        aw = wk_weight(h.x1ddot_m_s2, float(h.t_s[1] - h.t_s[0]))
        name = "time_history.csv" if i == 0 else f"time_history_{choice.name}.csv"
        write_atomic(out / name, history_csv(h, aw))
        runs.append({"law": choice.name, "status": "ok", "law_gains": {k: float(v) for k, v in law.gains().items()},
                     "damper_events": int(h.n_events), "metrics": m.as_dict(), "time_history": name,
                     **({"graph": graph} if graph else {}), "_history": h})

    with Progress(len(plan.laws), "saq road", unit="law") as bar:
        for i, (choice, law) in enumerate(plan.laws):
            ride_one(i, choice, law)
            bar.step(f"{choice.name} {runs[-1]['status']}")
    write_atomic(out / "metrics.csv", "\n".join(rows) + "\n")
    ok = [r for r in runs if r["status"] == "ok"]
    if ok:
        plot_time_history(ok[0]["_history"], out / "time_history.png", title=f"{ok[0]['law']} on "
                          f"{road.label} at {request.speed_m_s:g} m/s")
        if road.kind == "iso8608":
            plot_psd([(r["law"], r["_history"]) for r in ok], params, profile, request.speed_m_s,
                     out / "psd_acc.png")
        if len(ok) > 1:
            plot_metrics_bars([(r["law"], r["metrics"]) for r in ok], out / "metrics.png")
    g = request.graph
    record = {
        "command": "saq road",
        "engine": request.engine,
        "law": request.choice.name,
        "options": {**request.law_options, "also": list(request.also),
                    **({"control_rate_hz": g.control_rate_hz, "switch_time_s": g.switch_time_s,
                        "switch_timing": g.switch_timing, "v1_source": g.v1_source}
                       if drive is not None else {})},
        "road": {"spec": road.label, "kind": road.kind, "seed": request.seed if seed != "" else None,
                 "length_m": profile.length_m, "dx_m": profile.dx_m, "speed_m_s": request.speed_m_s,
                 "duration_s": profile.length_m / request.speed_m_s,
                 **({"class": road.road_class, "n_min": profile.n_band_cycles_m[0],
                     "n_max": profile.n_band_cycles_m[1], "n0": N0_CYCLES_M, "w": WAVINESS,
                     "harmonics": profile.n_harmonics,
                     "generator": "random-phase harmonics n_k = k/L (saq_plant.model.road)"}
                    if road.kind == "iso8608" else {"height_m": road.height_m, "length_of_event_m": road.length_m})},
        "params": params.as_dict(),
        "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs],
        "versions": dict(versions()),
    }
    if road.kind == "iso8608" and tuple(profile.n_band_cycles_m or ()) != DEFAULT_N_BAND:
        record["road"]["note"] = "non-default band"
    write_atomic(out / "run.yaml", dump_yaml(record))
    return record
