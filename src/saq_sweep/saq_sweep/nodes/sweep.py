"""Sweep node: the shaker schedule, steady-state detection and the bag recorder.

Runs a schedule of excitation frequencies (``omega_start``/``omega_stop``/``omega_count``
log-spaced, or an explicit ``omegas`` list) at amplitude ``amplitude_m``.  For each
frequency it starts a *segment* on ``/saq/excitation`` and then answers every window
report of the plant (``/saq/period_peaks``: continuous maxima over >= one excitation
period, see ``saq_plant.node``) with either "go on" (same segment) or the next segment.
A frequency is steady by the rule of ``saq_sweep.analysis.windows`` (the same rule judges a
recorded bag in ``saq report``): three successive windows' peaks of |x1''|, |x1 - x2|,
|x2 - x3| agree within ``tol`` (relative) and their geometric extrapolation leaves less
than 0.1 % to go; or -- a sampled controller whose period is not a divisor of the
excitation period leaves the response quasi-periodic, its peaks wandering in a narrow
band (measured at 1 kHz with predicted switch timing: < 0.03 % for most laws, 0.8 %
for type 2* at 150 rad/s) -- the maxima over each of the last five blocks of ``block``
windows agree within ``block_tol`` and the peaks inside the last block spread by less
than ``block_spread`` (2 %); the reported peaks are then the block maxima.  A response
that wanders more is not periodic (type 3 at 30 rad/s: ~30 % spread; the ideal engine
finds its periodic orbit unstable) and is not accepted.  After ``max_periods`` windows
and at least ``min_segment_s`` of simulated time it is ``not_converged``.
Transmissibilities (§3.2) are T = peak / (A omega), as in ``saq_plant.model.steady``.

The sweep starts once it sees both directions to the plant matched (its
``/saq/excitation`` reader, its ``/saq/period_peaks`` writer) and, when it records a bag,
a publisher matched on every recorded topic (after ``UNMATCHED_REPORT_S`` it says, in one
warning line, which ones it still waits for); ``/saq/excitation`` is
transient-local (``saq_plant.shared.ros_support.excitation_qos``), so a start sent before the plant's
side of discovery completes is still delivered.

Every topic of ``saq_plant.shared.protocol.GRAPH_TOPICS`` (``TOPICS`` plus ``/saq/period_peaks``)
is recorded as received (raw CDR, no re-serialisation) into a rosbag2 MCAP bag
(``bag_path``) with the sample's sim time as log time; the bag is finalized when the node is destroyed -- at the
end of the schedule, on Ctrl-C / SIGTERM (``main``) or on any exception.
"""

from __future__ import annotations

import math
import struct
import sys
import time
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.task import Future
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

from saq_plant.shared.cdr import read_float64_array
from saq_plant.shared.protocol import (
    CLOCK, EXCITATION_LABEL, FLOAT64_ARRAY, GRAPH_TOPICS, IMU, JOINT_STATE, STAMPED_TOPICS, STRING,
    TOPIC_DAMPER_CMD, TOPIC_EXCITATION, TOPIC_PERIOD_PEAKS, TOPIC_SEGMENT, encode_excitation)
from saq_plant.shared.ros_support import declare_and_read, warn_undeclared_overrides, excitation_qos, run_node, spin_events

from saq_sweep.io.compression import BAG_COMPRESSIONS, DEFAULT_BAG_COMPRESSION, check_compression
from saq_sweep.io.encoding import encode_segment
from saq_sweep.analysis.windows import WindowCriteria, judge_windows
from saq_plant.model.steady import SteadyState

__all__ = ["SweepConfig", "RecordingNode", "SweepNode", "SWEEP_PARAMETERS", "SWEEP_STARTS", "main"]

_RULE = WindowCriteria()  # the steady-state rule's defaults (one home: saq_sweep.analysis.windows)
RCLError = _rclpy.RCLError

