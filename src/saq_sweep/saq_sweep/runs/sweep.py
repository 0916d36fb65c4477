"""``saq sweep`` as a job: a typed request, every rule checked once, a run into a folder.

``SweepRequest`` says what to run (the car, the law, the frequencies, the engine and its
options) and where (``out``); :meth:`SweepRequest.check` applies every rule before
anything is written (``RequestError`` naming the field); :func:`run_sweep` writes
``transmissibility.csv`` as each frequency finishes, ``run.yaml`` (first as incomplete,
then complete), the ``--history`` periods and, for the graph, the bag, and returns a
``SweepRun``.  ``--resume`` continues an interrupted run in ``out``
(``saq_sweep.io.progress``).  The command line (``saq_sweep.cli.sweep_cmd``) only parses
its flags into a request and prints the outcome; nothing here knows argparse.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from saq_controller.laws import LawChoice, LawError, law_class
from saq_plant.model.params import QuarterCarParams
from saq_plant.shared.errors import RequestError

__all__ = ["RequestError", "GraphSettings", "SweepRequest", "SweepRun", "run_sweep", "history_csv",
           "law_stage_record", "subharmonic_record", "ENGINES"]

#: What a job runs on: the exact engine in this process, or the node graph.
ENGINES = ("ideal", "graph")


@dataclass(frozen=True)
class GraphSettings:
    """The node graph's options as given (None: the preset's hardware decides)."""

    control_rate_hz: float | None = None
    switch_time_s: float | None = None
    switch_timing: str | None = None
    v1_source: str | None = None
    bag_compression: str = "zstd"

    def options(self, **criteria: Any) -> Any:
        """The node graph's ``GraphOptions`` (``criteria``: steady-state overrides)."""
        from saq_sweep.nodes.graph import GraphOptions

        rate = self.control_rate_hz if self.control_rate_hz is not None else GraphOptions().control_rate_hz
        return GraphOptions(control_rate_hz=rate, switch_time_s=self.switch_time_s, switch_timing=self.switch_timing,
                            v1_source=self.v1_source, bag_compression=self.bag_compression, **criteria)


