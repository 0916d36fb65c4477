"""ROS 2 helpers the SAQ nodes share: QoS, parameters, in-process recording, running.

Used by the plant, controller, sweep and replay nodes (names, types and layouts of the
topics: :mod:`saq_plant.shared.protocol`; CDR reading and packing: :mod:`saq_plant.shared.cdr`).

* :func:`lockstep_qos`, :func:`excitation_qos`: the QoS profiles of the docs' ROS interface page's
  "Topics and message encoding" (every topic reliable and volatile but
  ``/saq/excitation``: transient-local, depth 1).
* :func:`declare_and_read`: declare a node's parameter table with descriptors (ranges,
  descriptions, read-only) and return the values, checked; a wrong value raises one
  :class:`~saq_plant.shared.errors.ParameterError` line ``name: problem``;
  :func:`warn_undeclared_overrides`: name, in one warning, every override the node did
  not declare (a misspelt ``-p omega_list:=8,20`` is otherwise ignored without a word).
* :data:`RecorderTap`, :func:`raw_sender`: publishers that also hand their CDR bytes
  to an in-process recorder (``saq_sweep.nodes.graph``).
* :func:`measurement_layout`, :func:`command_layout`: the packed CDR templates of the
  lockstep pair (the plant's ``/saq/measurements``, the controller's ``/saq/damper_cmd``;
  :class:`saq_plant.shared.cdr.FixedLayout`), one home for the nodes and the benchmarks.
* :func:`spin_events`, :func:`run_node`: the Jazzy run pattern of every node's
  ``main`` (one clear line on bad parameters, quiet Ctrl-C and SIGTERM, shutdown on
  every path; a stop signal during start-up is held until the node is built,
  ``saq_plant.shared.entry_points``).
"""

from __future__ import annotations

import faulthandler
import signal
import sys
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions

from saq_plant.shared.entry_points import (STOP_SIGNALS, defer_stop_signals, ignore_stop_signals, release_stop_signals,
                                          stop_signals_deferred)
from saq_plant.shared.errors import ParameterError, SaqError

__all__ = [
    "ParameterTable", "RecorderTap", "lockstep_qos", "excitation_qos", "declare_and_read", "warn_undeclared_overrides",
    "raw_sender",
    "measurement_layout", "command_layout", "spin_events", "run_node",
]

#: A node's parameters: name -> (type, default, description, (lo, hi) or None).  ``float``
#: parameters accept integers (``zeta:=1``); ``object`` is any number, list or string.
ParameterTable = dict[str, tuple[type, Any, str, "tuple[float, float] | None"]]

#: In-process recording (``saq_sweep.nodes.graph``): topic name -> the recorder's callback for
#: that topic's CDR bytes, or None where the topic is recorded through its subscription.
RecorderTap = Callable[[str], "Callable[[bytes], None] | None"]


def lockstep_qos() -> Any:
    """Reliable, volatile, keep last 100: every SAQ topic of the plant and the controller
    but ``/saq/excitation`` (docs/ros-interface.md, "Topics")."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)


def measurement_layout() -> Any:
    """The plant's ``/saq/measurements`` as a :class:`~saq_plant.shared.cdr.FixedLayout`: a
    JointState named :data:`~saq_plant.shared.protocol.PLANT_MEASUREMENT_NAMES`, packed from
    (stamp ns, the six positions); velocity and effort zeros of the same length (kept
    filled, ``saq_plant.shared.protocol``)."""
    from sensor_msgs.msg import JointState

    from saq_plant.shared.cdr import FixedLayout
    from saq_plant.shared.protocol import PLANT_MEASUREMENT_NAMES

    n = len(PLANT_MEASUREMENT_NAMES)
    msg = JointState(name=list(PLANT_MEASUREMENT_NAMES), position=[0.0] * n, velocity=[0.0] * n, effort=[0.0] * n)
    return FixedLayout(msg, ("header.stamp", "position"))


def command_layout(n: int) -> Any:
    """An ``n``-value ``/saq/damper_cmd`` as a :class:`~saq_plant.shared.cdr.FixedLayout`, packed
    from its data (label ``saq_plant.shared.protocol.DAMPER_CMD_LABELS[n]``, size = stride = n)."""
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from saq_plant.shared.cdr import FixedLayout
    from saq_plant.shared.protocol import DAMPER_CMD_LABELS

    msg = Float64MultiArray(data=[0.0] * n)
    msg.layout.dim = [MultiArrayDimension(label=DAMPER_CMD_LABELS[n], size=n, stride=n)]
    return FixedLayout(msg, ("data",))


def excitation_qos() -> Any:
    """``/saq/excitation``: reliable, transient-local, depth 1 -- the newest schedule
    decision reaches a plant whose reader matched after it was sent (DDS discovery is
    not symmetric: the sweep may see the plant's reader before the plant sees the
    sweep's writer, and a volatile start message would be lost: the sweep would wait
    forever)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _bounds(rng: tuple[float, float], typ: type) -> str:
    if typ is int:
        return f"[{int(rng[0])}, {int(rng[1])}]"
    return f"[{rng[0]:g}, {rng[1]:g}]"


