"""ROS 2 node graph: plant, controller and sweep composed in one executor (fresh Context)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(300)


def _spin_until(ex, cond, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    return cond()


def _law(name, **gains):
    """The law as the graph takes it (``LawChoice``); ``.build(...)`` for the ideal engine."""
    from saq_controller.laws import LawChoice

    return LawChoice.of(name, gains)


def _built(choice, params):
    return choice.build(params)


def test_graph_sweep_matches_ideal_and_bag_is_complete(ros_context, tmp_path):
    from saq_plant.model.params import preset
    from saq_sweep.io.bags import BagReader
    from saq_plant.shared.protocol import TOPIC_DAMPER_CMD, TOPICS
    from saq_sweep.nodes.graph import run_graph
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    law = _law("passive")
    run = run_graph(p, law, [8.16, 30.0], 0.01, bag_dir=tmp_path / "bag", context=ros_context, timeout_s=240)
    for r in run.results:
        ideal = steady_state(p, _built(law, p), r.omega_rad_s, 0.01)
        assert r.status == "converged"
        for g, i in ((r.T_acc, ideal.T_acc), (r.T_susp, ideal.T_susp), (r.T_tire, ideal.T_tire)):
            assert abs(g / i - 1) < 2e-4, (r.omega_rad_s, g, i)  # observed <= 2.8e-5 (T_susp, 30 rad/s)
    # rosbags AnyReader path (BagReader) and mcap + mcap-ros2-support both decode every message
    with BagReader(tmp_path / "bag") as bag:
        topics = bag.topics()
        for t in TOPICS:
            assert t in topics
        n = 0
        for _topic, _t, msg in bag.messages():
            n += 1
        assert n == run.recorded
        assert bag.count(TOPIC_DAMPER_CMD) >= run.steps
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcap_file = next((tmp_path / "bag").glob("*.mcap"))
    with open(mcap_file, "rb") as fh:
        count = sum(1 for _ in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert count == run.recorded


def test_one_process_recording_keeps_every_lockstep_exchange(ros_context, tmp_path):
    """In one process the recorder takes the plant's and the controller's messages from
    their publishers (``saq_plant.shared.ros_support.raw_sender``), not through DDS subscriptions:
    every control period's measurement and its answering command are in the bag, and
    ``/saq/joint_states`` every ``publish_every`` periods."""
    from saq_plant.model.params import preset
    from saq_plant.shared.protocol import TOPIC_DAMPER_CMD, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS
    from saq_sweep.io.bags import BagReader
    from saq_sweep.nodes.graph import IN_PROCESS_TOPICS, run_graph

    p = preset("chalasani")
    run = run_graph(p, _law("type2star"), [30.0], 0.01, bag_dir=tmp_path / "bag", context=ros_context,
                    timeout_s=240)
    assert run.results[0].status == "converged"
    dt_ns = 1_000_000
    with BagReader(tmp_path / "bag") as bag:
        meas = {int(t) for topic, t, _m in bag.messages(TOPIC_MEASUREMENTS)}
        cmds = [m.data for _topic, _t, m in bag.messages(TOPIC_DAMPER_CMD)]
        js = {int(t) for _topic, t, _m in bag.messages(TOPIC_JOINT_STATES)}
        assert IN_PROCESS_TOPICS <= set(bag.topics())
    # every answered one; the last (the final window's end) goes out after the sweep's
    # stop, when the recording has ended (the plant sends a window's last measurement
    # once the sweep has decided: saq_plant.node)
    assert {k * dt_ns for k in range(run.steps)} <= meas <= {k * dt_ns for k in range(run.steps + 1)}
    assert {int(c[3]) for c in cmds} >= {k * dt_ns for k in range(run.steps)}
    assert len({c[0] for c in cmds}) == 2  # on and off: the commands are the law's
    assert js >= {k * dt_ns for k in range(0, run.steps + 1, 10)}


def test_nodes_parameters_messages_and_failsafe(ros_context):
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.node import PlantNode
    from saq_plant.shared.protocol import MEASUREMENT_CHANNELS, TOPIC_EXCITATION, TOPIC_IMU, TOPIC_MEASUREMENTS
    from saq_plant.shared.ros_support import excitation_qos
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float64MultiArray

    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("preset", value="rig"), Parameter("failsafe_timeout_s", value=0.3),
        Parameter("failsafe_mode", value="soft")])
    assert plant.config.switch_time_s == pytest.approx(0.18)  # rig default, §4.2
    assert plant.get_parameter("failsafe_mode").value == "soft"
    ctl = ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="type4"),
                                                                   Parameter("preset", value="rig")])
    got = {"imu": 0, "meas": 0, "last": None}

    def on_meas(m):
        got["meas"] += 1
        got["last"] = m

    probe = plant.create_subscription(Imu, TOPIC_IMU, lambda m: got.__setitem__("imu", got["imu"] + 1), 10)
    probe2 = plant.create_subscription(JointState, TOPIC_MEASUREMENTS, on_meas, 100)
    # a schedule (the plant holds without one): segment 0 at 0.1 rad/s, whose first
    # window (62.8 s of sim time) the test does not reach: no sweep needs to answer
    shaker = plant.create_publisher(Float64MultiArray, TOPIC_EXCITATION, excitation_qos())
    shaker.publish(Float64MultiArray(data=[0.1, 1e-4, 0.0, 0.0]))
    ex = EventsExecutor(context=ros_context)
    ex.add_node(plant)
    ex.add_node(ctl)
    try:
        assert _spin_until(ex, lambda: plant.core.k >= 200)
        assert got["imu"] > 0 and got["meas"] > 0 and ctl.commands_sent >= 200
        # one lockstep message per period carries the four sensor channels of §4.2 and x1';
        # /saq/imu is decimated (publish_every, default 10)
        last = got["last"]
        assert tuple(last.name) == (*MEASUREMENT_CHANNELS, "from_rest") and len(last.position) == 6
        assert last.position[5] == 0.0  # the car left rest at the first step
        assert len(last.velocity) == 6 and len(last.effort) == 6  # kept filled
        assert got["meas"] >= 5 * got["imu"]
        # the controller dies (is no longer spun): fail-safe, sim time goes on (when: the
        # watchdog rule is checked on a controlled clock in the test below, not here --
        # no wall-clock asserts on two shared cores)
        ex.remove_node(ctl)
        assert _spin_until(ex, lambda: plant.in_failsafe, timeout_s=60)
        k0 = plant.core.k
        assert _spin_until(ex, lambda: plant.core.k > k0 + 50, timeout_s=10)
        assert plant.failsafe_entries == 1
        # a new controller resumes control
        ctl2 = ControllerNode(context=ros_context, node_name="saq_controller2",
                              parameter_overrides=[Parameter("law", value="type4"), Parameter("preset", value="rig")])
        ex.add_node(ctl2)
        assert _spin_until(ex, lambda: not plant.in_failsafe, timeout_s=20)
        k1 = plant.core.k
        assert _spin_until(ex, lambda: plant.core.k > k1 + 100, timeout_s=20)
    finally:
        ex.shutdown(timeout_sec=1.0)
        ctl.destroy_node()
        plant.destroy_subscription(probe)
        plant.destroy_subscription(probe2)
        plant.destroy_publisher(shaker)
        plant.destroy_node()


def test_the_watchdog_enters_failsafe_once_the_timeout_has_passed(ros_context, monkeypatch):
    """The fail-safe rule on a controlled clock (the node's ``time.monotonic`` replaced):
    a controlled plant idle for just under ``failsafe_timeout_s`` stays out of fail-safe,
    just over it enters it, once; the watchdog ticks at most timeout/4 apart, so with
    timers on time fail-safe comes at most 1.25 x the timeout after the last command.
    Replaces a wall-clock bound on the whole graph (flaky on two shared cores)."""
    import types

    from rclpy.parameter import Parameter
    from saq_plant import node as plant_node
    from saq_plant.node import PlantNode

    now = [1000.0]
    monkeypatch.setattr(plant_node, "time", types.SimpleNamespace(monotonic=lambda: now[0],
                                                                  perf_counter=time.perf_counter))
    timeout = 0.3
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("failsafe_timeout_s", value=timeout)])
    try:
        assert plant._watchdog.timer_period_ns <= timeout / 4 * 1e9
        plant.core.start_segment(0, 5.0, 0.01, 0.0)  # an excitation drives it (a holding plant has no fail-safe)
        plant._controlled = True  # a controller has answered before
        assert not plant._waiting_sweep
        plant._last_progress = now[0]
        now[0] += timeout - 1e-3
        plant._on_watchdog()
        assert not plant.in_failsafe and plant.failsafe_entries == 0
        now[0] += 2e-3
        plant._on_watchdog()
        assert plant.in_failsafe and plant.failsafe_entries == 1
        now[0] += 10 * timeout
        plant._on_watchdog()
        assert plant.in_failsafe and plant.failsafe_entries == 1  # entered once, not re-entered
    finally:
        plant.destroy_node()


def test_a_holding_plant_re_sends_only_unanswered_measurements(ros_context, monkeypatch):
    """Holding (no excitation), the plant re-sends its measurement every ``republish_s``
    while it has no answer for its stamp (discovery), and stops once the controller's
    answer is kept: a re-sent measurement's answer carries the same ``seq`` as the
    answer to the from-rest measurement a next sweep starts at this stamp, so one still
    in flight then would drive that sweep's first step (controlled clock, as above)."""
    import types

    from rclpy.parameter import Parameter
    from saq_plant import node as plant_node
    from saq_plant.node import PlantNode

    now = [1000.0]
    monkeypatch.setattr(plant_node, "time", types.SimpleNamespace(monotonic=lambda: now[0],
                                                                  perf_counter=time.perf_counter))
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("republish_s", value=0.05)])
    sent = []
    plant._send_meas = sent.append
    try:
        assert plant._holding()
        now[0] += 0.06
        plant._on_watchdog()
        assert len(sent) == 1  # unanswered: re-sent
        stale = (0.0, 0.0, 0.0, float(plant.core.stamp_ns - 1))
        plant._on_cmd_data = lambda data: pytest.fail("a holding plant stepped")
        plant._held_cmd = stale  # an answer to another stamp does not count
        now[0] += 0.06
        plant._on_watchdog()
        assert len(sent) == 2
        plant._held_cmd = (0.0, 0.0, 0.0, float(plant.core.stamp_ns))  # the answer to this stamp, kept
        for _ in range(5):
            now[0] += 0.06
            plant._on_watchdog()
        assert len(sent) == 2  # answered: no more re-sends
    finally:
        plant.destroy_node()


