"""Live-view node: subscribes to the graph's topics and feeds a Foxglove server.

``LiveNode`` (parameters ``host`` = 127.0.0.1, ``port`` = 8765, ``max_rate_hz`` = 200)
starts a :class:`saq_sweep.nodes.foxglove.LiveBridge` and hands it every sample of
``/saq/joint_states``, ``/saq/imu``, ``/saq/damper_cmd``, ``/saq/excitation``,
``/saq/period_peaks`` and ``/saq/segment`` (channels and fields: ``saq_sweep.nodes.foxglove``).
The per-period topics are read best-effort (a slow viewer never holds the lockstep
back; the plant's and controller's writers are reliable, which a best-effort reader
matches), the command from its raw CDR bytes; ``/saq/excitation`` with its own
transient-local QoS, so the current schedule arrives on start.

``saq live`` runs it (``saq_sweep.cli.tools_cmd``); ``ros2 run saq_sweep live --ros-args
-p port:=8765`` too (``main``: it only spins the node).
"""

from __future__ import annotations

from typing import Any

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, String

from saq_plant.shared.cdr import read_float64_array
from saq_plant.shared.protocol import (
    TOPIC_DAMPER_CMD, TOPIC_EXCITATION, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_PERIOD_PEAKS, TOPIC_SEGMENT)
from saq_plant.shared.ros_support import declare_and_read, warn_undeclared_overrides, excitation_qos, lockstep_qos, run_node

from saq_sweep.nodes.foxglove import DEFAULT_HOST, DEFAULT_PORT, LiveBridge

__all__ = ["LIVE_PARAMETERS", "LiveNode", "main"]

LIVE_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "host": (str, DEFAULT_HOST, "address the Foxglove WebSocket server binds (default: loopback only)", None),
    "port": (int, DEFAULT_PORT, "TCP port of the server (0: a free one)", (0, 65535)),
    "max_rate_hz": (float, 200.0, "most messages a second (wall time) forwarded per per-period channel; 0: all",
                    (0.0, 1e6)),
}


def _stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class LiveNode(Node):
    """The graph's topics -> :attr:`bridge` (a running Foxglove server)."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_live") -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [])
        values = declare_and_read(self, LIVE_PARAMETERS)
        self.undeclared_overrides = warn_undeclared_overrides(self)
        try:
            self.bridge = LiveBridge(values["host"], values["port"], max_rate_hz=values["max_rate_hz"])
        except RuntimeError as exc:  # the SDK's error when it cannot listen there
            which = "port" if "in use" in str(exc) else "host"
            raise ValueError(f"{which}: cannot serve on {values['host']}:{values['port']} ({exc})") from None
        fast = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
        b = self.bridge
        self.create_subscription(
            JointState, TOPIC_JOINT_STATES,
            lambda m: b.on_joint_states(_stamp_ns(m), m.position, m.velocity, m.effort), fast)
        self.create_subscription(Imu, TOPIC_IMU, lambda m: b.on_imu(_stamp_ns(m), m.linear_acceleration.z), fast)
        self.create_subscription(Float64MultiArray, TOPIC_DAMPER_CMD,
                                 lambda raw: b.on_damper_cmd(read_float64_array(raw)), fast, raw=True)
        self.create_subscription(Float64MultiArray, TOPIC_EXCITATION, lambda m: b.on_excitation(m.data),
                                 excitation_qos())
        self.create_subscription(Float64MultiArray, TOPIC_PERIOD_PEAKS, lambda m: b.on_period_peaks(m.data),
                                 lockstep_qos())
        self.create_subscription(String, TOPIC_SEGMENT, lambda m: b.on_segment(m.data), lockstep_qos())
        self.get_logger().info(f"live: Foxglove WebSocket server on {b.url}")

    def destroy_node(self) -> None:
        self.bridge.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_sweep live --ros-args -p port:=8765``: spin until Ctrl-C."""
    return run_node(LiveNode, args, "live")
