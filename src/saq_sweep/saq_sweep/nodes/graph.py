"""``--engine graph``: the plant, controller and sweep nodes composed in one process.

The three nodes of ``saq_plant.node``, ``saq_controller.node`` and ``saq_sweep.nodes.sweep``
run in one rclpy Context on one ``rclpy.experimental.EventsExecutor`` (about 8x faster
than the SingleThreadedExecutor here), driven with ``spin_once(timeout_sec=...)`` (the
EventsExecutor busy-spins without a timeout).  They talk over DDS exactly as in three
processes; the lockstep protocol (plant advances a control period only on the command
answering the previous one; excitation changes only on window boundaries, see
``saq_plant.node``) makes the result independent of DDS timing, so the CSV of a
one-process and a three-process run are identical.

Defaults (``GraphOptions``): 1 kHz control rate and the preset's hardware
(``saq_plant.model.params.hardware_profile``: an instant actuator, except on the rig preset,
whose Nissan 300ZX damper needs 180 ms per switch, §4.2); ``--control-rate`` and
``--switch-time`` override.  Each node receives its configuration as ROS parameter
overrides, so its declared parameters are the values in use.  Each frequency starts
from rest (``start`` "rest", as the ideal engine), or from the state the previous one
left (``start`` "continuous", the stepped sine of ``--start up|down``), and every value
comes from the graph's own integrated, converged windows.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Sequence

from saq_controller.laws import LawChoice
from saq_plant.shared.entry_points import STOP_SIGNALS
from saq_plant.model.params import QuarterCarParams, hardware_profile, switch_timing_for
from saq_plant.shared.protocol import CONTROL_RATE_HZ

from saq_sweep.io.compression import DEFAULT_BAG_COMPRESSION
from saq_sweep.dds import ensure_loopback_dds
from saq_sweep.io.encoding import TOPIC_CLOCK, TOPIC_DAMPER_CMD, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS
from saq_plant.model.steady import SteadyState, Transmissibility
from saq_sweep.analysis.windows import WindowCriteria

__all__ = ["GraphRun", "GraphOptions", "IN_PROCESS_TOPICS", "graph_parameters", "build_graph", "run_graph", "graph_sweep",
           "graph_sweep_record", "road_graph_parameters", "run_road_graph"]

#: Recorded from the publishers in one process (``saq_plant.shared.ros_support.raw_sender``).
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


_RULE = WindowCriteria()  # the steady-state rule's defaults (one home: saq_sweep.analysis.windows)


@dataclass(frozen=True)
class GraphOptions:
    """How the graph runs, besides the car, the law and the schedule: control rate, the
    damper's switching time, the controller's switch timing and x1' source, state-topic
    decimation, and the sweep's steady-state criteria (``saq_sweep.analysis.windows``).  ``None``:
    the preset's hardware (``saq_plant.model.params.hardware_profile``) decides."""

    control_rate_hz: float = CONTROL_RATE_HZ
    switch_time_s: float | None = None
    switch_timing: str | None = None
    v1_source: str | None = None
    publish_every: int = 10
    max_periods: int = _RULE.max_periods
    min_segment_s: float = _RULE.min_segment_s
    tol: float = _RULE.tol
    block: int = _RULE.block
    block_tol: float = _RULE.block_tol
    block_spread: float | None = None
    bag_compression: str = DEFAULT_BAG_COMPRESSION  # MCAP chunk compression (saq_sweep.io.compression)
    start: str = "rest"  # how each frequency starts (saq_sweep.nodes.sweep.SWEEP_STARTS)

    def resolved(self, params: QuarterCarParams) -> "GraphOptions":
        """Every ``None`` replaced by its default for ``params``' hardware.  With a
        switching time (rig, §4.2) the block spread is not limited (1.0): the shutter's
        moves are not synchronised with the excitation, the response is bounded but not
        periodic (non-integer switches per period), and its steady measure is the
        envelope -- block maxima that no longer change."""
        hw = hardware_profile(params.name)
        switch = hw.switch_time_s if self.switch_time_s is None else float(self.switch_time_s)
        spread = self.block_spread
        if spread is None:
            spread = _RULE.block_spread if switch <= 0.0 else 1.0
        return replace(self, switch_time_s=switch, switch_timing=self.switch_timing or switch_timing_for(switch),
                       v1_source=self.v1_source or hw.v1_source, block_spread=spread)