@pytest.mark.parametrize("overrides", [
    [("control_period_s", 5.0)],          # out of range
    [("preset", "moon")],                 # unknown preset
    [("failsafe_mode", "hard")],          # unknown fail-safe mode
    [("publish_every", 0)],               # out of range (>= 1)
])
def test_plant_rejects_invalid_parameters(ros_context, overrides):
    from rclpy.exceptions import InvalidParameterValueException
    from rclpy.parameter import Parameter
    from saq_plant.node import PlantNode
    from saq_plant.model.params import ParameterError

    with pytest.raises((InvalidParameterValueException, ParameterError)) as info:
        PlantNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in overrides])
    assert overrides[0][0] in str(info.value)


@pytest.mark.parametrize("name, value", [("switch_timing", "late"), ("v1_source", "gps")])
def test_controller_rejects_unknown_timing_or_velocity_source(ros_context, name, value):
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.model.params import ParameterError

    with pytest.raises(ParameterError, match=f"^{name}: must be one of"):
        ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="type2star"),
                                                                Parameter(name, value=value)])


def test_cli_rejects_unknown_law_in_one_line(repo_root, tmp_path):
    import os
    import subprocess
    import sys

    exe = os.path.join(os.path.dirname(sys.executable), "controller")
    if not os.path.exists(exe):
        pytest.skip("console scripts not installed")
    r = subprocess.run([exe, "--ros-args", "-p", "law:=type9"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith("controller: error: law: unknown law 'type9'")
    assert "Traceback" not in r.stderr


def test_lockstep_is_deterministic(ros_context):
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph

    p = preset("chalasani")
    law = _law("type4")
    options = GraphOptions(max_periods=60)
    a = run_graph(p, law, [20.0], 0.01, context=ros_context, options=options, timeout_s=200)
    b = run_graph(p, law, [20.0], 0.01, context=ros_context, options=options, timeout_s=200)
    assert [(r.T_acc, r.T_susp, r.T_tire, r.periods) for r in a.results] == \
        [(r.T_acc, r.T_susp, r.T_tire, r.periods) for r in b.results]
    assert all(math.isfinite(r.T_acc) for r in a.results) or a.results[0].status != "converged"
    assert np.isfinite(a.results[0].switches_per_period)


def test_a_late_sweep_does_not_put_the_plant_into_failsafe(ros_context, monkeypatch):
    """The plant waits at a window boundary for the sweep.  When the sweep is later than
    ``failsafe_timeout_s`` the plant goes on without it -- it sends the controller the
    measurement withheld for the sweep's decision and steps on its answer, instead of
    counting the wait against the controller and entering fail-safe one watchdog tick
    later.  On a controlled clock."""
    import types

    from rclpy.parameter import Parameter
    from saq_plant import node as plant_node
    from saq_plant.node import PlantNode

    now = [1000.0]
    monkeypatch.setattr(plant_node, "time", types.SimpleNamespace(monotonic=lambda: now[0],
                                                                  perf_counter=time.perf_counter))
    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("failsafe_timeout_s", value=0.2)])
    try:
        plant.core.start_segment(0, 5.0, 0.01, 0.0)  # a schedule drives it
        plant._controlled = True  # a controller has answered before
        step = plant.core.k
        plant._waiting_sweep = plant._meas_withheld = True  # as at a shaker window's end
        sent = []
        send = plant._send_meas
        plant._send_meas = lambda raw: (sent.append(raw), send(raw))
        plant._last_progress = now[0]
        now[0] += 0.3  # the sweep is 0.3 s late
        plant._on_watchdog()
        assert len(sent) == 1 and not plant._waiting_sweep and plant.core.k == step
        plant._on_cmd_data((2.0, 1000.0, 0.0, float(plant.core.stamp_ns)))  # passive, answers this step
        assert plant.core.k == step + 1
        now[0] += 0.05
        plant._on_watchdog()  # the next tick: the controller is not late
        assert not plant.in_failsafe and plant.failsafe_entries == 0
    finally:
        plant.destroy_node()