#: The sweep's ``start`` values (issue 14): how the plant's state starts each frequency
#: (``/saq/excitation``'s ``from_rest``).  ``saq sweep --start up|down`` runs a
#: continuous sweep in ascending/descending order.
SWEEP_STARTS: Mapping[str, str] = types.MappingProxyType({
    "rest": "x = x' = 0 at every frequency's start (the ideal engine's default)",
    "continuous": "each frequency from the state the previous one left, the first from rest (a stepped sine)",
})

SWEEP_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "omega_start": (float, 5.0, "first frequency (rad/s)", (1e-3, 1e5)),
    "omega_stop": (float, 60.0, "last frequency (rad/s)", (1e-3, 1e5)),
    "omega_count": (int, 5, "number of log-spaced frequencies", (1, 100000)),
    "omegas": (object, "", "explicit frequencies (rad/s): a number, a list or a comma-separated string; "
               "overrides start/stop/count", None),
    "amplitude_m": (float, 0.01, "base amplitude A (m), x3 = A sin wt", (1e-9, 10.0)),
    "settle_periods": (int, _RULE.settle_periods, "windows always integrated before the steady test", (1, 100000)),
    "max_periods": (int, _RULE.max_periods, "windows before a frequency is not_converged", (2, 1000000)),
    "min_segment_s": (float, _RULE.min_segment_s, "simulated seconds a frequency gets at least before it is "
                      "not_converged", (0.0, 1e7)),
    "tol": (float, _RULE.tol, "relative tolerance of the steady test (0: only identical windows agree)", (0.0, 1.0)),
    "block": (int, _RULE.block, "windows per block of the quasi-periodic steady test", (1, 10000)),
    "block_tol": (float, _RULE.block_tol, "relative tolerance of the quasi-periodic (block maxima) test",
                  (1e-12, 1.0)),
    "block_spread": (float, _RULE.block_spread, "largest relative spread (max - min) / max of the peaks inside the "
                     "last block the quasi-periodic test accepts", (0.0, 1.0)),
    "start": (str, "rest", "how each frequency starts: " + "; ".join(f"{k}: {v}" for k, v in SWEEP_STARTS.items()),
              None),
    "bag_path": (str, "", "bag directory to write ('' = no bag)", None),
    "bag_compression": (str, DEFAULT_BAG_COMPRESSION, "MCAP chunk compression of the bag: "
                        + ", ".join(BAG_COMPRESSIONS), None),
    "csv_path": (str, "", "transmissibility.csv to write when done ('' = print only)", None),
}


