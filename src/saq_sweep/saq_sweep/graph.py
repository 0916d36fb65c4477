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

from .steady import Transmissibility

__all__ = ["GraphRun", "run_graph", "graph_sweep", "run_graph_sweep"]


class GraphRun:
    """Result of :func:`run_graph`: sweep results plus counters."""

    def __init__(self, results: list, wall_s: float, sim_s: float, steps: int, recorded: int,
                 failsafe_entries: int) -> None:
        self.results = results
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
    tol: float = 1e-4,
    timeout_s: float = 3600.0,
    context: Any = None,
) -> GraphRun:
    """Compose the three nodes in one executor and run the schedule to the end."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from saq_controller.node import ControllerConfig, ControllerNode
    from saq_plant.node import PlantConfig, PlantNode

    from .node import SweepConfig, SweepNode

    if switch_time_s is None:
        switch_time_s = 0.18 if params.name == "rig" else 0.0
    pconf = PlantConfig(params=params, damper_model=_damper_model(law), capacity=capacity,
                        control_period_s=1.0 / control_rate_hz, switch_time_s=switch_time_s)
    sconf = SweepConfig(tuple(float(w) for w in omegas), float(amplitude_m), max_periods=max_periods, tol=tol,
                        bag_path=str(bag_dir) if bag_dir is not None else "")
    own = context is None
    ctx = Context() if own else context
    if own:
        rclpy.init(context=ctx)
    nodes: list[Any] = []
    try:
        plant = PlantNode(context=ctx, config=pconf)
        nodes.append(plant)
        ctl = ControllerNode(context=ctx, config=ControllerConfig(law, law.name, _damper_model(law) == "table_a4"))
        nodes.append(ctl)
        sweep = SweepNode(context=ctx, config=sconf)
        nodes.append(sweep)
        ex = EventsExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        t0 = time.perf_counter()
        deadline = t0 + timeout_s
        while not sweep.done.done() and time.perf_counter() < deadline:
            ex.spin_once(timeout_sec=0.05)
        wall = time.perf_counter() - t0
        sweep.close_bag()
        ex.shutdown(timeout_sec=1.0)
        if not sweep.done.done():
            raise TimeoutError(f"graph sweep did not finish within {timeout_s:g} s")
        return GraphRun(list(sweep.results), wall, plant.core.stamp_ns * 1e-9, plant.core.k, sweep.recorded,
                        plant.failsafe_entries)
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
                    switch_time_s=args.switch_time, capacity=args.capacity, max_periods=args.max_periods)
    result = Transmissibility.from_results(run.results, label=args.law)
    switch = args.switch_time if args.switch_time is not None else (0.18 if params.name == "rig" else 0.0)
    extra = {
        "graph": {
            "control_rate_hz": float(rate),
            "switch_time_s": float(switch),
            "bag": "bag",
            "messages_recorded": int(run.recorded),
            "control_periods": int(run.steps),
            "sim_time_s": float(run.sim_s),
            "wall_time_s": float(run.wall_s),
            "realtime_factor": float(run.realtime_factor),
            "failsafe_entries": int(run.failsafe_entries),
            "switches_per_period": [float(r.switches_per_period) for r in run.results],
            "start": "continuous sweep from rest (each frequency starts from the previous one's state)",
        }
    }
    return result, extra