def test_controller_answers_a_new_at_rest_state_at_the_stamp_it_answered(ros_context):
    """A from-rest measurement at the stamp already answered as from rest, with other
    channels: the plant's first segment starting at rest with a base phase (x3 = A sin
    phase, so the tire deflection x2 - x3 is -A sin phase, not the 0 answered before the
    schedule).  It is answered afresh (a law of the tire deflection, active-lqr, gives
    another force); the same channels again are a re-send and get the same answer."""
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.shared.cdr import read_float64_array
    from saq_plant.shared.ros_support import measurement_layout

    ctl = ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="active-lqr")])
    layout = measurement_layout()
    answers: list[tuple[float, ...]] = []
    ctl._send = lambda raw: answers.append(read_float64_array(raw))

    def send(tire_m: float) -> None:
        ctl._on_meas(layout.pack(0, (0.0, tire_m, 0.0, 0.0, 0.0, 1.0)))

    try:
        send(0.0)  # before the schedule: at rest, no base
        send(0.0)  # a re-send
        send(-0.01 * math.sin(0.7))  # the first segment from rest, phase 0.7 rad, A = 10 mm
        send(-0.01 * math.sin(0.7))  # a re-send of that
        assert [a[3] for a in answers] == [0.0] * 4  # every answer is for stamp 0
        assert answers[0] == answers[1] and answers[2] == answers[3]
        assert answers[2][2] != answers[0][2]  # the force: the tire deflection is in the law
        assert answers[0][2] == 0.0  # at rest on undeflected springs: no force
    finally:
        ctl.destroy_node()


