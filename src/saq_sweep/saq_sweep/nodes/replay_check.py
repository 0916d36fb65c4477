"""``saq replay-check``: the unchanged controller node on a rig-layout recording.

One process, a fresh rclpy Context: the replay node (``mapping``: the bag's channels as
``/saq/measurements``) and the controller node, in lockstep -- the replay publishes a
sample and waits for the controller's ``/saq/damper_cmd`` answering it, so every sample
gets its command whatever the DDS timing.  The comparison with the recorded damper
state and the plot: ``saq_sweep.analysis.replaycheck``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["run_controller_on"]


def run_controller_on(meas: Any, values: dict[str, Any], *, match_timeout_s: float = 30.0) -> np.ndarray:
    """The controller node's commanded setting (``/saq/damper_cmd`` mode) for each sample
    of ``meas`` (``replaycheck.Measurements``), the node built from parameter ``values``."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from saq_controller.node import ControllerNode
    from saq_plant.shared.cdr import read_float64_array
    from saq_plant.shared.protocol import TOPIC_DAMPER_CMD, TOPIC_MEASUREMENTS

    from saq_sweep.dds import ensure_loopback_dds
    from saq_sweep.nodes.replay import ReplayConfig, ReplayNode

    ensure_loopback_dds()
    ctx = Context()
    rclpy.init(context=ctx)
    nodes: list[Any] = []
    try:
        ctrl = ControllerNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        nodes.append(ctrl)
        cfg = ReplayConfig(bag="(measurements)", rate=0.0, clock=False, step_topic=TOPIC_MEASUREMENTS,
                           answer_topic=TOPIC_DAMPER_CMD, answer_timeout_s=10.0)
        replay = ReplayNode(context=ctx, config=cfg, measurements=meas, keep_answers=True)
        nodes.append(replay)
        ex = SingleThreadedExecutor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        deadline = time.monotonic() + match_timeout_s
        while not replay.subscribers_ready((TOPIC_MEASUREMENTS,)) or ctrl.count_subscribers(TOPIC_DAMPER_CMD) < 1:
            if time.monotonic() > deadline:
                raise TimeoutError(f"controller and replay not matched within {match_timeout_s:g} s")
            ex.spin_once(timeout_sec=0.05)
        replay.run(ex)
        if replay.lockstep_lost:
            raise RuntimeError("controller stopped answering during the replay check")
        by_seq = {}
        for raw in replay.answer_log or []:
            d = read_float64_array(raw)
            by_seq[int(d[3])] = d[0]
        missing = [int(t) for t in meas.t_ns if int(t) not in by_seq]
        if missing:
            raise RuntimeError(f"{len(missing)} samples got no command (first at {missing[0] * 1e-9:.3f} s)")
        return np.array([by_seq[int(t)] for t in meas.t_ns], dtype=float)
    finally:
        for n in reversed(nodes):
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)