def _refused_value(node: Any, name: str, desc: str) -> Any:
    """The value rclpy refused for ``name`` (its override), read back for the error line.

    rclpy's exceptions carry no value; a declaration without type or range cannot be
    refused and returns the override.  Only called on the way to stopping the node."""
    from rcl_interfaces.msg import ParameterDescriptor

    d = ParameterDescriptor(name=name, description=desc, read_only=True, dynamic_typing=True)
    return node.declare_parameter(name, None, d).value


def warn_undeclared_overrides(node: Any) -> tuple[str, ...]:
    """Warn once about every parameter override (``--ros-args -p``, a params file, or the
    constructor's ``parameter_overrides``) that ``node`` did not declare -- rclpy ignores
    those silently, so a misspelt or foreign parameter would leave the node on its
    defaults -- and return their names.  Call it once the node has declared everything.

    rclpy (Jazzy) keeps a node's overrides in ``Node._parameter_overrides`` and offers no
    public accessor (rclcpp has ``NodeParametersInterface::get_parameter_overrides``);
    this is the one place SAQ reads it."""
    overrides = getattr(node, "_parameter_overrides", {})
    declared = set(node.list_parameters([], 0).names)
    unknown = tuple(sorted(name for name in overrides if name not in declared))
    if unknown:
        node.get_logger().warning(
            f"parameter{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}: not declared by "
            f"{node.get_name()}, ignored (its parameters: {', '.join(sorted(declared))})")
    return unknown


def declare_and_read(node: Any, table: ParameterTable) -> dict[str, Any]:
    """Declare every parameter of ``table`` with a descriptor and range; return values.

    Parameters are read-only.  A ``float`` parameter is declared with dynamic typing,
    so an integer given for it (``-p zeta:=1``) is accepted and returned as a float
    (rclpy keeps the override's INTEGER type); the range is checked here for both.
    A wrong type or an out-of-range value raises :class:`ParameterError` naming the
    parameter once, e.g. ``zeta: must be in [-1, 100] (got -3.0)``.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.parameter import Parameter

    kinds = {int: Parameter.Type.INTEGER, str: Parameter.Type.STRING, bool: Parameter.Type.BOOL}
    expected = {float: "a number", int: "an integer", str: "a string", bool: "true or false"}
    values: dict[str, Any] = {}
    for name, (typ, default, desc, rng) in table.items():
        if typ is object:  # a number, a list of numbers or a comma-separated string
            d = ParameterDescriptor(name=name, description=desc, read_only=True, dynamic_typing=True)
            values[name] = node.declare_parameter(name, default, d).value
            continue
        if typ is float:
            d = ParameterDescriptor(name=name, description=desc, read_only=True, dynamic_typing=True)
        else:
            d = ParameterDescriptor(name=name, type=kinds[typ].value, description=desc, read_only=True)
        if rng is not None and typ is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(rng[0]), to_value=float(rng[1]), step=0.0)]
        elif rng is not None and typ is int:
            d.integer_range = [IntegerRange(from_value=int(rng[0]), to_value=int(rng[1]), step=1)]
        try:
            value = node.declare_parameter(name, default, d).value
        except InvalidParameterTypeException:
            raise ParameterError(f"{name}: expected {expected[typ]} "
                                 f"(got {_refused_value(node, name, desc)!r})") from None
        except InvalidParameterValueException:  # out of the descriptor's range
            if rng is None:
                raise
            raise ParameterError(f"{name}: must be in {_bounds(rng, typ)} "
                                 f"(got {_refused_value(node, name, desc)!r})") from None
        if typ is float:
            if not _number(value):
                raise ParameterError(f"{name}: expected a number (got {value!r})")
            value = float(value)
            if rng is not None and not rng[0] <= value <= rng[1]:  # (an integer: rclpy checked doubles)
                raise ParameterError(f"{name}: must be in {_bounds(rng, typ)} (got {value!r})")
        values[name] = value
    return values


def raw_sender(publisher: Any, tap: RecorderTap | None) -> Callable[[bytes], None]:
    """``publisher.publish`` for CDR bytes, also handing them to an in-process recorder.

    In one process the sweep's recorder would otherwise receive every message through a
    DDS subscription of its own: one more delivery and executor dispatch per message,
    a third of the one-process graph's time at 1 kHz.  The bag gets the same bytes."""
    record = tap(publisher.topic_name) if tap is not None else None
    if record is None:
        return publisher.publish
    publish = publisher.publish

    def send(raw: bytes) -> None:
        publish(raw)
        record(raw)

    return send


