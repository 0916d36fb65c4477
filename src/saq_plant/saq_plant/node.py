"""Plant node: the quarter car in simulated time, in lockstep with the controller.

The plant owns simulated time.  Every control period it publishes exactly one
lockstep message, ``/saq/measurements``: what the rig of §4.2 measured -- the two LVDTs
(suspension and tire deflection), the LVT (relative velocity) and the accelerometer on
the sprung mass (x1'', 4th channel) -- and waits for the damper command that answers it
(``/saq/damper_cmd``, ``seq`` = the stamp in ns of the measurement it answers); then it
integrates the next control period exactly under the held command with
:class:`saq_plant.model.stepper.PlantStepper` (event handling, SA clipping and lock-up,
Eq. 2.16).  ``/clock``, ``/saq/imu`` and the full state with the damper force on
``/saq/joint_states`` (layout: ``saq_plant.shared.protocol``) follow every ``publish_every``
control periods (default 10; 1 = every period): transmissibilities come from the
continuous window maxima on ``/saq/period_peaks`` and do not depend on it.

Lockstep protocol (deterministic, independent of DDS timing)
-----------------------------------------------------------
* Before the first command the plant holds at t = 0 and re-publishes its initial
  measurements every ``republish_s`` (wall) until a controller answers.
* Step k -> k+1 happens only on the command whose ``seq`` equals the stamp of step k;
  stale or duplicate commands are ignored.
* A command that arrives while the plant waits for the sweep's decision on a window
  (below) is kept and served as soon as the sweep has answered.
* Excitation (the shaker, ``/saq/excitation``): a message with a new ``segment_index``
  (re)starts a segment at the next step boundary: base frequency and amplitude change
  with the harmonic's phase set to ``phase_rad``; the car starts there at rest when the
  message's ``from_rest`` is 1 (the sweep's ``start:=rest``, its default), else the
  state is kept (a continuous sweep).
  Within a segment the plant integrates *windows* of ``ceil(T / dt)`` control periods
  (T = 2 pi / omega: at least one excitation period), reports the continuous maxima of
  |x1''|, |x1 - x2|, |x2 - x3| over the window and the number of damper switches on
  ``/saq/period_peaks`` (an SAQ extension topic, see ``protocol.PERIOD_PEAKS_LABEL``) and then
  waits for the sweep's answer on ``/saq/excitation`` (same segment: go on; new
  segment: switch).  So the sweep's decisions fall on window boundaries exactly.  The
  window's last measurement goes to the controller only after that answer (the state
  topics of its stamp go out at once): the command driving the next step answers the
  state the next segment starts from (at rest, with ``from_rest``), whatever the DDS
  timing.  If the sweep does not answer within ``failsafe_timeout_s`` the plant goes on
  (logged once) -- unless no sweep is left (DDS matches no publisher of
  ``/saq/excitation`` any more: killed by ``kill -9``, crashed; Fast DDS notices within
  the participant's lease, 20 s): then it holds, as after the sweep's stop.  A plant kept running for a second sweep starts it from rest too.
  While it holds with the answer to its stamp in hand it does not re-send: a re-sent
  measurement's answer (same ``seq``) could otherwise still be in flight when the next
  sweep resets the car at that stamp, and drive its first step from rest.  (Before the
  first answer it re-sends, for discovery; an answer to that can still be in flight.)
* Road (the road form of ``/saq/excitation``, ``saq_plant.shared.protocol``; sent by
  ``saq_sweep.nodes.road``): each message is one window of profile samples; the base is
  linear in time between them (``PlantCore.start_road``: the exact ``ramp`` base of the
  ideal engine's ``saq_plant.model.road.ride``), the plant reports the window on
  ``/saq/period_peaks`` and waits for the next one -- without the fail-safe time-out of
  the sweep's answer (the base beyond the window is unknown).  Starting a road (and
  leaving it) translates the car rigidly so that the base does not jump.
* Maxima are those of the continuous response inside each control period (one-sided
  limits at switching instants, where x1'' jumps), like the ideal engine's.

Actuator (§4.2, §4.4): the Nissan 300ZX shutter needs 180 ms to move between orifice
settings.  A change of the (on-off) damper setting or coefficient starts a move of
``ceil(switch_time_s / dt)`` control periods during which the old setting stays in
effect; commands arriving during a move are latched and the newest one is served next.
Force commands (continuous servo valve, types 1 and 3) are realised without delay.
With three switches per period (§4.4) this limits type 4 to about 1.8 Hz on the rig.

Fail-safe: once a controller has answered, a command that does not arrive within
``failsafe_timeout_s`` of wall-clock time puts the plant into fail-safe: it applies the
``failsafe_mode`` damper (``normal``/``soft``/``firm`` Table A.4 setting, or ``passive``:
a viscous coefficient 2 zeta m1 w1 with ``failsafe_zeta``), logs it once, and keeps
advancing sim time on a wall-clock timer (one control period per timer tick, i.e. about
real time).  A command answering the current step resumes lockstep control (logged once).
The sweep's or road's stop ends fail-safe too: the plant holds (below), its fail-safe
timer stopped.

No schedule, no motion: while no excitation drives the plant (before the first
``/saq/excitation`` message, and after the sweep's stop message, segment index -1) it
holds sim time -- the controller's answer is kept and served when a schedule starts --
and only re-sends its measurements every ``republish_s`` until they are answered, so an
idle plant and controller cost almost nothing (measured in benchmarks/check_realtime.py).  Fail-safe
does not apply while the plant holds.

Real-time pacing (``real_time_factor`` r; ``saq_plant.pacing``): 0, the default, is the
lockstep as fast as possible.  With r > 0 the plant publishes control period k no
earlier than its release time on the wall clock, so sim time advances at r times wall
time (1.0: live viewing, hardware in the loop).  The step is integrated when the
command arrives; a steady-clock timer ticking every dt / r only releases (publishes)
the integrated period when it is due.  Late periods (released after the next period's
release time) are counted, and ``/diagnostics`` (``saq_plant.shared.protocol.TOPIC_DIAGNOSTICS``)
carries a ``diagnostic_msgs/DiagnosticArray`` about once a second: one status named
``saq_plant.pacing.DIAGNOSTIC_NAME``, level WARN when periods were late since the last
report, with the values of ``saq_plant.pacing.DIAGNOSTIC_KEYS``.
"""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from saq_plant.shared.cdr import FixedLayout, read_float64_array
from saq_plant.core import PLANT_PARAMETERS, CommandDecoder, PlantConfig, PlantCore, WindowReport
from saq_plant.model.engine import V1, V2, X1, X2
from saq_plant.model.stepper import DamperCommand
from saq_plant.pacing import DIAGNOSTIC_NAME, Pacer
from saq_plant.shared.protocol import (
    JOINT_NAMES, PERIOD_PEAKS_FIELDS, PERIOD_PEAKS_LABEL, TOPIC_CLOCK, TOPIC_DAMPER_CMD,
    TOPIC_DIAGNOSTICS, TOPIC_EXCITATION, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS, TOPIC_PERIOD_PEAKS,
    RoadExcitation, decode_road_excitation, excitation_from_rest)