def graph_parameters(params: QuarterCarParams, law: LawChoice, omegas: Sequence[float], amplitude_m: float,
                     options: GraphOptions, bag_dir: Path | str | None = None) -> dict[str, dict[str, Any]]:
    """The ROS parameters of the plant, controller and sweep nodes for one graph run,
    every value explicit (defaults resolved), so that each node's declared parameters
    are the values it uses (``ros2 param get`` tells the truth)."""
    from saq_plant.core import PlantConfig

    from saq_sweep.nodes.sweep import SweepConfig

    o = options.resolved(params)
    plant = PlantConfig(params=params, damper_model="table_a4" if law.damper else "viscous",
                        capacity=law.capacity, control_period_s=1.0 / o.control_rate_hz,
                        switch_time_s=float(o.switch_time_s or 0.0), publish_every=o.publish_every)
    sweep = SweepConfig(tuple(float(w) for w in omegas), float(amplitude_m), max_periods=o.max_periods, tol=o.tol,
                        block=o.block, block_tol=o.block_tol, block_spread=float(o.block_spread or 0.0),
                        min_segment_s=o.min_segment_s, bag_path=str(bag_dir) if bag_dir is not None else "",
                        bag_compression=o.bag_compression, start=o.start)
    plant_values = plant.ros_parameters()
    controller = {**law.ros_parameters(), "preset": plant_values["preset"], "m1_kg": params.m1_kg,
                  "k1_N_m": params.k1_N_m, "m2_kg": params.m2_kg, "k2_N_m": params.k2_N_m, "switch_timing": o.switch_timing,
                  "v1_source": o.v1_source}
    return {"plant": plant_values, "controller": controller, "sweep": sweep.ros_parameters()}


def _overrides(values: dict[str, Any]) -> list[Any]:
    from rclpy.parameter import Parameter

    return [Parameter(name, value=value) for name, value in values.items()]


def build_graph(context: Any, values: dict[str, dict[str, Any]], schedule: Any = None) -> tuple[Any, Any, Any]:
    """The sweep, plant and controller nodes of one graph run in ``context``, each with
    its parameter overrides (``graph_parameters``).  The recorder takes the plant's and
    the controller's messages from their publishers (in-process recording: the same
    bytes, one DDS delivery less each); the window reports still reach the sweep through
    its subscription.  ``schedule``: the node class in the sweep's place (default
    ``saq_sweep.nodes.sweep.SweepNode``; ``saq_sweep.nodes.road.RoadNode`` for a road), built
    from ``values["sweep"]``.  The caller destroys the nodes."""
    from saq_controller.node import ControllerNode
    from saq_plant.node import PlantNode

    from saq_sweep.nodes.sweep import SweepNode

    nodes: list[Any] = []
    try:  # a node that fails to start (bad parameter) takes the ones before it down with it
        sweep = (schedule or SweepNode)(context=context, parameter_overrides=_overrides(values["sweep"]),
                                        in_process_topics=IN_PROCESS_TOPICS)
        nodes.append(sweep)
        nodes.append(PlantNode(context=context, parameter_overrides=_overrides(values["plant"]), tap=sweep.tap))
        nodes.append(ControllerNode(context=context, parameter_overrides=_overrides(values["controller"]),
                                    tap=sweep.tap))
    except BaseException:
        for n in reversed(nodes):
            n.destroy_node()
        raise
    return nodes[0], nodes[1], nodes[2]