def test_controller_restarts_its_estimates_where_the_plant_says_the_car_is_at_rest(ros_context):
    """Issue 14: the ``from_rest`` entry of ``/saq/measurements`` restarts the controller's
    estimates (here x1' integrated from the accelerometer, ``v1_source`` accelerometer),
    on a new sample and also on the stamp it last answered (a plant kept for a second
    sweep puts the car at rest where it held); a re-sent flagged sample gets the same
    answer without another restart."""
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.shared.ros_support import measurement_layout

    ctl = ControllerNode(context=ros_context, parameter_overrides=[
        Parameter("law", value="type1"), Parameter("v1_source", value="accelerometer")])
    layout = measurement_layout()

    def send(k: int, acc: float, at_rest: bool) -> None:
        ctl._on_meas(layout.pack(k * 1_000_000, (0.0, 0.0, 0.0, acc, 0.0, 1.0 if at_rest else 0.0)))

    try:
        send(0, 0.0, True)
        for k in range(1, 51):
            send(k, 2.0, False)  # 2 m/s^2 for 49 ms after the first step's ramp
        assert ctl.core.v1 == pytest.approx(0.099, rel=1e-12)
        sent = ctl.commands_sent
        send(50, 0.0, True)  # the car put at rest at the stamp last answered
        assert ctl.core.v1 == 0.0 and ctl.commands_sent == sent + 1
        send(50, 0.0, True)  # re-sent: answered again, nothing integrated or restarted
        send(51, 2.0, False)
        assert ctl.core.v1 == pytest.approx(1e-3, rel=1e-12)  # (0 + 2) / 2 * 1 ms from rest
        assert ctl.commands_sent == sent + 3
    finally:
        ctl.destroy_node()