@dataclass(frozen=True)
class SweepRequest:
    """A transmissibility sweep (``saq sweep``).

    ``law_options`` is the law as the user gave it (every gain, damper, capacity: what
    ``run.yaml``'s ``options`` records); ``max_periods`` and ``min_segment_s`` None take
    the engines' defaults."""

    out: Path
    params: QuarterCarParams
    choice: LawChoice
    omega: tuple[float, float, int]
    amplitude_m: float = 0.01
    engine: str = "ideal"
    start: str = "rest"
    zero_finder: str = "exact"
    max_periods: int | None = None
    steps_per_period: int | None = None
    min_segment_s: float | None = None
    probe: int = 0
    jobs: int = 0
    history: tuple[float, ...] = ()
    resume: bool = False
    graph: GraphSettings = field(default_factory=GraphSettings)
    law_options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def periods(self) -> int:
        from saq_plant.model.steady import DEFAULT_MAX_PERIODS

        return DEFAULT_MAX_PERIODS if self.max_periods is None else self.max_periods

    @property
    def segment_s(self) -> float:
        from saq_sweep.analysis.windows import WindowCriteria

        return WindowCriteria().min_segment_s if self.min_segment_s is None else self.min_segment_s

    def check(self) -> Any:
        """Every rule of the request, before anything runs; returns the law built for the
        car.  ``RequestError`` naming the field that breaks one."""
        from saq_plant.model.signals import friction_refusal
        from saq_plant.model.steady import SWEEP_STARTS

        if self.engine not in ENGINES:
            raise RequestError(f"must be one of {', '.join(ENGINES)} (got {self.engine!r})", parameter="engine")
        if self.start not in SWEEP_STARTS:
            raise RequestError(f"must be one of {', '.join(SWEEP_STARTS)} (got {self.start!r})", parameter="start")
        law = self.choice.build(self.params)
        if self.jobs < 0:
            raise RequestError(f"must be >= 0 (got {self.jobs})", parameter="jobs")
        if self.probe < 0:
            raise RequestError(f"must be >= 0 (got {self.probe})", parameter="probe")
        if self.engine == "graph" and self.probe:
            raise RequestError("ideal engine only (the graph's plant starts each frequency from rest or from "
                               "the state the previous one left, --start)", parameter="probe")
        if self.engine == "graph" and self.resume and self.start != "rest":
            raise RequestError(f"a graph stepped sine (--start {self.start}) cannot be continued: the plant's "
                               "state at the interruption is gone; run it again", parameter="resume")
        if self.periods < 2:
            raise RequestError(f"must be >= 2 (got {self.periods})", parameter="max_periods")
        if self.steps_per_period is not None and self.steps_per_period < 8:
            raise RequestError(f"must be >= 8 (got {self.steps_per_period})", parameter="steps_per_period")
        refusal = friction_refusal(law) if self.params.friction_N > 0 else None
        if refusal is not None:
            raise RequestError(refusal, parameter="friction_N")
        if self.engine == "graph":
            try:
                law_class(self.choice.name).require_graph()
            except LawError as exc:
                raise RequestError(str(exc), parameter="engine") from None
        return law

    def options_record(self) -> dict[str, Any]:
        """``run.yaml``'s ``options``: everything as given."""
        start, stop, n = self.omega
        out: dict[str, Any] = {
            **self.law_options,
            "zero_finder": self.zero_finder, "steps_per_period": self.steps_per_period,
            "max_periods": self.periods, "amplitude_m": self.amplitude_m,
            "omega": {"start_rad_s": start, "stop_rad_s": stop, "n": n, "spacing": "log"},
            "history": [float(w) for w in self.history],
        }
        out["start"] = self.start
        if self.engine == "ideal":
            out["probe"] = self.probe
        if self.engine == "graph":  # as given (None: the preset's hardware decides)
            g = self.graph
            out.update(control_rate_hz=g.control_rate_hz, switch_time_s=g.switch_time_s,
                       switch_timing=g.switch_timing, v1_source=g.v1_source, min_segment_s=self.segment_s)
        return out

    def graph_options(self) -> Any:
        """The node graph's ``GraphOptions`` for this request."""
        return self.graph.options(max_periods=self.periods, min_segment_s=self.segment_s,
                                  start="rest" if self.start == "rest" else "continuous")


@dataclass(frozen=True)
class SweepRun:
    """What a sweep wrote: the complete ``run.yaml`` record (None when ``--resume`` found
    the run complete already), and how many earlier results it kept."""

    out: Path
    record: dict[str, Any] | None
    n: int
    kept: int = 0

    @property
    def already_complete(self) -> bool:
        return self.record is None

    @property
    def converged(self) -> int:
        return int(self.record["converged"]) if self.record is not None else 0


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


def _resume_state(out: Path, head: dict[str, Any]) -> tuple[list[Any], list[Any]] | None:
    """The finished results and the earlier ``resumed`` entries of the interrupted run in
    ``out``; None when that run completed.  ``RequestError`` whose parameter is the first
    differing ``run.yaml`` key when an option differs; ``ResumeError`` (its message names
    ``--resume``) when there is no run to continue."""
    from saq_sweep.io.progress import ResumeError, read_journal, recorded_run

    try:
        recorded = recorded_run(out, "saq sweep", head)
    except ResumeError as exc:
        if len(exc.args) > 1:  # an option differs: its run.yaml key
            raise RequestError(str(exc.args[0]), parameter=str(exc.args[1])) from None
        raise
    if recorded.get("completed", False):
        return None
    return read_journal(out), list(recorded.get("resumed") or [])


