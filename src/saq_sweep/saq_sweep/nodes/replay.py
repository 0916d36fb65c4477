"""Replay node: publishes a bag's messages on their topics, with the bag's timing.

Two uses (issue "Bags in, transmissibility out"):

(a) *Controller on recorded data* -- replay ``/saq/measurements`` of a bag (recorded by
    SAQ or by a rig) to a live controller node and record what it would have commanded;
    ``step_topic``/``answer_topic`` make the replay wait for the controller's answer to
    each measurement (lockstep), so the comparison with the damper commands logged in the
    bag is exact, independent of DDS timing.
(b) *Model validation* -- see ``saq_sweep.analysis.validate``: the recorded base motion drives the
    plant and the model's response is compared with the measured one.

Messages are published as the serialized CDR bytes found in the bag (no decode), so any
stock message type works.  With ``mapping`` (a topic-mapping YAML, as ``saq report
--mapping`` reads) the bag is a rig-layout recording instead: its mapped channels are
published as ``/saq/measurements`` (``saq_sweep.analysis.replaycheck.read_measurements``:
suspension and tire deflection, relative velocity, sprung acceleration at the bag's
sample times, sprung velocity NaN -- not measured), stamped with the sample time, so
an unchanged controller node runs on measured data (``saq replay-check``).  ``/clock`` carries the bag's log time (or is not published).
Parameters: ``bag``, ``mapping``, ``rate`` (playback factor; 0 = as fast as answers allow),
``remap`` ("FROM:=TO,..."), ``exclude`` (topics not replayed), ``clock``,
``step_topic``, ``answer_topic``, ``answer_timeout_s``.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from saq_plant.shared.protocol import JOINT_STATE, TOPIC_CLOCK, TOPIC_MEASUREMENTS
from saq_plant.shared.ros_support import declare_and_read, warn_undeclared_overrides, run_node

__all__ = ["ReplayConfig", "ReplayNode", "REPLAY_PARAMETERS", "message_class", "main"]

REPLAY_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "bag": (str, "", "rosbag2 bag directory or .mcap file to replay", None),
    "mapping": (str, "", "topic-mapping YAML of a rig-layout bag: replay its channels as /saq/measurements "
                "('' = replay the bag's own topics)", None),
    "rate": (float, 1.0, "playback rate factor (1 = recorded timing; 0 = as fast as possible)", (0.0, 1000.0)),
    "remap": (str, "", "comma-separated topic remappings FROM:=TO", None),
    "exclude": (str, TOPIC_CLOCK, "comma-separated topics that are not replayed", None),
    "only": (str, "", "comma-separated topics to replay (empty: every topic not excluded)", None),
    "clock": (bool, True, f"publish {TOPIC_CLOCK} with the bag's log time", None),
    "step_topic": (str, "", "after each message on this topic, wait for one on answer_topic", None),
    "answer_topic": (str, "", "topic whose messages answer step_topic (lockstep replay)", None),
    "answer_timeout_s": (float, 5.0, "longest wait for an answer (s, wall clock)", (0.001, 3600.0)),
}


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Name`` (e.g. ``sensor_msgs/msg/JointState``)."""
    parts = msgtype.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise ValueError(f"bag: unsupported message type {msgtype!r}")
    module = importlib.import_module(f"{parts[0]}.msg")
    try:
        return getattr(module, parts[2])
    except AttributeError:
        raise ValueError(f"bag: message type {msgtype!r} is not installed") from None


