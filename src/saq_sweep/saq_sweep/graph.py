"""``--engine graph``: the plant, controller and sweep nodes composed in one process.

The three nodes of ``saq_plant.node``, ``saq_controller.node`` and ``saq_sweep.node``
run in one rclpy Context on one ``rclpy.experimental.EventsExecutor`` (about 8x faster
than the SingleThreadedExecutor here), driven with ``spin_once(timeout_sec=...)`` (the
EventsExecutor busy-spins without a timeout).  They talk over DDS exactly as in three
processes; the lockstep protocol (plant advances a control period only on the command
answering the previous one; excitation changes only on window boundaries, see
``saq_plant.node``) makes the result independent of DDS timing, so the CSV of a
one-process and a three-process run are identical.

Defaults: 1 kHz control rate and an instant actuator, except on the rig preset, whose
Nissan 300ZX damper needs 180 ms per switch (§4.2); ``--control-rate``/``--switch-time``
override.  The sweep is continuous (each frequency starts from the state the previous
one left; the first from rest) and every value comes from the graph's own integrated,
converged windows.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Sequence

from saq_plant.params import QuarterCarParams

from .encoding import TOPIC_CLOCK, TOPIC_DAMPER_CMD, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS
from .steady import Transmissibility

__all__ = ["GraphRun", "IN_PROCESS_TOPICS", "controller_defaults", "run_graph", "graph_sweep", "run_graph_sweep"]

#: Recorded from the publishers in one process (``saq_plant.node.raw_sender``).
IN_PROCESS_TOPICS = frozenset({TOPIC_CLOCK, TOPIC_DAMPER_CMD, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS})


class GraphRun:
    """Result of :func:`run_graph`: sweep results plus counters.

    ``wall_s`` runs from the plant's first lockstep step to the end of the schedule
    (DDS discovery, ``startup_s``, is excluded from ``realtime_factor``)."""

    def __init__(self, results: list, wall_s: float, sim_s: float, steps: int, recorded: int,
                 failsafe_entries: int, startup_s: float = 0.0) -> None:
        self.results = results
        self.startup_s = startup_s  # node creation to the first lockstep step (discovery)
        self.wall_s = wall_s
        self.sim_s = sim_s
        self.steps = steps
        self.recorded = recorded
        self.failsafe_entries = failsafe_entries

    @property
    def realtime_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else math.nan


def _damper_model(law: Any) -> str:
    spec = law.force_spec(True)
    return "table_a4" if getattr(spec, "damper", None) is not None else "viscous"


def controller_defaults(params: QuarterCarParams, switch_time_s: float, switch_timing: str | None,
                        v1_source: str | None) -> tuple[str, str]:
    """The controller's switch timing and x1' source where not given: a shutter with a
    switching time cannot act inside a period (``sampled``), and the rig of §4.2 had an
    accelerometer, no velocity sensor (``accelerometer``)."""
    from saq_controller.node import default_v1_source

    timing = switch_timing or ("sampled" if switch_time_s > 0.0 else "predicted")
    return timing, v1_source or default_v1_source(params.name)


def run_graph(
    params: QuarterCarParams,
    law: Any,
    omegas: Sequence[float],
    amplitude_m: float,
    *,
    bag_dir: Path | str | None = None,
    control_rate_hz: float = 1000.0,
    switch_time_s: float | None = None,
    capacity: float = 1.0,
    max_periods: int = 400,
    min_segment_s: float = 120.0,
    tol: float = 1e-4,
    timeout_s: float = 3600.0,
    context: Any = None,
    publish_every: int = 10,
    block: int = 10,
    block_tol: float = 2e-3,
    block_spread: float | None = None,
    switch_timing: str | None = None,
    v1_source: str | None = None,
) -> GraphRun:
    """Compose the three nodes in one executor and run the schedule to the end.

    ``block_spread`` (see ``saq_sweep.node``): default 2 % with an instant actuator; with
    a switching time (rig, §4.2) 1.0 -- the shutter's moves are not synchronised with
    the excitation, the response is bounded but not periodic (non-integer switches per
    period), and its steady measure is the envelope: block maxima that no longer change.
    ``switch_timing`` (``saq_controller.node``): ``predicted`` (default with an instant
    actuator) or ``sampled`` (default with a switching time).  ``v1_source``: ``state``
    (default) or ``accelerometer`` (default with the rig preset).
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from saq_controller.node import ControllerConfig, ControllerNode
    from saq_plant.node import PlantConfig, PlantNode

    from .node import SweepConfig, SweepNode

    if switch_time_s is None:
        switch_time_s = 0.18 if params.name == "rig" else 0.0
    if block_spread is None:
        block_spread = 0.02 if switch_time_s <= 0.0 else 1.0
    switch_timing, v1_source = controller_defaults(params, switch_time_s, switch_timing, v1_source)
    pconf = PlantConfig(params=params, damper_model=_damper_model(law), capacity=capacity,
                        control_period_s=1.0 / control_rate_hz, switch_time_s=switch_time_s,
                        publish_every=publish_every)
    sconf = SweepConfig(tuple(float(w) for w in omegas), float(amplitude_m), max_periods=max_periods, tol=tol,
                        min_segment_s=min_segment_s, block=block, block_tol=block_tol, block_spread=block_spread, bag_path=str(bag_dir) if bag_dir is not None else "")
    own = context is None
    ctx = Context() if own else context
    if own:
        ensure_loopback_dds()  # before the DDS participant exists
        rclpy.init(context=ctx)
    nodes: list[Any] = []
    try:
        # The recorder takes the plant's and the controller's messages from their
        # publishers (in-process recording: the same bytes, one DDS delivery less each);
        # the window reports still reach the sweep through its subscription.
        sweep = SweepNode(context=ctx, config=sconf, in_process_topics=IN_PROCESS_TOPICS)
        nodes.append(sweep)
        plant = PlantNode(context=ctx, config=pconf, tap=sweep.tap)
        nodes.append(plant)
        ctl = ControllerNode(context=ctx, config=ControllerConfig(
            law, law.name, _damper_model(law) == "table_a4", switch_timing=switch_timing, m1_kg=params.m1_kg,
            m2_kg=params.m2_kg, v1_source=v1_source), tap=sweep.tap)
        nodes.append(ctl)
        ex = EventsExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        t0 = time.perf_counter()
        # The EventsExecutor's own C++ loop until the schedule's Future completes (about
        # 20 % faster per event than a Python spin_once loop); bounded by the timeout.
        ex.spin_until_future_complete(sweep.done, timeout_sec=timeout_s)
        t_end = time.perf_counter()
        sweep.close_bag()
        ex.shutdown(timeout_sec=1.0)
        if not sweep.done.done():
            raise TimeoutError(f"graph sweep did not finish within {timeout_s:g} s")
        t_first = plant.first_step_perf if plant.first_step_perf is not None else t0
        return GraphRun(list(sweep.results), t_end - t_first, plant.core.stamp_ns * 1e-9, plant.core.k,
                        sweep.recorded, plant.failsafe_entries, startup_s=t_first - t0)
    finally:
        for n in reversed(nodes):
            n.destroy_node()
        if own:
            rclpy.try_shutdown(context=ctx)