@dataclass(frozen=True)
class SweepConfig:
    omegas: tuple[float, ...]
    amplitude_m: float = 0.01
    settle_periods: int = _RULE.settle_periods
    max_periods: int = _RULE.max_periods
    tol: float = _RULE.tol
    block: int = _RULE.block
    bag_path: str = ""
    block_tol: float = _RULE.block_tol
    block_spread: float = _RULE.block_spread
    min_segment_s: float = _RULE.min_segment_s
    csv_path: str = ""
    bag_compression: str = DEFAULT_BAG_COMPRESSION
    start: str = "rest"

    def __post_init__(self) -> None:
        if not self.omegas or any(not (math.isfinite(w) and w > 0) for w in self.omegas):
            raise ValueError(f"omegas: every frequency must be > 0 rad/s (got {self.omegas!r})")
        check_compression(self.bag_compression, "bag_compression")
        if self.start not in SWEEP_STARTS:
            raise ValueError(f"start: must be one of {', '.join(SWEEP_STARTS)} (got {self.start!r})")

    def from_rest(self, index: int) -> bool:
        """Whether frequency ``index`` of the schedule starts from rest."""
        return self.start == "rest" or index == 0

    @property
    def criteria(self) -> WindowCriteria:
        """The steady-state rule (recorded in each segment's start marker for ``saq report``)."""
        return WindowCriteria(tol=self.tol, block=self.block, block_tol=self.block_tol,
                              block_spread=self.block_spread, settle_periods=self.settle_periods,
                              max_periods=self.max_periods, min_segment_s=self.min_segment_s)

    def ros_parameters(self) -> dict[str, Any]:
        """The node parameters that give this configuration (the one-process graph)."""
        return {"omegas": [float(w) for w in self.omegas], "amplitude_m": float(self.amplitude_m),
                "settle_periods": int(self.settle_periods), "max_periods": int(self.max_periods),
                "tol": float(self.tol), "block": int(self.block), "bag_path": self.bag_path,
                "block_tol": float(self.block_tol), "block_spread": float(self.block_spread),
                "min_segment_s": float(self.min_segment_s), "csv_path": self.csv_path,
                "bag_compression": self.bag_compression, "start": self.start}

    @classmethod
    def from_values(cls, v: dict[str, Any]) -> "SweepConfig":
        raw = v.get("omegas", "")
        if isinstance(raw, (int, float)) and not isinstance(raw, bool):
            raw = str(float(raw))
        elif isinstance(raw, (list, tuple)) or type(raw).__name__ == "array":
            raw = ",".join(repr(float(x)) for x in raw)
        text = str(raw).strip()
        if text:
            try:
                omegas = tuple(float(x) for x in text.replace(";", ",").split(",") if x.strip())
            except ValueError:
                raise ValueError(f"omegas: expected comma-separated numbers (got {text!r})") from None
        else:
            n = int(v.get("omega_count", 5))
            a, b = float(v.get("omega_start", 5.0)), float(v.get("omega_stop", 60.0))
            omegas = (a,) if n == 1 else tuple(float(w) for w in np.geomspace(a, b, n))
        d = cls(omegas)
        return cls(omegas, float(v.get("amplitude_m", d.amplitude_m)), int(v.get("settle_periods", d.settle_periods)),
                   int(v.get("max_periods", d.max_periods)), float(v.get("tol", d.tol)),
                   int(v.get("block", d.block)), str(v.get("bag_path", "")), float(v.get("block_tol", d.block_tol)),
                   float(v.get("block_spread", d.block_spread)), float(v.get("min_segment_s", d.min_segment_s)),
                   str(v.get("csv_path", "")), str(v.get("bag_compression", d.bag_compression)),
                   str(v.get("start", d.start)))


@dataclass
class _Segment:
    index: int
    omega: float
    peaks: list[np.ndarray] = field(default_factory=list)
    switches: list[int] = field(default_factory=list)
    failsafe_steps: int = 0


#: Topics this node publishes itself: written to the bag at publication.
_OWN_TOPICS = frozenset({TOPIC_SEGMENT, TOPIC_EXCITATION})
#: Seconds the recorder waits for a recorded topic's publisher before saying which one.
UNMATCHED_REPORT_S = 5.0
#: Wall seconds between the checks that the plant and the controller are still there
#: (three processes).  A node that exits unmatches at once; one killed (``kill -9``)
#: is dropped by DDS when its participant's lease runs out (Fast DDS: 20 s by default).
PEER_CHECK_S = 0.5
#: Which node publishes the topic whose publisher count tells that it is there.
PEER_TOPICS = {"plant": TOPIC_PERIOD_PEAKS, "controller": TOPIC_DAMPER_CMD}