def _csv(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


@dataclass(frozen=True)
class ReplayConfig:
    bag: str
    mapping: str = ""
    rate: float = 1.0
    remap: tuple[tuple[str, str], ...] = ()
    exclude: tuple[str, ...] = (TOPIC_CLOCK,)
    only: tuple[str, ...] = ()
    clock: bool = True
    step_topic: str = ""
    answer_topic: str = ""
    answer_timeout_s: float = 5.0

    def __post_init__(self) -> None:
        if not self.bag:
            raise ValueError("bag: no bag given (parameter 'bag')")
        if self.rate < 0.0:
            raise ValueError(f"rate: must be >= 0 (got {self.rate})")
        if bool(self.step_topic) != bool(self.answer_topic):
            raise ValueError("step_topic: lockstep replay needs both step_topic and answer_topic")

    @classmethod
    def from_values(cls, v: dict[str, Any]) -> "ReplayConfig":
        remap = []
        for item in _csv(v["remap"]):
            src, sep, dst = item.partition(":=")
            if not sep or not src or not dst:
                raise ValueError(f"remap: expected FROM:=TO, got {item!r}")
            remap.append((src, dst))
        return cls(
            bag=v["bag"], mapping=v["mapping"], rate=v["rate"], remap=tuple(remap), exclude=_csv(v["exclude"]), only=_csv(v["only"]),
            clock=v["clock"],
            step_topic=v["step_topic"], answer_topic=v["answer_topic"], answer_timeout_s=v["answer_timeout_s"],
        )

    def replays(self, topic: str) -> bool:
        return topic not in self.exclude and (not self.only or topic in self.only)

    def target(self, topic: str) -> str:
        for src, dst in self.remap:
            if topic == src:
                return dst
        return topic


class ReplayNode(Node):
    """Publishes a bag; ``run(executor)`` drives it to the end."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 config: ReplayConfig | None = None, node_name: str = "saq_replay",
                 measurements: Any = None, keep_answers: bool = False) -> None:
        """``measurements``: a ``replaycheck.Measurements`` already read (with ``mapping``);
        ``keep_answers``: keep each answer's bytes in ``answer_log``."""
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [])
        from saq_sweep.io.bags import BagReader

        values = declare_and_read(self, REPLAY_PARAMETERS)
        self.undeclared_overrides = warn_undeclared_overrides(self)
        self.config = config if config is not None else ReplayConfig.from_values(values)
        self.answer_log: list[bytes] | None = [] if keep_answers else None
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        self._pubs: dict[str, Any] = {}
        self._reader: Any = None
        if self.config.mapping or measurements is not None:
            self._topics = {TOPIC_MEASUREMENTS: JOINT_STATE}
            stream = _measurement_stream(self.config, measurements)
        else:
            self._reader = BagReader(self.config.bag)  # NotABagError names the path
            self._topics = self._reader.topics()
            stream = None
        for topic, msgtype in self._topics.items():
            if not self.config.replays(topic):
                continue
            self._pubs[topic] = self.create_publisher(message_class(msgtype), self.config.target(topic), qos)
        self._clock_pub = None
        if self.config.clock:
            from rosgraph_msgs.msg import Clock

            self._clock_pub = self.create_publisher(Clock, TOPIC_CLOCK, qos)
        self.answers = 0
        if self.config.answer_topic:
            # Any type will do: the raw subscription only counts answers.
            answer_type = self._answer_type()
            self.create_subscription(answer_type, self.config.answer_topic, self._on_answer, qos, raw=True)
        self.published = 0
        self.lockstep_lost = False
        self._stream: Iterator[tuple[str, int, bytes, str]] = (
            m for m in (stream if stream is not None else self._reader.raw_messages()) if m[0] in self._pubs
        )

    def _answer_type(self) -> Any:
        for topic, msgtype in self._topics.items():
            if topic == self.config.answer_topic:
                return message_class(msgtype)
        from std_msgs.msg import Float64MultiArray

        return Float64MultiArray

    def _on_answer(self, raw: Any) -> None:
        self.answers += 1
        if self.answer_log is not None:
            self.answer_log.append(raw)

    @property
    def truncated(self) -> bool:
        return self._reader is not None and bool(self._reader.truncated)

    def subscribers_ready(self, topics: tuple[str, ...]) -> bool:
        """Whether every publisher of ``topics`` (bag names) has a matched subscriber."""
        return all(self._pubs[t].get_subscription_count() > 0 for t in topics if t in self._pubs)

    def run(self, executor: Any, stops: Sequence[int] = ()) -> int:
        """Publish every message (paced by ``rate``, lockstep when configured) until the
        bag ends or ``stops`` (the stop signals ``run_node`` received) is not empty;
        return the count."""
        from rosgraph_msgs.msg import Clock

        clock = Clock()
        wall0: float | None = None
        t0: int | None = None
        for topic, t_ns, raw, _msgtype in self._stream:
            if stops:
                break
            if t0 is None:
                t0, wall0 = t_ns, time.monotonic()
            if self.config.rate > 0.0 and wall0 is not None:
                due = wall0 + (t_ns - t0) * 1e-9 / self.config.rate
                while not stops and (left := due - time.monotonic()) > 0:
                    executor.spin_once(timeout_sec=min(left, 0.05))
            if self._clock_pub is not None:
                clock.clock.sec, clock.clock.nanosec = divmod(t_ns, 1_000_000_000)
                self._clock_pub.publish(clock)
            before = self.answers
            self._pubs[topic].publish(raw)
            self.published += 1
            if topic == self.config.step_topic and not self.lockstep_lost:
                deadline = time.monotonic() + self.config.answer_timeout_s
                while self.answers == before and time.monotonic() < deadline and not stops:
                    executor.spin_once(timeout_sec=0.01)
                if self.answers == before and not stops:
                    # Nobody answers: carry on without waiting (once), instead of stalling
                    # for the timeout at every remaining message.  (A stop ended the wait:
                    # that is no lost lockstep.)
                    self.lockstep_lost = True
                    self.get_logger().warning(f"replay: no answer on {self.config.answer_topic} within "
                                              f"{self.config.answer_timeout_s} s; replaying on without lockstep")
            else:
                executor.spin_once(timeout_sec=0.0)
        return self.published

    def destroy_node(self) -> None:
        if self._reader is not None:
            self._reader.close()
        super().destroy_node()