def graph_sweep(params: QuarterCarParams, law: Any, omegas: Sequence[float], amplitude_m: float, *,
                label: str = "", bag_dir: Path | str | None = None, **kwargs: Any) -> Transmissibility:
    """Transmissibility sweep with the node graph (used by ``saq demo --engine graph``)."""
    run = run_graph(params, law, omegas, amplitude_m, bag_dir=bag_dir, **kwargs)
    return Transmissibility.from_results(run.results, label=label)


def run_graph_sweep(args: Any, params: QuarterCarParams, law: Any) -> tuple[Transmissibility, dict]:
    """``saq sweep --engine graph``: same CSV/run.yaml as ``--engine ideal`` plus the bag."""
    from .steady import log_omegas

    start, stop, n = args.omega
    omegas = [float(w) for w in log_omegas(start, stop, n)]
    rate = args.control_rate if args.control_rate is not None else 1000.0
    bag = Path(args.out) / "bag"
    run = run_graph(params, law, omegas, args.amplitude, bag_dir=bag, control_rate_hz=rate,
                    switch_time_s=args.switch_time, capacity=args.capacity, max_periods=args.max_periods,
                    min_segment_s=args.min_segment_s, switch_timing=args.switch_timing, v1_source=args.v1_source)
    result = Transmissibility.from_results(run.results, label=args.law)
    switch = args.switch_time if args.switch_time is not None else (0.18 if params.name == "rig" else 0.0)
    timing, source = controller_defaults(params, switch, args.switch_timing, args.v1_source)
    extra = {
        "graph": {
            "control_rate_hz": float(rate),
            "switch_time_s": float(switch),
            "switch_timing": timing,
            "v1_source": source,
            "min_segment_s": float(args.min_segment_s),
            "bag": "bag",
            "messages_recorded": int(run.recorded),
            "control_periods": int(run.steps),
            "sim_time_s": float(run.sim_s),
            "wall_time_s": float(run.wall_s),
            "realtime_factor": float(run.realtime_factor),
            "failsafe_entries": int(run.failsafe_entries),
            "switches_per_period": [float(r.switches_per_period) for r in run.results],
            "publish_every": 10,
            # per frequency: damper switches per excitation period (completed actuator
            # moves, mean over the last windows) and which steady test accepted it
            "segments": [
                {"omega_rad_s": float(r.omega_rad_s), "status": r.status, "periods": int(r.periods),
                 "switches_per_period": float(r.switches_per_period),
                 "steady_test": r.reason}
                for r in run.results
            ],
            "startup_s": float(run.startup_s),
            "start": "continuous sweep from rest (each frequency starts from the previous one's state)",
        }
    }
    return result, extra


def ensure_loopback_dds() -> None:
    """Use SAQ's loopback-only Fast DDS profile unless the caller chose one.

    The in-process graph needs no network; keeping discovery on 127.0.0.1 by default
    makes ``saq sweep --engine graph``, ``saq demo`` and ``saq figures`` safe on any host.
    """
    import os
    from importlib import resources

    if not os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE"):
        profile = resources.files("saq_sweep") / "dds" / "loopback.xml"
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