def run_graph(
    params: QuarterCarParams,
    law: LawChoice,
    omegas: Sequence[float],
    amplitude_m: float,
    *,
    options: GraphOptions | None = None,
    bag_dir: Path | str | None = None,
    timeout_s: float = 3600.0,
    context: Any = None,
    on_result: Callable[[SteadyState], None] | None = None,
) -> GraphRun:
    """Compose the three nodes in one executor and run the schedule to the end.

    ``options``: control rate, switching time, switch timing, x1' source and the
    steady-state criteria (``GraphOptions``; default: 1 kHz and the preset's hardware).
    Each node gets its configuration as parameter overrides (``graph_parameters``).
    ``on_result``: called with each frequency's result as soon as the sweep judged it."""
    values = graph_parameters(params, law, omegas, amplitude_m, options or GraphOptions(), bag_dir)
    return _spin_graph(values, None, context=context, timeout_s=timeout_s, on_result=on_result)


def _spin_graph(values: dict[str, dict[str, Any]], schedule: Any, *, context: Any, timeout_s: float,
                on_result: Callable[[Any], None] | None = None) -> GraphRun:
    """Build the graph (``build_graph``), spin it until the schedule node's ``done``, and
    count; a fresh Context (loopback DDS) unless ``context`` is given.

    With its own Context (``saq sweep --engine graph``, ``saq demo``) in the main thread,
    SIGINT and SIGTERM stop the run quietly: rclpy installs no signal handlers for a
    Context of its own, so SIGINT would raise ``KeyboardInterrupt`` inside a callback
    (logged by the executor as ``[FATAL] Exception in '...' callback``) and SIGTERM would
    kill the process with its bag unfinalized.  Here both only cancel the schedule's
    Future; the executor returns, the nodes are destroyed (the bag finalized) and
    ``KeyboardInterrupt`` is raised from here (``saq``: "interrupted", status 130)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor

    own = context is None
    ctx = Context() if own else context
    if own:
        ensure_loopback_dds()  # before the DDS participant exists
        rclpy.init(context=ctx)
    nodes: tuple[Any, ...] = ()
    stops: list[int] = []
    schedule_done: list[Any] = []  # the Future a stop signal cancels, once built

    def on_stop(signum: int, _frame: Any) -> None:
        stops.append(signum)
        for fut in schedule_done:
            if not fut.done():
                fut.cancel()

    quiet = own and threading.current_thread() is threading.main_thread()
    # (a signal ignored here stays ignored: forkmap's workers leave Ctrl-C to the parent)
    previous = {sig: signal.signal(sig, on_stop) for sig in STOP_SIGNALS
                if quiet and signal.getsignal(sig) is not signal.SIG_IGN}
    try:
        nodes = build_graph(ctx, values, schedule)
        sweep, plant, _ = nodes
        schedule_done.append(sweep.done)
        if stops:
            raise KeyboardInterrupt
        if on_result is not None:
            sweep.on_result = on_result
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
        if stops:
            raise KeyboardInterrupt  # the bag is finalized; the nodes go below
        if not sweep.done.done():
            raise TimeoutError(f"graph run did not finish within {timeout_s:g} s")
        t_first = plant.first_step_perf if plant.first_step_perf is not None else t0
        return GraphRun(list(sweep.results), t_end - t_first, plant.core.stamp_ns * 1e-9, plant.core.k,
                        sweep.recorded, plant.failsafe_entries, startup_s=t_first - t0)
    finally:
        for n in reversed(nodes):
            n.destroy_node()
        if own:
            rclpy.try_shutdown(context=ctx)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def graph_sweep(params: QuarterCarParams, law: LawChoice, omegas: Sequence[float], amplitude_m: float, *,
                label: str = "", bag_dir: Path | str | None = None, **kwargs: Any) -> Transmissibility:
    """Transmissibility sweep with the node graph (used by ``saq demo --engine graph``)."""
    run = run_graph(params, law, omegas, amplitude_m, bag_dir=bag_dir, **kwargs)
    return Transmissibility.from_results(run.results, label=label)


def graph_sweep_record(params: QuarterCarParams, law: LawChoice, omegas: Sequence[float], amplitude_m: float,
                       options: GraphOptions, out_dir: Path, *, bag_name: str = "bag",
                       on_result: Callable[[SteadyState], None] | None = None,
                       earlier: Sequence[SteadyState] = (),
                       ) -> tuple[Transmissibility, dict[str, Any]]:
    """``saq sweep --engine graph``: the transmissibility of a graph run with its bag in
    ``out_dir/<bag_name>``, and the ``graph`` section of ``run.yaml``; ``on_result`` gets
    each frequency's result as soon as it is known (``run_graph``).  ``earlier``: the
    frequencies an interrupted run finished (``saq sweep --resume``): ``omegas`` are the
    rest, and the transmissibility and the per-frequency records cover both."""
    from saq_sweep.nodes.sweep import SWEEP_STARTS

    if omegas:
        run = run_graph(params, law, omegas, amplitude_m, options=options, bag_dir=Path(out_dir) / bag_name,
                        on_result=on_result)
    else:  # a resumed run whose every frequency was finished: nothing to run, no bag
        run, bag_name = GraphRun([], 0.0, 0.0, 0, 0, 0), ""
    results = [*earlier, *run.results]
    result = Transmissibility.from_results(results, label=law.name)
    o = options.resolved(params)
    extra = {
        "graph": {
            "control_rate_hz": float(o.control_rate_hz),
            "switch_time_s": float(o.switch_time_s or 0.0),
            "switch_timing": o.switch_timing,
            "v1_source": o.v1_source,
            "min_segment_s": float(o.min_segment_s),
            "bag": bag_name,
            "bag_compression": o.bag_compression,
            "messages_recorded": int(run.recorded),
            "control_periods": int(run.steps),
            "sim_time_s": float(run.sim_s),
            "wall_time_s": float(run.wall_s),
            "realtime_factor": float(run.realtime_factor),
            "failsafe_entries": int(run.failsafe_entries),
            "switches_per_period": [float(r.switches_per_period) for r in results],
            "publish_every": int(o.publish_every),
            # per frequency: damper switches per excitation period (completed actuator
            # moves, mean over the last windows) and which steady test accepted it
            "segments": [
                {"omega_rad_s": float(r.omega_rad_s), "status": r.status, "periods": int(r.periods),
                 "switches_per_period": float(r.switches_per_period),
                 "steady_test": r.reason}
                for r in results
            ],
            "startup_s": float(run.startup_s),
            "start": f"{o.start}: {SWEEP_STARTS[o.start]}",
        }
    }
    return result, extra


def road_graph_parameters(params: QuarterCarParams, law: LawChoice, drive: Any, options: GraphOptions,
                          bag_dir: Path | str | None = None) -> dict[str, dict[str, Any]]:
    """The ROS parameters of a road ride: the plant at the control period that makes
    ``drive.periods_per_sample`` periods one profile sample interval (dx / (V m)), its
    state topics at every sample (``publish_every`` = m: the ride's history in the bag),
    the controller as for a sweep, the road node in the sweep's place
    (``saq_sweep.nodes.road_drive.RoadDriveConfig``)."""
    period = drive.plant_period_s
    o = replace(options, control_rate_hz=1.0 / period, publish_every=int(drive.periods_per_sample))
    values = graph_parameters(params, law, (1.0,), 0.01, o)
    values["plant"]["control_period_s"] = period  # exactly dx / (V m), not 1 / (1 / it)
    drive = replace(drive, control_period_s=period, bag_path=str(bag_dir) if bag_dir is not None else "")
    values["sweep"] = drive.ros_parameters()
    return values


def run_road_graph(params: QuarterCarParams, law: LawChoice, drive: Any, *, options: GraphOptions | None = None,
                   bag_dir: Path | str | None = None, timeout_s: float = 3600.0, context: Any = None) -> GraphRun:
    """Ride ``law`` over the road of ``drive`` (``saq_sweep.nodes.road_drive.RoadDriveConfig``)
    in the node graph; ``results`` is the road node's end record (``saq_sweep.nodes.road``)
    and the ride is in the bag (``saq_sweep.io.road_bag``)."""
    from saq_sweep.nodes.road import RoadNode

    values = road_graph_parameters(params, law, drive, options or GraphOptions(), bag_dir)
    return _spin_graph(values, RoadNode, context=context, timeout_s=timeout_s)