def _measurement_stream(config: ReplayConfig, meas: Any) -> Iterator[tuple[str, int, bytes, str]]:
    """``/saq/measurements`` CDR bytes of a rig-layout bag (``mapping``), one per sample."""
    from sensor_msgs.msg import JointState

    from saq_plant.shared.cdr import FixedLayout
    from saq_plant.shared.protocol import MEASUREMENT_CHANNELS

    if meas is None:
        from saq_sweep.analysis.mapping import TopicMapping
        from saq_sweep.analysis.replaycheck import read_measurements

        meas = read_measurements(config.bag, TopicMapping.from_yaml(config.mapping))
    proto = JointState(name=list(MEASUREMENT_CHANNELS))
    n = len(MEASUREMENT_CHANNELS)
    proto.position, proto.velocity, proto.effort = [0.0] * n, [0.0] * n, [0.0] * n
    layout = FixedLayout(proto, ("header.stamp", "position"))
    rows = meas.values.tolist()

    def gen() -> Iterator[tuple[str, int, bytes, str]]:
        for t_ns, row in zip(meas.t_ns.tolist(), rows):
            yield TOPIC_MEASUREMENTS, int(t_ns), layout.pack(int(t_ns), tuple(row)), JOINT_STATE

    return gen()


def _parse_cli(argv: list[str]) -> Any:
    """``replay BAG [--rate R] [--remap A:=B] ...``: plain options, mapped to parameters."""
    import argparse

    p = argparse.ArgumentParser(prog="replay", description="Publish a bag's messages with its timing as /clock.")
    p.add_argument("bag", nargs="?", default=None, help="rosbag2 bag directory or .mcap file")
    p.add_argument("--mapping", default=None, metavar="FILE",
                   help="topic mapping of a rig-layout bag: publish its channels as /saq/measurements")
    p.add_argument("--rate", type=float, default=None, help="playback rate factor (0: as fast as possible)")
    p.add_argument("--remap", action="append", default=[], metavar="FROM:=TO", help="topic remapping (repeatable)")
    p.add_argument("--exclude", action="append", default=[], metavar="TOPIC", help="topic not replayed (repeatable)")
    p.add_argument("--only", action="append", default=[], metavar="TOPIC", help="replay only these topics")
    p.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    p.add_argument("--step-topic", default=None, help="lockstep: wait for an answer after each message on it")
    p.add_argument("--answer-topic", default=None, help="lockstep: the answering topic")
    return p.parse_args(argv)


def _overrides(ns: Any) -> list[Any]:
    from rclpy.parameter import Parameter

    out = []
    if ns.bag is not None:
        out.append(Parameter("bag", value=str(ns.bag)))
    if ns.mapping is not None:
        out.append(Parameter("mapping", value=str(ns.mapping)))
    if ns.rate is not None:
        out.append(Parameter("rate", value=float(ns.rate)))
    if ns.remap:
        out.append(Parameter("remap", value=",".join(ns.remap)))
    if ns.exclude:
        out.append(Parameter("exclude", value=",".join([TOPIC_CLOCK, *ns.exclude])))
    if ns.only:
        out.append(Parameter("only", value=",".join(ns.only)))
    if ns.no_clock:
        out.append(Parameter("clock", value=False))
    if ns.step_topic is not None:
        out.append(Parameter("step_topic", value=ns.step_topic))
    if ns.answer_topic is not None:
        out.append(Parameter("answer_topic", value=ns.answer_topic))
    return out


def _replay(node: ReplayNode, stops: Sequence[int] = ()) -> int:
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    count = node.run(executor, stops)
    node.get_logger().info(f"replay: published {count} messages from {node.config.bag}")
    return 0


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_sweep replay BAG [--rate 2.0] [--remap A:=B] [--ros-args ...]``"""
    import sys

    from rclpy.utilities import remove_ros_args

    from saq_sweep.io.bags import BagError
    from saq_sweep.analysis.mapping import MappingError, ReportError

    argv = list(sys.argv if args is None else ["replay", *args])
    ns = _parse_cli(remove_ros_args(argv)[1:])
    return run_node(lambda: ReplayNode(parameter_overrides=_overrides(ns)), argv, "replay",
                    work=_replay, errors=(BagError, MappingError, ReportError))
