"""Real-time pacing of the plant (``real_time_factor``, ``saq_plant.pacing``) and the
plant's hold while no schedule drives it.

The pacer's bookkeeping is checked on synthetic times (a forced late period); the node
in a one-process graph on a fresh Context (``ros_context``).  No wall-clock rate is
asserted but the one a paced plant cannot break: sim time never runs ahead of
r x wall time.  The 60 s tracking figure is benchmarks/check_realtime.py's.
"""

from __future__ import annotations

import time

import pytest

from saq_plant.pacing import DIAGNOSTIC_KEYS, Pacer

pytestmark = pytest.mark.timeout(300)


def test_release_times_due_slack_and_a_forced_late_period():
    p = Pacer(0.5, 0.001)  # half speed: 2 ms of wall time per 1 ms period
    assert p.wall_period_s == pytest.approx(0.002)
    assert not p.anchored
    p.restart(10, 100.0)
    assert p.release_time(10) == 100.0 and p.release_time(13) == pytest.approx(100.006)
    assert not p.due(11, 100.0009)  # more than half a wall period early
    assert p.due(11, 100.0011)      # a tick on the anchor's phase, slightly early
    assert p.started(11, 100.0021) == pytest.approx(0.0001)  # timer latency: on time
    assert p.late == 0 and p.released == 1
    assert p.started(12, 100.0041) == pytest.approx(0.0001)
    # period 13 goes out 5 ms after its release time: it missed its slot
    assert p.started(13, 100.011) == pytest.approx(0.005)
    assert p.late == 1 and p.worst_lateness_s == pytest.approx(0.005)
    # a late plant is not re-anchored: the next periods are due at once (catch-up)
    assert p.due(14, 100.011) and p.due(15, 100.011)
    st = p.status(0.013)
    assert tuple(st) == DIAGNOSTIC_KEYS
    assert st["late_periods"] == 1 and st["late_since_last_report"] == 1 and st["released_periods"] == 3
    assert st["measured_factor"] == pytest.approx(3 * 0.001 / 0.011)
    assert p.status(0.013)["late_since_last_report"] == 0  # counted once
    p.stop()
    assert not p.anchored
    assert p.status(0.013)["measured_factor"] == pytest.approx(3 * 0.001 / 0.011)  # kept while holding
    with pytest.raises(RuntimeError):
        p.release_time(20)
    with pytest.raises(ValueError, match="^real_time_factor"):
        Pacer(0.0, 0.001)


def _spin_until(ex, cond, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)
    return cond()


def test_plant_holds_without_a_schedule_and_starts_with_one(ros_context):
    """No excitation: the controller's answer is kept, sim time does not move, no
    fail-safe, and once answered the plant stops re-sending (no answer left in flight
    for a from-rest start at this stamp); the first excitation message starts the
    lockstep from t = 0."""
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.node import PlantNode
    from saq_plant.shared.protocol import TOPIC_EXCITATION
    from saq_plant.shared.ros_support import excitation_qos
    from std_msgs.msg import Float64MultiArray

    plant = PlantNode(context=ros_context, parameter_overrides=[
        Parameter("failsafe_timeout_s", value=0.05), Parameter("republish_s", value=0.01)])
    ctl = ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="type4")])
    pub = ctl.create_publisher(Float64MultiArray, TOPIC_EXCITATION, excitation_qos())
    ex = EventsExecutor(context=ros_context)
    ex.add_node(plant)
    ex.add_node(ctl)
    try:
        assert _spin_until(ex, lambda: ctl.commands_sent >= 1 and plant._held_cmd is not None)
        # The executor serves 0.3 s (six fail-safe time-outs, 30 re-send intervals) twice;
        # the first lets answers to re-sends made before the first answer arrive.
        for span in range(2):
            end = time.monotonic() + 0.3
            _spin_until(ex, lambda: time.monotonic() >= end)
            if span == 0:
                answered = ctl.commands_sent
        assert ctl.commands_sent == answered  # answered: nothing re-sent, nothing answered again
        assert plant.core.k == 0 and not plant.in_failsafe and plant.failsafe_entries == 0  # still at t = 0
        pub.publish(Float64MultiArray(data=[20.0, 0.01, 0.0, 0.0]))  # segment 0: 20 rad/s, 1 cm
        assert _spin_until(ex, lambda: plant.core.k >= 100)
        assert plant.core.segment_index == 0 and plant.failsafe_entries == 0
    finally:
        ex.shutdown(timeout_sec=1.0)
        ctl.destroy_node()
        plant.destroy_node()