from saq_plant.shared.ros_support import (RecorderTap, declare_and_read, warn_undeclared_overrides, excitation_qos, lockstep_qos, measurement_layout, raw_sender,
                          run_node)

__all__ = ["PLANT_PARAMETERS", "PlantNode", "main"]

RCLError = _rclpy.RCLError


#: Seconds between two pacing reports on ``/diagnostics`` (about 1 Hz, as REP 107's updaters).
DIAGNOSTICS_PERIOD_S = 1.0


class PlantNode(Node):
    """ROS 2 wrapper around :class:`PlantCore`; see the module docstring."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_plant", tap: RecorderTap | None = None) -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [],
                         automatically_declare_parameters_from_overrides=False)
        values = declare_and_read(self, PLANT_PARAMETERS)
        self.undeclared_overrides = warn_undeclared_overrides(self)
        self.config = PlantConfig.from_values(values)
        self.core = PlantCore(self.config)
        q = lockstep_qos()
        self._send_clock = raw_sender(self.create_publisher(Clock, TOPIC_CLOCK, q), tap)
        self._send_imu = raw_sender(self.create_publisher(Imu, TOPIC_IMU, q), tap)
        self._send_meas = raw_sender(self.create_publisher(JointState, TOPIC_MEASUREMENTS, q), tap)
        self._send_js = raw_sender(self.create_publisher(JointState, TOPIC_JOINT_STATES, q), tap)
        self._pub_peaks = self.create_publisher(Float64MultiArray, TOPIC_PERIOD_PEAKS, q)
        self.create_subscription(Float64MultiArray, TOPIC_DAMPER_CMD, self._on_cmd, q, raw=True)
        self._excitation_sub = self.create_subscription(Float64MultiArray, TOPIC_EXCITATION, self._on_excitation,
                                                        excitation_qos())
        self._failsafe_cmd = self.config.failsafe_command()
        self._decode = CommandDecoder(self.config.damper_model, self._failsafe_cmd)
        self._controlled = False  # a controller has answered at least once
        self.first_step_perf: float | None = None  # perf_counter() of the first lockstep step
        self.in_failsafe = False
        self.failsafe_entries = 0
        self._waiting_sweep = False
        self._held_cmd: tuple[float, ...] | None = None  # command that arrived while the sweep decided
        self._sweep_timeout_logged = False
        self._meas_withheld = False  # a shaker window's last measurement waits for the sweep's decision
        self._pending_segment: tuple[int, float, float, float, bool] | RoadExcitation | None = None
        self._last_progress = time.monotonic()
        self._last_publish = 0.0
        # Message templates: every period's messages are packed into the CDR bytes of a
        # fixed layout (saq_plant.shared.cdr: decodes like rclpy's serializer, 5-8x faster)
        self._m_peaks = Float64MultiArray()
        n_peaks = len(PERIOD_PEAKS_FIELDS)
        self._m_peaks.layout.dim = [MultiArrayDimension(label=PERIOD_PEAKS_LABEL, size=n_peaks, stride=n_peaks)]
        self._rest_stamp_ns = 0  # the stamp where the car last (re)started at rest: it starts so
        self._lay_meas = measurement_layout()
        self._lay_clock = FixedLayout(Clock(), ("clock",))
        imu = Imu()
        imu.orientation.w = 0.0
        imu.orientation_covariance[0] = -1.0
        self._lay_imu = FixedLayout(imu, ("header.stamp", "linear_acceleration.z"))
        js = JointState(name=list(JOINT_NAMES))
        n = len(JOINT_NAMES)
        js.position, js.velocity, js.effort = [0.0] * n, [0.0] * n, [0.0] * n
        self._lay_js = FixedLayout(js, ("header.stamp", "position", "velocity", "effort"))
        period = min(self.config.republish_s, self.config.failsafe_timeout_s / 4.0, 0.05)
        self._watchdog = self.create_timer(period, self._on_watchdog)
        self._failsafe_timer = None
        # Pacing (real_time_factor > 0): the integrated period waits for its release time;
        # the timer runs on the steady clock (that of time.monotonic) and on the anchor's
        # phase (reset when pacing restarts), and is cancelled while the plant holds.
        self._pacer: Pacer | None = None
        self._release_pending = False
        self._pending_rep: WindowReport | None = None
        self._release_timer = None
        if self.config.real_time_factor > 0.0:
            self._pacer = Pacer(self.config.real_time_factor, self.config.control_period_s)
            steady = RclClock(clock_type=ClockType.STEADY_TIME)
            self._release_timer = self.create_timer(self._pacer.wall_period_s, self._on_release_tick, clock=steady,
                                                    autostart=False)
            self._pub_diag = self.create_publisher(DiagnosticArray, TOPIC_DIAGNOSTICS, 10)
            self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics, clock=steady)
        self._publish(full=True)
        self.get_logger().info(
            f"plant {self.config.params.name}: dt={self.config.control_period_s:g} s, "
            f"switch time {self.config.switch_time_s:g} s, fail-safe {self.config.failsafe_mode} "
            f"after {self.config.failsafe_timeout_s:g} s"
            + (f", paced at {self.config.real_time_factor:g} x wall time" if self._pacer is not None else ""))

    # -- publishing -------------------------------------------------------------
    def _publish(self, *, full: bool | None = None, lockstep: bool = True) -> None:
        """One lockstep message (``/saq/measurements``) every period; the state topics
        ``/clock``, ``/saq/imu``, ``/saq/joint_states`` every ``publish_every`` periods
        (``lockstep`` False: the state topics only)."""
        core = self.core
        y = core.y
        stamp_ns = core.stamp_ns
        acc = float(core.last_acc)
        x3 = core.stepper.x3(y)
        if lockstep:
            self._send_meas(self._lay_meas.pack(
                stamp_ns, (float(y[X1] - y[X2]), float(y[X2] - x3), float(y[V1] - y[V2]), acc, float(y[V1]),
                           1.0 if stamp_ns == self._rest_stamp_ns else 0.0)))
        if full is None:
            full = core.k % self.config.publish_every == 0
        if full:
            self._send_clock(self._lay_clock.pack(stamp_ns))
            self._send_imu(self._lay_imu.pack(stamp_ns, acc))
            st = core.stepper
            self._send_js(self._lay_js.pack(
                stamp_ns, (float(y[X1]), float(y[X2]), float(x3)),
                (float(y[V1]), float(y[V2]), st.v3(y)),
                (float(core.last_force), 0.0, 0.0)))
        self._last_publish = time.monotonic()

    # -- callbacks ---------------------------------------------------------------
    def _on_cmd(self, raw: bytes) -> None:
        data = read_float64_array(raw)
        if len(data) < 4 or int(data[3]) != self.core.stamp_ns:
            return  # stale or duplicate
        if self._waiting_sweep or self._holding():
            # The sweep holds the plant at a window boundary (or no schedule drives it):
            # keep the answer and step as soon as the sweep has decided (a schedule has
            # started; ``_on_excitation``), not at the next re-send.
            self._held_cmd = data
            if not self._waiting_sweep:
                self._pause_pacing()
            return
        self._on_cmd_data(data)

    def _pause_pacing(self) -> None:
        """The plant holds: sim time stops, so does the release timer; pacing restarts
        (re-anchored) with the schedule's first step."""
        if self._pacer is not None and self._pacer.anchored and not self._release_pending:
            self._pacer.stop()
            self._release_timer.cancel()

    def _holding(self) -> bool:
        """No excitation drives the plant (none yet, or the sweep's stop): sim time holds."""
        return self.core.segment_index < 0 and self._pending_segment is None and self.core.road is None

    def _on_cmd_data(self, data: tuple[float, ...]) -> None:
        cmd, switch = self._decode(data)
        if self.in_failsafe:
            self.in_failsafe = False
            if self._failsafe_timer is not None:
                self._failsafe_timer.cancel()  # an idle 1 kHz timer is not free
            self.get_logger().info(f"commands back at t={self.core.stamp_ns * 1e-9:.3f} s: control resumed")
        if not self._controlled:
            self._controlled = True
            self.first_step_perf = time.perf_counter()
        self._step(cmd, failsafe=False, switch=switch)

    def _step(self, cmd: DamperCommand, *, failsafe: bool, switch: tuple[float, DamperCommand] | None = None) -> None:
        if self._pending_segment is not None:
            starts_road = isinstance(self._pending_segment, RoadExcitation)
            self._apply_segment()
            if starts_road:
                # The road's first sample is this stamp, and its start translated the car:
                # the state topics again (the last at a stamp is the state there; the
                # controller's answer does not change, every measurement is a difference).
                self._publish(full=True, lockstep=False)
        k0 = self.core.k
        rep = self.core.advance(cmd, failsafe=failsafe, switch=switch)
        self._last_progress = time.monotonic()
        if rep is not None:
            self._waiting_sweep = True
        pacer = self._pacer
        if pacer is not None:
            if not pacer.anchored:  # the first step (after a hold): period k0 is released now
                self._release_timer.reset()  # ticks from here: the anchor's phase
                pacer.restart(k0, time.monotonic())
            if not pacer.due(self.core.k, time.monotonic()):
                self._release_pending, self._pending_rep = True, rep  # the timer releases it
                return
        self._release(rep)

    def _on_release_tick(self) -> None:
        """The pacing timer: publish the integrated period once it is due (no physics here)."""
        if self._release_pending and self._pacer is not None and self._pacer.due(self.core.k, time.monotonic()):
            self._release(self._pending_rep)

    def _release(self, rep: WindowReport | None) -> None:
        """Publish the period just integrated (and its window report): the controller's
        (and the sweep's) turn."""
        self._release_pending, self._pending_rep = False, None
        if self._pacer is not None:
            now = time.monotonic()
            self._pacer.started(self.core.k, now)
            self._last_progress = now  # the controller's time to answer starts at the release
        try:
            # A shaker window's end: the sweep decides first; the measurement the
            # controller answers follows its decision (``_on_excitation``), so the command
            # that drives the next step answers the state the next segment starts from.
            # (A road goes on from its state: its measurement goes out at once.)
            self._meas_withheld = rep is not None and self.core.road is None
            self._publish(lockstep=not self._meas_withheld)
            if rep is not None:
                self._m_peaks.data = rep.as_data()
                self._pub_peaks.publish(self._m_peaks)
        except RCLError:
            if self.context.ok():
                raise
            # the context was shut down (SIGINT/SIGTERM) under this callback

    def _apply_segment(self) -> None:
        pending = self._pending_segment
        self._pending_segment = None
        if isinstance(pending, RoadExcitation):
            self.core.start_road(pending)
            return
        idx, w, a, ph, from_rest = pending  # type: ignore[misc]
        if idx < 0 or a <= 0.0 or w <= 0.0:
            self.core.start_segment(-1, max(w, 1.0), 0.0, ph)
            self.core.segment_index = -1
        else:
            self.core.start_segment(idx, w, a, ph, from_rest=from_rest)
            if from_rest:
                self._rest_stamp_ns = self.core.stamp_ns

    def _on_excitation(self, msg: Any) -> None:
        data = msg.data
        if len(data) < 4:
            return
        # Between steps with no measurement out: at a window's end (withheld for this
        # decision), before any control, or holding without a schedule.
        at_boundary = self._waiting_sweep or not self._controlled or self._holding()
        road = decode_road_excitation(data)
        if road is not None:
            if road.segment_index == self.core.segment_index and self.core.road is not None:
                if not self.core.extend_road(road):
                    return  # a duplicate or stale window: keep waiting for the next one
            else:
                self._pending_segment = road
        else:
            w, a, idx, ph = float(data[0]), float(data[1]), int(data[2]), float(data[3])
            if idx != self.core.segment_index or idx < 0:
                self._pending_segment = (idx, w, a, ph, excitation_from_rest(data))
        self._waiting_sweep = False
        self._last_progress = time.monotonic()
        if self._pending_segment is not None and at_boundary:
            # No measurement of this stamp is unanswered but the one before the change
            # (held, or re-sent while the plant held): drop its answer and ask again
            # about the state the segment starts from (at rest, translated onto a road,
            # or the base's phase set); the state topics again too (the last at a stamp
            # is the state there).
            self._apply_segment()
            self._held_cmd = None
            self._publish_answerable(full=True)
        elif self._meas_withheld:
            self._publish_answerable()  # the same segment goes on: the withheld measurement
        self._serve_held()

    def _publish_answerable(self, *, full: bool | None = None) -> None:
        """The measurement of the current stamp (and the state topics when ``full``); a
        context shut down under the callback (SIGINT/SIGTERM) ends it quietly."""
        self._meas_withheld = False
        try:
            self._publish(full=full)
        except RCLError:
            if self.context.ok():
                raise

    def _serve_held(self) -> None:
        """Step on the command that answered this step while the plant waited for the sweep."""
        held, self._held_cmd = self._held_cmd, None
        if held is not None and int(held[3]) == self.core.stamp_ns:
            self._on_cmd_data(held)

    def _on_watchdog(self) -> None:
        if self._release_pending:
            return  # a paced period waits for its release time: nobody can be late yet
        if self._holding():
            self._pause_pacing()  # (also without a controller to answer)
        now = time.monotonic()
        idle = now - self._last_progress
        if self._waiting_sweep:
            if self.core.road is not None:
                # A road's base beyond the window is not known: wait for the next one.
                if idle > self.config.failsafe_timeout_s and not self._sweep_timeout_logged:
                    self.get_logger().warning("the road node has not sent the next road window: waiting")
                    self._sweep_timeout_logged = True
                return
            if idle > self.config.failsafe_timeout_s:
                if self._excitation_sub.get_publisher_count() == 0:
                    self._hold_without_sweep()
                    return
                if not self._sweep_timeout_logged:
                    self.get_logger().warning("sweep did not answer a window report: going on without it")
                    self._sweep_timeout_logged = True
                # The controller is not late: restart its clock and send it the measurement
                # withheld for the sweep's decision (else the next tick enters fail-safe).
                self._waiting_sweep = False
                self._last_progress = now
                if self._meas_withheld:
                    self._publish_answerable()
                self._serve_held()
            return
        if self._controlled and not self.in_failsafe and idle > self.config.failsafe_timeout_s and not self._holding():
            self.in_failsafe = True
            self.failsafe_entries += 1
            if self.failsafe_entries == 1:
                self.get_logger().warning(
                    f"no damper command for {idle:.2f} s (timeout {self.config.failsafe_timeout_s:g} s) at "
                    f"t={self.core.stamp_ns * 1e-9:.3f} s: FAIL-SAFE damper '{self.config.failsafe_mode}', sim time goes on")
            if self._failsafe_timer is None:
                self._failsafe_timer = self.create_timer(self.config.control_period_s, self._on_failsafe_tick)
            else:
                self._failsafe_timer.reset()
        if now - self._last_publish > self.config.republish_s and not self.in_failsafe and not self._answered_holding():
            self._publish_answerable()  # re-send the unanswered measurements (discovery, lost controller)

    def _hold_without_sweep(self) -> None:
        """The sweep left without its stop (killed, crashed: DDS no longer matches a
        publisher of ``/saq/excitation``, once the participant's lease has run out):
        hold, as after the stop, instead of running the lockstep on for nobody."""
        self.get_logger().warning("the sweep left without stopping its schedule (no /saq/excitation publisher): "
                                  "holding")
        self._waiting_sweep = False
        self._pending_segment = (-1, 1.0, 0.0, 0.0, False)
        self._apply_segment()
        self._held_cmd = None
        self._publish_answerable(full=True)

    def _answered_holding(self) -> bool:
        """Holding, with the controller's answer to the current stamp kept: nothing is
        unanswered.  A re-send now would leave an answer in flight that carries the same
        ``seq`` as the answer to a from-rest measurement of a next sweep at this stamp."""
        held = self._held_cmd
        return self._holding() and held is not None and int(held[3]) == self.core.stamp_ns

    def _on_failsafe_tick(self) -> None:
        if self._holding():
            # The schedule's stop reached the plant in fail-safe: it holds, and fail-safe
            # does not apply while it holds; a 1 kHz timer left running would keep the
            # idle plant at half a core (issue 30).
            self.in_failsafe = False
            if self._failsafe_timer is not None:
                self._failsafe_timer.cancel()
            return
        if self.in_failsafe and not self._waiting_sweep and not self._release_pending and not self._holding():
            self._step(self._failsafe_cmd, failsafe=True)

    def _on_diagnostics(self) -> None:
        """The pacing report on ``/diagnostics`` (``saq_plant.pacing.DIAGNOSTIC_KEYS``)."""
        if self._pacer is None:
            return
        stamp_ns = self.core.stamp_ns
        values = self._pacer.status(stamp_ns * 1e-9)
        late = int(values["late_since_last_report"])
        st = DiagnosticStatus(name=DIAGNOSTIC_NAME, hardware_id=self.get_name(),
                              level=DiagnosticStatus.WARN if late else DiagnosticStatus.OK,
                              message=(f"{late} late periods since the last report (worst "
                                       f"{values['worst_lateness_s'] * 1e3:.3f} ms so far)") if late else
                              f"on time at {self._pacer.factor:g} x wall time",
                              values=[KeyValue(key=k, value=repr(float(v))) for k, v in values.items()])
        msg = DiagnosticArray(status=[st])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        try:
            self._pub_diag.publish(msg)
        except RCLError:
            if self.context.ok():
                raise


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_plant plant [--ros-args --params-file plant.yaml]``."""
    return run_node(PlantNode, args, "plant")