def run_sweep(request: SweepRequest, *, versions: Callable[[], Mapping[str, str]]) -> SweepRun:
    """Run ``request`` into ``request.out`` (checked first: ``request.check``).
    ``versions``: what ``run.yaml`` records as the software versions (called when it is
    written: the modules a run imported are known only then)."""
    from saq_plant.model.steady import Transmissibility, log_omegas, steady_state, sweep_iter, sweep_order
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.io.progress import JOURNAL_NAME, RUN_YAML, RowSink, orbit_record
    from saq_sweep.io.runyaml import dump_yaml  # not PyYAML: its import alone is ~12 ms of start-up
    from saq_sweep.runs.progress_bar import Progress

    law = request.check()
    params, out = request.params, request.out
    start, stop, n = request.omega
    max_periods = request.periods
    omegas = sweep_order(log_omegas(start, stop, n), request.start)
    head: dict[str, Any] = {"engine": request.engine, "law": request.choice.name,
                            "law_gains": {k: float(v) for k, v in law.gains().items()},
                            "options": request.options_record(), "params": params.as_dict()}
    done: list[Any] = []
    resumed: list[Any] = []
    if request.resume:
        state = _resume_state(out, head)
        if state is None:
            return SweepRun(out, None, n)
        done, resumed = state
        done = done[:n]
        if any(r.omega_rad_s != w for r, w in zip(done, omegas)):
            raise RequestError(f"{out / JOURNAL_NAME} does not match --omega (its frequencies differ)",
                               parameter="resume")
    todo = omegas[len(done):]
    bag_name = ""
    if request.engine == "graph" and todo:
        from saq_sweep.io.bags import free_bag_name

        bag_name = free_bag_name(out, "bag")
    if request.resume:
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
    write_atomic(out / RUN_YAML, dump_yaml({**record_head, "versions": dict(versions())}), durable=True)
    with RowSink(out, done) as sink, Progress(len(todo), f"saq sweep {request.choice.name}", unit="ω") as bar:
        def finished(r: Any) -> None:
            sink.append(r)
            bar.step(f"ω = {r.omega_rad_s:.4g} rad/s {r.status}")

        if request.engine == "graph":
            from saq_sweep.nodes.graph import graph_sweep_record  # ROS imports only for the graph engine

            result, extra = graph_sweep_record(params, request.choice, todo, request.amplitude_m,
                                               request.graph_options(), out, bag_name=bag_name or "bag",
                                               on_result=finished, earlier=done)
        else:
            from saq_sweep.runs.forkmap import default_jobs, fork_imap

            kw: dict[str, Any] = dict(zero_finder=request.zero_finder, max_periods=max_periods,
                                      steps_per_period=request.steps_per_period, probe=request.probe)
            if request.start == "rest":
                def solve(w: float) -> Any:
                    return next(sweep_iter(params, law, [w], request.amplitude_m, **kw))

                for r in fork_imap(solve, todo, request.jobs or default_jobs()):  # in order, each as soon as known
                    finished(r)
            else:  # a stepped sine: one frequency after the other, each from the state the last one left
                for r in sweep_iter(params, law, todo, request.amplitude_m, start=request.start,
                                    previous=done[-1] if done else None, **kw):
                    finished(r)
            result = Transmissibility.from_results(sink.results, label=request.choice.name)
            extra = {}
        files: dict[str, str] = {}
        for w in request.history:
            # A stepped sine's history starts where the sweep's own row at w ended (its orbit).
            same = [r for r in result.results if r.omega_rad_s == float(w) and r.final_state]
            frm = same[0].final_state if request.start != "rest" and same else "rest"
            r = steady_state(params, law, float(w), request.amplitude_m, zero_finder=request.zero_finder, start=frm,
                             max_periods=max_periods, steps_per_period=request.steps_per_period, history=True)
            name = f"history_omega_{w:g}.csv"
            files[name] = history_csv(r.history) if r.history is not None else f"# status {r.status}: {r.reason}\n"
        orbit_rows = [{"omega_rad_s": float(r.omega_rad_s), "orbits": [orbit_record(o) for o in r.orbits]}
                      for r in result.results] if request.engine == "ideal" and request.probe else []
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
            "versions": dict(versions()),
            **extra,
        }
        for name, text in files.items():
            write_atomic(out / name, text)
        write_atomic(out / RUN_YAML, dump_yaml(run_record), durable=True)
        sink.finish()
    return SweepRun(out, run_record, n, kept=len(done))