def _graph_values(rtf: float, max_periods: int):
    from saq_controller.laws import LawChoice
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, graph_parameters

    values = graph_parameters(preset("chalasani"), LawChoice.of("type4"), [30.0], 0.01,
                              GraphOptions(max_periods=max_periods, min_segment_s=0.0, tol=0.0, block_tol=1e-12))
    values["plant"]["real_time_factor"] = rtf
    return values


def test_paced_plant_reports_late_periods_and_keeps_the_lockstep_result(ros_context):
    """r = 1 over 12 windows at 30 rad/s (2.5 s of sim time): a 0.15 s stall of the
    executor makes late periods, reported on /diagnostics with the documented keys; the
    result equals the unpaced run's (pacing only delays publishing); sim time never
    runs ahead of wall time."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.experimental import EventsExecutor
    from saq_plant.pacing import DIAGNOSTIC_NAME
    from saq_plant.shared.protocol import TOPIC_DIAGNOSTICS
    from saq_sweep.nodes.graph import _spin_graph, build_graph

    fast = _spin_graph(_graph_values(0.0, 12), None, context=ros_context, timeout_s=200)
    sweep, plant, ctl = build_graph(ros_context, _graph_values(1.0, 12))
    reports: list[DiagnosticArray] = []
    probe = ctl.create_subscription(DiagnosticArray, TOPIC_DIAGNOSTICS, reports.append, 10)
    stalled: list[float] = []

    def stall() -> None:  # force late periods: the executor is busy for 0.15 s
        if not stalled and plant.core.k > 500:
            stalled.append(plant.core.stamp_ns * 1e-9)
            time.sleep(0.15)

    stall_timer = ctl.create_timer(0.01, stall)
    plant_name = plant.get_name()
    ex = EventsExecutor(context=ros_context)
    for n in (sweep, plant, ctl):
        ex.add_node(n)
    try:
        assert _spin_until(ex, lambda: plant.core.k > 0, timeout_s=60)
        t0, k0 = time.monotonic(), plant.core.k
        assert _spin_until(ex, lambda: sweep.done.done(), timeout_s=120)
        wall, sim = time.monotonic() - t0, (plant.core.k - k0) * 1e-3
        assert _spin_until(ex, lambda: len(reports) >= 2, timeout_s=10)
        # the schedule's stop: the plant holds, pacing pauses (its 1 kHz timer cancelled)
        assert _spin_until(ex, lambda: not plant._pacer.anchored, timeout_s=10)
        assert plant._release_timer.is_canceled()
        k_end = plant.core.k
        assert _spin_until(ex, lambda: ctl.commands_sent > 0 and plant._held_cmd is not None, timeout_s=10)
        assert plant.core.k == k_end
    finally:
        ex.shutdown(timeout_sec=1.0)
        ctl.destroy_timer(stall_timer)
        ctl.destroy_subscription(probe)
        for n in (ctl, plant, sweep):
            n.destroy_node()
    assert stalled
    assert sim <= wall + 0.002  # a paced plant never runs ahead of r x wall time
    got = [(r.T_acc, r.T_susp, r.T_tire, r.periods) for r in sweep.results]
    assert got == [(r.T_acc, r.T_susp, r.T_tire, r.periods) for r in fast.results]
    by_count = sorted(reports, key=lambda r: float(r.status[0].values[DIAGNOSTIC_KEYS.index("released_periods")].value))
    st = by_count[-1].status[0]  # the newest report
    assert st.name == DIAGNOSTIC_NAME and st.hardware_id == plant_name
    assert tuple(kv.key for kv in st.values) == DIAGNOSTIC_KEYS
    values = {kv.key: float(kv.value) for kv in st.values}
    assert values["real_time_factor"] == 1.0 and values["wall_period_s"] == pytest.approx(1e-3)
    # the stall (at k > 500) is in the newest report: its periods went out >= 0.15 s late
    assert 1000 < values["released_periods"] <= plant._pacer.released
    assert values["late_periods"] >= 1 and values["worst_lateness_s"] >= 0.14
    assert any(r.status[0].level == DiagnosticStatus.WARN for r in reports)


def test_real_time_factor_accepts_an_integer_and_rejects_out_of_range(ros_context):
    from rclpy.parameter import Parameter
    from saq_plant.model.params import ParameterError
    from saq_plant.node import PlantNode

    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("real_time_factor", value=1)])
    try:
        assert plant.config.real_time_factor == 1.0 and plant._pacer is not None
    finally:
        plant.destroy_node()
    with pytest.raises(ParameterError, match=r"^real_time_factor: must be in \[0, 100\]"):
        PlantNode(context=ros_context, parameter_overrides=[Parameter("real_time_factor", value=-1.0)])