class RecordingNode(Node):
    """What the sweep and the road node share: the bag recorder of every topic of
    ``GRAPH_TOPICS``, the ``/saq/excitation`` and ``/saq/segment`` publishers, the
    window reports' subscription, and the start once the plant is matched.  A subclass
    reads its parameters, calls :meth:`open_graph_io` and implements :meth:`begin`
    (the plant is there) and :meth:`on_report` (a window report); ``done`` is a Future."""

    def __init__(self, node_name: str, *, context: Any = None, parameter_overrides: list | None = None) -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [])
        self.done = Future()
        self._bag = None
        self._handles: dict[str, Any] = {}
        self.recorded = 0
        self._last_clock_ns = 0
        self._started = False
        self._recording_subs: dict[str, Any] = {}  # topic -> raw subscription feeding the bag
        self._waiting_since = time.monotonic()
        self._unmatched_logged = False
        self._watch_peers = True  # False in the one-process graph (no peer can be lost)
        self._peers_seen: set[str] = set()
        #: The nodes found gone while the schedule ran, in order ("controller", "plant").
        self.lost: list[str] = []

    def open_graph_io(self, bag_path: str, in_process_topics: frozenset[str],
                      compression: str = DEFAULT_BAG_COMPRESSION) -> None:
        """The bag (``bag_path``; '' = none; MCAP chunks compressed with ``compression``),
        the recording and report subscriptions, the two publishers, and the timer that calls :meth:`begin` once the plant is matched.
        ``in_process_topics``: topics whose publishers hand their bytes to :meth:`tap`
        (the one-process graph); they are recorded from there, not subscribed to."""
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

        q = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
        if bag_path:
            from saq_sweep.io.bags import BagWriter

            self._bag = BagWriter(bag_path, compression=compression)
            for topic, msgtype in GRAPH_TOPICS.items():
                self._handles[topic] = self._bag.add_topic(topic, msgtype)
        types = {CLOCK: "rosgraph_msgs.msg", JOINT_STATE: "sensor_msgs.msg", IMU: "sensor_msgs.msg",
                 FLOAT64_ARRAY: "std_msgs.msg", STRING: "std_msgs.msg"}
        import importlib

        for topic, msgtype in GRAPH_TOPICS.items():
            if topic in _OWN_TOPICS:
                continue  # recorded when published (the last end marker must not race the close)
            if self._bag is None and topic != TOPIC_PERIOD_PEAKS:
                continue  # without a bag only the window reports are needed
            if topic in in_process_topics and topic != TOPIC_PERIOD_PEAKS:
                continue  # recorded through tap()
            cls = getattr(importlib.import_module(types[msgtype]), msgtype.rsplit("/", 1)[1])
            sub = self.create_subscription(cls, topic, self._recorder(topic), q, raw=True)
            if topic == TOPIC_PERIOD_PEAKS:
                self._sub_peaks = sub
            if self._bag is not None:
                self._recording_subs[topic] = sub
        self._pub_exc = self.create_publisher(Float64MultiArray, TOPIC_EXCITATION, excitation_qos())
        self._pub_seg = self.create_publisher(String, TOPIC_SEGMENT, q)
        self._exc = Float64MultiArray()
        self._start_timer = self.create_timer(0.05, self._try_start)
        self._waiting_since = time.monotonic()
        self._watch_peers = not in_process_topics

    # -- recording ---------------------------------------------------------------------
    def tap(self, topic: str) -> Any:
        """The recorder callback for ``topic`` (``saq_plant.shared.ros_support.RecorderTap``), or None
        without a bag or for a topic this node does not record that way."""
        if topic in _OWN_TOPICS or topic == TOPIC_PERIOD_PEAKS or topic not in self._handles:  # no bag: no handles
            return None
        return self._recorder(topic)

    def _recorder(self, topic: str) -> Any:
        """Raw-subscription callback: write the serialized bytes as received.

        Log time = the sample's sim time: ``header.stamp`` of stamped topics (and
        ``/clock``), ``seq`` (= the stamp of the answered measurement, the last float64
        of the CDR payload) for ``/saq/damper_cmd``, else the newest sample stamp seen.
        """
        stamped = topic in STAMPED_TOPICS
        is_peaks = topic == TOPIC_PERIOD_PEAKS
        is_cmd = topic == TOPIC_DAMPER_CMD
        unpack = struct.Struct("<iI").unpack_from

        def cb(raw: bytes) -> None:
            if stamped:
                sec, nsec = unpack(raw, 4)
                t = sec * 1_000_000_000 + nsec
                if t > self._last_clock_ns:
                    self._last_clock_ns = t
            elif is_cmd:
                data = read_float64_array(raw)  # [mode, coefficient, force, seq, ...]
                seq = data[3] if len(data) >= 4 else -1.0
                t = int(seq) if 0.0 <= seq < 9.2e18 else self._last_clock_ns
            else:
                t = self._last_clock_ns
            bag = self._bag
            if bag is not None and not bag.closed:
                bag.write_raw(self._handles[topic], t, raw)
                self.recorded += 1
            if is_peaks:
                self.on_report(deserialize_message(raw, Float64MultiArray))

        return cb

    def _try_start(self) -> None:
        if self._started or not self.context.ok():
            return
        try:
            if self._pub_exc.get_subscription_count() < 1 or self._sub_peaks.get_publisher_count() < 1:
                return  # wait for the plant (both directions matched on this side)
            # The bag records every topic from the start: the schedule begins only when each
            # recording subscription has matched its publisher (a reliable reader gets every
            # message published after the match; before it, messages would be lost).
            unmatched = [t for t, sub in self._recording_subs.items() if sub.get_publisher_count() < 1]
        except RCLError:
            if self.context.ok():
                raise
            return  # the context was shut down (SIGINT/SIGTERM) under this callback
        if unmatched:
            if not self._unmatched_logged and time.monotonic() - self._waiting_since > UNMATCHED_REPORT_S:
                self.get_logger().warning(f"recorder waiting for a publisher of {', '.join(unmatched)}")
                self._unmatched_logged = True
            return
        self._started = True
        self._start_timer.cancel()
        if self._watch_peers:
            self._peer_timer = self.create_timer(PEER_CHECK_S, self._check_peers)
        self.begin()

    def _check_peers(self) -> None:
        """Three processes: say which node was lost.  The controller gone, the plant
        goes on with its fail-safe damper (``saq_plant.node``) and so does the schedule;
        the plant gone, the schedule cannot go on: ``done`` completes with None
        (``lost`` says why; rclpy's ``Future.done`` is False for a cancelled Future) and
        the caller finalizes the bag and keeps every finished frequency."""
        if self.done.done() or not self.context.ok():
            self._peer_timer.cancel()
            return
        try:
            counts = {peer: self.count_publishers(topic) for peer, topic in PEER_TOPICS.items()}
        except RCLError:
            if self.context.ok():
                raise
            return
        for peer, n in counts.items():
            if n > 0:
                self._peers_seen.add(peer)
            elif peer in self._peers_seen and peer not in self.lost:
                self.lost.append(peer)
                if peer == "controller":
                    self.get_logger().warning(f"lost the controller (no publisher of {PEER_TOPICS[peer]}): "
                                              "the plant runs on its fail-safe damper")
                else:
                    self.get_logger().error(f"lost the plant (no publisher of {PEER_TOPICS[peer]}): "
                                            "stopping; the bag keeps what was recorded")
                    self._peer_timer.cancel()
                    self.done.set_result(None)

    def begin(self) -> None:
        """The plant is matched: start the schedule (subclass)."""
        raise NotImplementedError

    def on_report(self, msg: Float64MultiArray) -> None:
        """A window report of the plant (``/saq/period_peaks``; subclass)."""
        raise NotImplementedError

    def publish_excitation(self, data: list[float], label: str = EXCITATION_LABEL) -> None:
        """One ``/saq/excitation`` message (recorded at the current sim time); ``label``:
        that of the harmonic form, or ``ROAD_EXCITATION_LABEL`` (``saq_plant.shared.protocol``)."""
        n = len(data)
        dim = self._exc.layout.dim
        if not dim or dim[0].size != n or dim[0].label != label:
            self._exc.layout.dim = [MultiArrayDimension(label=label, size=n, stride=n)]
        self._exc.data = data
        self._publish_own(self._pub_exc, self._exc)
        self._record_own(TOPIC_EXCITATION, self._exc)

    def publish_segment(self, text: str) -> None:
        """One ``/saq/segment`` marker (recorded at the current sim time)."""
        msg = String()
        msg.data = text
        self._publish_own(self._pub_seg, msg)
        self._record_own(TOPIC_SEGMENT, msg)

    def _publish_own(self, publisher: Any, msg: Any) -> None:
        """``publisher.publish(msg)``; nothing once SIGINT/SIGTERM shut the context down
        under the callback (the bag still gets the message: it was decided)."""
        try:
            publisher.publish(msg)
        except RCLError:
            if self.context.ok():
                raise

    def _record_own(self, topic: str, msg: Any) -> None:
        """Write a message this node publishes straight into the bag, at the current sim time."""
        bag = self._bag
        if bag is not None and not bag.closed:
            bag.write_raw(self._handles[topic], self._last_clock_ns, serialize_message(msg))
            self.recorded += 1

    def wait_excitation_acked(self, timeout_s: float) -> None:
        """Wait (up to ``timeout_s``) until every matched reader acknowledged the last
        ``/saq/excitation`` message: a stop sent just before the node goes arrives."""
        from rclpy.duration import Duration

        self._pub_exc.wait_for_all_acked(Duration(seconds=timeout_s))

    def flush_bag(self) -> None:
        """Close the bag's current chunk (what is recorded so far is on disk)."""
        if self._bag is not None and not self._bag.closed:
            self._bag.flush()

    def close_bag(self) -> None:
        if self._bag is not None and not self._bag.closed:
            self._bag.close()

    def destroy_node(self) -> None:
        self.close_bag()
        super().destroy_node()