def spin_events(node: Any, stops: Sequence[int] = (), until: Any = None) -> None:
    """Spin ``node`` on an EventsExecutor until shutdown, until Future ``until`` is done,
    or until ``stops`` (the stop signals ``run_node`` received) is not empty.

    This is ``rclpy.spin(node)`` with the faster ``rclpy.experimental.EventsExecutor``.
    Its own ``spin()`` busy-waits on Jazzy (measured: one core at ~90 % with an idle
    node), so it is driven with ``spin_until_future_complete(..., timeout_sec)``, which
    sleeps while idle and returns at least every 0.2 s, when a stop signal's handler runs.
    """
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future

    if not node.context.ok():
        return  # stopped (SIGTERM) before it spun: the executor would refuse the context
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    never = Future() if until is None else until
    try:
        while node.context.ok() and not never.done() and not stops:
            executor.spin_until_future_complete(never, timeout_sec=0.2)
    except _rclpy.RCLError:
        if node.context.ok():
            raise
        # SIGINT/SIGTERM shut the context down between the test and the wait
    finally:
        executor.shutdown(timeout_sec=1.0)


#: Seconds the DDS teardown of a node may take after its files are closed (``run_node``).
SHUTDOWN_LIMIT_S = 10.0


def run_node(node_factory: Any, args: list[str] | None = None, label: str = "saq", *,
             work: Any = None, errors: tuple[type[BaseException], ...] = ()) -> int:
    """Init, build the node (one clear line on bad parameters), run it, shut down.

    ``work(node, stops)`` runs the node (default: spin until shutdown or a stop signal)
    and may return an exit status; ``stops`` is the list of stop signals received so
    far, empty while none came.  ``errors`` are further start-up exceptions reported as
    one line.  The Jazzy pattern: KeyboardInterrupt / ExternalShutdownException end
    quietly, the node is destroyed and rclpy shut down on every path.  SIGINT and SIGTERM
    are deferred (blocked, kept pending) from here -- from the entry point's first line
    when it comes through ``saq_plant.shared.entry_points`` -- until the node is built: a
    stop during ``rclpy.init`` or the constructor (which may open a bag) is handled by the
    shutdown path below, not in the middle of it.  Neither raises anything, nor shuts the
    context down: rclpy installs no signal handler here (``SignalHandlerOptions.NO``), the
    Python handler only notes the signal and :func:`spin_events` returns within 0.2 s, so
    that ``work`` can still tell the other nodes (the sweep and road nodes publish the
    stop, which lets the plant hold) and write what it finished before the node goes --
    a ``KeyboardInterrupt`` raised at any bytecode, inside a callback, would be logged
    by the executor as ``[FATAL] Exception in '...' callback`` with its stack.  After the node is
    destroyed (bag finalized) one line, ``<label>: stopped by SIGINT``, goes to stderr.
    ``kill -USR1 <pid>`` prints every thread's Python stack to stderr (``faulthandler``:
    what a node that does not stop is doing) and the node goes on.  A node whose DDS
    teardown has not ended :data:`SHUTDOWN_LIMIT_S` after its bag is closed exits with
    status 1 after printing its stacks (an upstream Fast DDS deadlock; comment below).
    """
    from rclpy.exceptions import (
        InvalidParameterTypeException, InvalidParameterValueException, ParameterException)
    from rclpy.executors import ExternalShutdownException

    stops: list[int] = []
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    deferred_at_entry = stop_signals_deferred()  # entered through entry_points.run_main
    previous = {s: signal.signal(s, lambda signum, _frame: stops.append(signum)) for s in STOP_SIGNALS}
    defer_stop_signals()
    node = None
    try:
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            node = node_factory()
        except (SaqError, ValueError, ParameterException, InvalidParameterValueException,
                InvalidParameterTypeException, *errors) as exc:
            print(f"{label}: error: {exc}", file=sys.stderr)
            return 2
        finally:
            release_stop_signals()  # a pending stop is delivered here, inside the quiet path
        status = (work or spin_events)(node, stops)
        return int(status) if status is not None else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        try:
            if node is not None:
                close_files = getattr(node, "close_bag", None)  # a recording node: its bag first, unbounded
                if close_files is not None:
                    close_files()
                # Fast DDS can deadlock deleting the participant while a discovery
                # callback runs (seen once on CI: the main thread spinning in
                # DomainParticipant::set_listener, a listener thread blocked in
                # onReaderDiscovery as the other nodes left; cf. eProsima/Fast-DDS#6513).
                # The C watchdog needs no GIL: a teardown still running after
                # SHUTDOWN_LIMIT_S prints the stacks and exits 1.
                faulthandler.dump_traceback_later(SHUTDOWN_LIMIT_S, exit=True)
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            faulthandler.cancel_dump_traceback_later()
        # The node is gone: a signal from here on finds the work done.  An executable
        # (``entry_points.run_main``) ignores them until it has exited, so a late one cannot
        # kill it by the default action with its status lost; an in-process caller gets
        # its handlers back.
        if deferred_at_entry:
            ignore_stop_signals()
        else:
            for s, handler in previous.items():
                signal.signal(s, handler)
        faulthandler.unregister(signal.SIGUSR1)
        if stops:
            print(f"{label}: stopped by {signal.Signals(stops[0]).name}", file=sys.stderr, flush=True)
