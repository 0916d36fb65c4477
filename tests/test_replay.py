"""Replay (issue "Bags in, transmissibility out"): (a) the controller node on recorded
measurements reproduces the damper commands logged in the bag."""

from __future__ import annotations

import time

import numpy as np
import pytest

from saq_controller.laws import LawChoice
from saq_plant.model.params import preset


def _wait(ex, cond, timeout_s: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    return cond()


@pytest.mark.timeout(300)
def test_controller_replay_reproduces_logged_commands(tmp_path, ros_context) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64MultiArray

    from rclpy.parameter import Parameter

    from saq_controller.node import ControllerNode
    from saq_plant.shared.protocol import TOPIC_DAMPER_CMD, TOPIC_MEASUREMENTS
    from saq_sweep.io.bags import BagReader
    from saq_sweep.nodes.graph import GraphOptions, run_graph
    from saq_sweep.nodes.replay import ReplayConfig, ReplayNode

    p = preset("chalasani")
    law = LawChoice.of("type4", {"zeta_on": 0.707, "zeta_off": 0.05})
    bag = tmp_path / "graph_bag"
    run_graph(p, law, [25.0], 0.01, bag_dir=bag, context=ros_context, options=GraphOptions(max_periods=60))
    with BagReader(bag) as reader:
        logged = [tuple(m.data) for _, _, m in reader.messages(TOPIC_DAMPER_CMD)]
        n_meas = reader.count(TOPIC_MEASUREMENTS)
    assert n_meas > 100 and len(logged) >= n_meas - 1
    modes = {row[0] for row in logged}
    assert len(modes) >= 2  # the law really switches: the comparison is not trivial

    # the graph's controller configuration: predicted switch timing (7-value commands)
    assert {len(row) for row in logged} == {7} and any(row[4] > 0 for row in logged)
    overrides = [Parameter(k, value=v) for k, v in {**law.ros_parameters(), "switch_timing": "predicted"}.items()]
    ctl = ControllerNode(context=ros_context, parameter_overrides=overrides, node_name="replayed_controller")
    rep = ReplayNode(
        context=ros_context,
        config=ReplayConfig(bag=str(bag), rate=0.0, only=(TOPIC_MEASUREMENTS,), clock=False,
                            step_topic=TOPIC_MEASUREMENTS, answer_topic=TOPIC_DAMPER_CMD),
    )
    import rclpy

    rclpy_node = rclpy.create_node("replay_probe", context=ros_context)
    got: list[tuple[float, ...]] = []
    rclpy_node.create_subscription(Float64MultiArray, TOPIC_DAMPER_CMD, lambda m: got.append(tuple(m.data)), 1000)
    ex = SingleThreadedExecutor(context=ros_context)
    for n in (ctl, rep, rclpy_node):
        ex.add_node(n)
    try:
        assert _wait(ex, lambda: rep.subscribers_ready((TOPIC_MEASUREMENTS,))
                     and ctl.count_subscribers(TOPIC_MEASUREMENTS) > 0
                     and rclpy_node.count_publishers(TOPIC_DAMPER_CMD) > 0)
        published = rep.run(ex)
        assert _wait(ex, lambda: len(got) >= published, timeout_s=10.0)
    finally:
        ex.shutdown(timeout_sec=1.0)
        for n in (rclpy_node, rep, ctl):
            n.destroy_node()
    assert published == n_meas and not rep.lockstep_lost
    # Every measurement answered once, and the answers equal what the controller logged,
    # stamp by stamp (seq = data[3]).  The in-process recorder also logs the plant's
    # re-sends of t = 0 from before the controller was matched: re-sent measurements
    # get the same answer again, never a different one.
    assert len(got) == n_meas
    by_seq: dict[float, set[tuple[float, ...]]] = {}
    for row in got:
        by_seq.setdefault(row[3], set()).add(row)
    assert all(len(answers) == 1 for answers in by_seq.values())
    logged_by_seq = {row[3]: row for row in logged}
    common = sorted(set(by_seq) & set(logged_by_seq))
    assert len(common) >= len(logged) - 1 and len(common) > 100
    for seq in common:
        assert by_seq[seq] == {logged_by_seq[seq]}, seq


@pytest.mark.timeout(600)
def test_model_validation_against_synthetic_rig_recording(tmp_path, ros_context) -> None:
    """(b): the recorded base motion drives the plant; with the model that made the
    (noise-free) recording, the model's transmissibility matches the measured one within
    0.3 % (observed <= 6.0e-4, T_susp at the second frequency)."""
    from saq_sweep.nodes.graph import GraphOptions
    from saq_sweep.analysis.mapping import TopicMapping
    from saq_sweep.thesis.rigbag import NoiseLevels, RigRun, generate_rig_bag
    from saq_sweep.analysis.validate import validate_model

    from pathlib import Path

    runs = (RigRun("passive_firm", "passive", (2.0, 3.0), setting="firm"),)
    generate_rig_bag(tmp_path / "rig", seed=3, runs=runs, friction_N=0.0,
                     noise=NoiseLevels(0.0, 0.0, 0.0, 0.0, 0.0), record_periods=6)
    mapping = TopicMapping.from_yaml(Path(__file__).resolve().parents[1] / "bags" / "rig_mapping.yaml")
    p = preset("rig")
    law = LawChoice.of("passive", damper="firm")
    v = validate_model(tmp_path / "rig" / "synthetic_passive_firm", p, law, tmp_path / "val",
                       mapping=mapping, context=ros_context, options=GraphOptions(switch_time_s=0.0))
    assert abs(v.amplitude_m - 6.35e-3) < 1e-5
    ok = [s == "converged" for s in v.measured.status]
    assert sum(ok) == 2
    for attr in ("T_acc", "T_susp", "T_tire"):
        diff = v.relative_difference(attr)
        assert np.all(np.abs(diff[ok]) < 3e-3), (attr, diff)
        print(attr, "model vs measured:", diff[ok])
        png = tmp_path / "val" / f"validation_{attr}.png"
        assert png.stat().st_size > 10_000


def test_replay_console_script_errors_and_runs(tmp_path) -> None:
    """The console script: a non-bag path is one error line (exit 2); a real bag replays."""
    import os
    import subprocess
    import sys

    from saq_sweep.io.bags import BagWriter
    from saq_sweep.io.encoding import TOPIC_EXCITATION, encode_excitation

    cmd = [sys.executable, "-c", "import sys; from saq_sweep.nodes.replay import main; sys.exit(main(sys.argv[1:]))"]
    bad = subprocess.run([*cmd, str(tmp_path)], capture_output=True, text=True, timeout=60, env=os.environ.copy())
    assert bad.returncode == 2
    lines = [ln for ln in bad.stderr.splitlines() if "error" in ln]
    assert len(lines) == 1 and str(tmp_path) in lines[0] and "Traceback" not in bad.stderr
    bag = tmp_path / "tiny"
    with BagWriter(bag) as w:
        h = w.add_topic(TOPIC_EXCITATION, "std_msgs/msg/Float64MultiArray")
        for i in range(5):
            w.write(h, 1_000_000 * i, encode_excitation(10.0, 0.01, 0, 0.0))
    ok = subprocess.run([*cmd, str(bag), "--rate", "0"], capture_output=True, text=True, timeout=60,
                        env=os.environ.copy())
    assert ok.returncode == 0, ok.stderr
    assert "published 5 messages" in ok.stderr