class SweepNode(RecordingNode):
    """Schedule + recorder; ``done`` (a Future) completes with the list of SteadyState."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_sweep", in_process_topics: frozenset[str] = frozenset()) -> None:
        """``in_process_topics``: topics whose publishers hand their bytes to :meth:`tap`
        (the one-process graph); they are recorded from there, not subscribed to."""
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides)
        values = declare_and_read(self, SWEEP_PARAMETERS)
        self.undeclared_overrides = warn_undeclared_overrides(self)
        self.config = SweepConfig.from_values(values)
        self.results: list[SteadyState] = []
        #: Called with each frequency's result as soon as it is judged (``saq sweep``
        #: appends its CSV row there, so a killed run keeps every finished frequency).
        self.on_result: Callable[[SteadyState], None] | None = None
        self.open_graph_io(self.config.bag_path, in_process_topics, self.config.bag_compression)
        self._seg: _Segment | None = None
        self._first_report: tuple[float, int] | None = None  # (perf_counter, end stamp ns)
        self._last_report: tuple[float, int] | None = None
        self._next = 0
        bag = f"{self.config.bag_path} ({self.config.bag_compression})" if self.config.bag_path else "(none)"
        self.get_logger().info(f"sweep: {len(self.config.omegas)} frequencies, A={self.config.amplitude_m:g} m, "
                               f"bag {bag}")

    # -- schedule ----------------------------------------------------------------------
    def begin(self) -> None:
        self._start_segment()

    def _publish_exc(self, w: float, a: float, idx: int) -> None:
        self.publish_excitation(encode_excitation(w, a, idx, 0.0, from_rest=idx >= 0 and self.config.from_rest(idx)))

    def _publish_marker(self, event: str, idx: int, w: float, status: str | None = None,
                        result: SteadyState | None = None) -> None:
        """Segment start (with the steady-state criteria) and end (with the result)."""
        extra: dict[str, Any] | None = None
        if event == "start":
            extra = {"criteria": self.config.criteria.as_dict()}
        elif result is not None:
            def num(v: float) -> float | None:
                return float(v) if math.isfinite(v) else None

            extra = {"T_acc": num(result.T_acc), "T_susp": num(result.T_susp), "T_tire": num(result.T_tire),
                     "periods": int(result.periods), "result": result.status}
        self.publish_segment(encode_segment(event, idx, w, self.config.amplitude_m, status, extra=extra).data)

    def _start_segment(self) -> None:
        i = self._next
        w = self.config.omegas[i]
        self._seg = _Segment(i, w)
        self._publish_marker("start", i, w)
        self._publish_exc(w, self.config.amplitude_m, i)

    def on_report(self, msg: Float64MultiArray) -> None:
        d = msg.data
        seg = self._seg
        if seg is None or int(d[0]) != seg.index or self.done.done():
            return
        now = time.perf_counter()
        if self._first_report is None:
            self._first_report = (now, int(d[8]))
        self._last_report = (now, int(d[8]))
        seg.peaks.append(np.array(d[2:5], dtype=float))
        seg.switches.append(int(d[5]))
        seg.failsafe_steps += int(d[7])
        result = self._judge(seg)
        if result is None:
            self._publish_exc(seg.omega, self.config.amplitude_m, seg.index)  # go on
            return
        self.results.append(result)
        self._publish_marker("end", seg.index, seg.omega, "ok" if result.converged else result.status, result)
        self.flush_bag()  # the segment, end marker included, is on disk before its CSV row
        if self.on_result is not None:
            self.on_result(result)
        self._next += 1
        if self._next < len(self.config.omegas):
            self._start_segment()
        else:
            self._stop_shaker()
            self.get_logger().info("sweep: schedule complete")
            self.done.set_result(self.results)

    def _stop_shaker(self) -> None:
        """The schedule's end: no segment open, the shaker stopped, the plant released."""
        self._seg = None
        self._publish_exc(1.0, 0.0, -1)

    def stop_schedule(self, timeout_s: float = 2.0) -> None:
        """Stop before the schedule is done: the schedule's end message, delivered
        (acknowledged, up to ``timeout_s``) before the node goes."""
        self._stop_shaker()
        self.wait_excitation_acked(timeout_s)

    def _judge(self, seg: _Segment) -> SteadyState | None:
        return judge_windows(seg.peaks, seg.switches, seg.omega, self.config.amplitude_m, self.config.criteria)

    def lockstep_rate(self) -> tuple[float, float]:
        """(sim seconds, wall seconds) between the first and the last window report."""
        if self._first_report is None or self._last_report is None:
            return 0.0, 0.0
        return ((self._last_report[1] - self._first_report[1]) * 1e-9,
                self._last_report[0] - self._first_report[0])



def _run_schedule(node: SweepNode, stops: Sequence[int] = ()) -> int:
    """Spin until the schedule is done; write the CSV and print the results.  When the
    plant was lost the finished frequencies are written and printed all the same, and
    the exit status is 1.  Stopped (SIGINT/SIGTERM) before the schedule was done: the
    stop goes out first (the plant holds, as at the schedule's end), then the CSV of the
    frequencies finished; exit status 1."""
    spin_events(node, until=node.done, stops=stops)
    lost_plant = "plant" in node.lost
    if not node.done.done():
        if not node.context.ok():
            return 1  # the context is gone (an external shutdown): nothing can be told
        node.stop_schedule()
        _write_results(node)
        return 1  # the bag is finalized on destroy
    node.close_bag()
    _write_results(node)
    sim_s, wall_s = node.lockstep_rate()
    print(f"# lockstep sim_s={sim_s:.6f} wall_s={wall_s:.6f}")
    if lost_plant:
        print(f"sweep: error: lost the plant after {len(node.results)} of {len(node.config.omegas)} frequencies",
              file=sys.stderr)
        return 1
    return 0


def _write_results(node: SweepNode) -> None:
    """The finished frequencies: ``csv_path`` (atomically, when set) and stdout."""
    from saq_plant.model.steady import Transmissibility

    path = node.config.csv_path
    if path:
        from pathlib import Path

        from saq_plant.shared.atomic import write_atomic

        write_atomic(Path(path), Transmissibility.from_results(node.results).to_csv())
    for r in node.results:
        print(f"{r.omega_rad_s!r},{r.T_acc!r},{r.T_susp!r},{r.T_tire!r},{r.status},{r.periods},"
              f"switches_per_period={r.switches_per_period:g}")


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_sweep sweep --ros-args -p bag_path:=out/bag -p omegas:='8,30'``.

    Spins until the schedule is done; the bag is finalized on every exit path.
    """
    return run_node(SweepNode, args, "sweep", work=_run_schedule)
