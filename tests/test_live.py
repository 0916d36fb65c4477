"""The Foxglove live view (``saq_sweep.nodes.foxglove``, ``saq_sweep.nodes.live``, ``saq live``).

A WebSocket client (tornado's, which the environment already has through Dask) connects
to the server on 127.0.0.1 with the Foxglove subprotocol, checks the advertised channels
and their schemas, subscribes, and decodes the binary message frames (opcode 1,
subscription id u32, log time u64, JSON payload).  Every wait is on a condition with a
deadline.
"""

from __future__ import annotations

import asyncio
import json
import math
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from saq_sweep.nodes.foxglove import (
    CHANNELS, LiveBridge, damper_cmd_message, foxglove_layout, layout_json, period_peaks_message, states_message)

REPO = Path(__file__).resolve().parents[1]
SUBPROTOCOL = "foxglove.sdk.v1"


class Client:
    """A minimal Foxglove WebSocket client (test side)."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.conn: Any = None
        self.channels: dict[str, dict[str, Any]] = {}
        self.server_info: dict[str, Any] = {}
        self._sub_topic: dict[int, str] = {}

    async def connect(self, timeout_s: float = 10.0) -> None:
        from tornado.websocket import websocket_connect

        self.conn = await asyncio.wait_for(websocket_connect(self.url, subprotocols=[SUBPROTOCOL]), timeout_s)
        assert self.conn.selected_subprotocol == SUBPROTOCOL
        deadline = time.monotonic() + timeout_s
        while not self.server_info or set(self.channels) != set(CHANNELS):
            msg = await asyncio.wait_for(self.conn.read_message(), max(0.01, deadline - time.monotonic()))
            assert isinstance(msg, str), "a binary frame before the advertisements"
            obj = json.loads(msg)
            if obj["op"] == "serverInfo":
                self.server_info = obj
            elif obj["op"] == "advertise":
                self.channels.update({c["topic"]: c for c in obj["channels"]})

    async def subscribe(self, topics: list[str]) -> None:
        subs = []
        for k, topic in enumerate(topics, start=1):
            self._sub_topic[k] = topic
            subs.append({"id": k, "channelId": self.channels[topic]["id"]})
        await self.conn.write_message(json.dumps({"op": "subscribe", "subscriptions": subs}))

    async def messages(self, want: dict[str, int], timeout_s: float) -> dict[str, list[tuple[int, dict]]]:
        """Read frames until ``want[topic]`` messages arrived on each topic."""
        got: dict[str, list[tuple[int, dict]]] = {t: [] for t in want}
        deadline = time.monotonic() + timeout_s
        while any(len(got[t]) < n for t, n in want.items()):
            left = deadline - time.monotonic()
            assert left > 0, f"timed out; got {({t: len(v) for t, v in got.items()})}"
            msg = await asyncio.wait_for(self.conn.read_message(), left)
            if isinstance(msg, bytes) and msg[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", msg, 1)
                topic = self._sub_topic[sub]
                if topic in got:
                    got[topic].append((log_time, json.loads(msg[13:])))
        return got


def _listening_addresses(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port`` (/proc/net/tcp{,6})."""
    out = []
    for name in ("tcp", "tcp6"):
        path = Path("/proc/net") / name
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.rsplit(":", 1)
            if int(p, 16) == port and state == "0A":  # LISTEN
                out.append(addr)
    return out


# ----------------------------------------------------------------------------- layout


def test_the_shipped_layout_is_the_generated_one_and_plots_advertised_fields() -> None:
    shipped = (REPO / "config" / "foxglove" / "saq_layout.json").read_text()
    assert shipped == layout_json(), "regenerate config/foxglove/saq_layout.json from saq_sweep.nodes.foxglove.layout_json()"
    layout = foxglove_layout()

    def leaves(node: Any) -> list[str]:
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])
    paths = [p["value"] for cfg in layout["configById"].values() for p in cfg.get("paths", [])]
    paths += [cfg["xAxisPath"]["value"] for cfg in layout["configById"].values() if "xAxisPath" in cfg]
    assert len(paths) >= 15
    for path in paths:
        topic, field = path.rsplit(".", 1)
        assert field in CHANNELS[topic]["properties"], path
    plotted = {p.rsplit(".", 1)[0] for p in paths}
    assert plotted == set(CHANNELS) - {"/saq/live/segment"}  # the markers: a raw-messages panel
    assert layout["configById"]["RawMessages!saq_segment"]["topicPath"] == "/saq/live/segment"


# ----------------------------------------------------------------------------- messages


def test_messages_from_the_graph_topics() -> None:
    m = states_message(1_500_000_000, [0.01, 0.004, 0.002], [0.1, 0.2, 0.3], [12.0, 0.0, 0.0])
    assert m["t_s"] == 1.5 and m["susp_m"] == pytest.approx(0.006) and m["tire_m"] == pytest.approx(0.002)
    assert m["damper_force_N"] == 12.0 and m["x3dot_m_s"] == 0.3
    c = damper_cmd_message([1.0, 800.0, 0.0, 2e9, 3e-4, 0.0, 50.0])
    assert (c["mode"], c["mode_name"], c["t_s"], c["switch_after_s"], c["next_mode"], c["next_value"]) == \
        (1, "ON", 2.0, 3e-4, 0, 50.0)
    p = period_peaks_message([2, 7, 9.0, 0.03, 0.001, 2, 500, 0, 4e9, 30.0, 0.01])
    assert p["T_acc"] == pytest.approx(9.0 / 0.3) and p["T_tire"] == pytest.approx(0.001 / 0.3)
    assert (p["segment_index"], p["window_index"], p["t_s"]) == (2, 7, 4.0)
    assert period_peaks_message([0, 0, 1, 1, 1, 0, 1, 0, 0, 1.0, 0.0])["T_acc"] is None  # A = 0: no T


# ----------------------------------------------------------------------------- server


def test_server_advertises_the_channels_and_sends_decodable_messages() -> None:
    bridge = LiveBridge(port=0, max_rate_hz=0)
    try:
        assert bridge.host == "127.0.0.1" and bridge.port > 0
        assert _listening_addresses(bridge.port) == ["0100007F"]  # 127.0.0.1 only

        async def scenario() -> dict[str, list[tuple[int, dict]]]:
            client = Client(bridge.url)
            await client.connect()
            for topic, ch in client.channels.items():
                assert ch["encoding"] == "json" and ch["schemaEncoding"] == "jsonschema"
                assert json.loads(ch["schema"]) == CHANNELS[topic]
                assert ch["schemaName"] == CHANNELS[topic]["title"]
            await client.subscribe(list(CHANNELS))
            ok = await asyncio.get_running_loop().run_in_executor(
                None, bridge.wait_for_subscribers, list(CHANNELS), 10.0)
            assert ok
            bridge.on_joint_states(2_000_000, [0.01, 0.005, 0.002], [0.1, 0.05, 0.02], [40.0, 0.0, 0.0])
            bridge.on_imu(2_000_000, -3.5)
            bridge.on_damper_cmd([3.0, 0.0, 42.0, 2_000_000.0])
            bridge.on_excitation([30.0, 0.01, 1.0, 0.0])
            bridge.on_period_peaks([1, 4, 9.0, 0.03, 0.001, 0, 210, 0, 2.1e8, 30.0, 0.01])
            bridge.on_segment('{"amplitude_m":0.01,"event":"start","index":1,"omega_rad_s":30.0,"status":"running"}')
            got = await client.messages({t: 1 for t in CHANNELS}, timeout_s=10.0)
            client.conn.close()
            return got

        got = asyncio.run(scenario())
    finally:
        bridge.close()
    (t, s), = got["/saq/live/states"]
    assert t == 2_000_000 and s["x1_m"] == 0.01 and s["susp_m"] == pytest.approx(0.005) and s["damper_force_N"] == 40.0
    assert got["/saq/live/acceleration"][0][1]["x1ddot_m_s2"] == -3.5
    assert got["/saq/live/damper_cmd"][0][1]["mode_name"] == "FORCE" and got["/saq/live/damper_cmd"][0][1]["force_N"] == 42.0
    t, e = got["/saq/live/excitation"][0]
    assert t == 2_000_000 and e["omega_rad_s"] == 30.0 and e["frequency_hz"] == pytest.approx(30 / (2 * math.pi))
    t, p = got["/saq/live/period_peaks"][0]
    assert t == 210_000_000 and p["T_acc"] == pytest.approx(30.0) and p["window_index"] == 4
    assert got["/saq/live/segment"][0][1]["event"] == "start" and got["/saq/live/segment"][0][1]["index"] == 1
    assert bridge.sent == {t: 1 for t in CHANNELS}


def test_per_period_channels_are_thinned_to_max_rate() -> None:
    now = [0.0]
    bridge = LiveBridge(port=0, max_rate_hz=10.0, clock=lambda: now[0])
    try:
        async def scenario() -> None:
            client = Client(bridge.url)
            await client.connect()
            await client.subscribe(["/saq/live/acceleration", "/saq/live/period_peaks"])
            ok = await asyncio.get_running_loop().run_in_executor(
                None, bridge.wait_for_subscribers, ["/saq/live/acceleration", "/saq/live/period_peaks"], 10.0)
            assert ok
            for k in range(30):  # 30 samples over 0.29 s of wall time: 3 pass at 10 Hz
                now[0] = k * 0.01
                bridge.on_imu(k * 1_000_000, float(k))
                bridge.on_period_peaks([0, k, 1, 1, 1, 0, 1, 0, k * 1e6, 10.0, 0.01])
            got = await client.messages({"/saq/live/acceleration": 3, "/saq/live/period_peaks": 30}, 10.0)
            assert [m["x1ddot_m_s2"] for _, m in got["/saq/live/acceleration"]] == [0.0, 10.0, 20.0]
            client.conn.close()

        asyncio.run(scenario())
    finally:
        bridge.close()
    assert bridge.sent["/saq/live/acceleration"] == 3 and bridge.sent["/saq/live/period_peaks"] == 30
    assert bridge.sent["/saq/live/states"] == 0  # nobody subscribed: nothing built


# ----------------------------------------------------------------------------- the node


def test_live_node_forwards_the_graph_topics(ros_context: Any) -> None:
    """A stand-in for the graph publishes each SAQ topic (stock types, the plant's and
    the sweep's QoS) in a fresh Context; the LiveNode forwards them to the client."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float64MultiArray, String

    from saq_plant.shared import protocol as P
    from saq_plant.shared.ros_support import excitation_qos, lockstep_qos
    from saq_sweep.nodes.live import LiveNode

    live = LiveNode(context=ros_context, parameter_overrides=[Parameter("port", value=0),
                                                              Parameter("max_rate_hz", value=0.0)])
    graph = Node("fake_graph", context=ros_context)
    q = lockstep_qos()
    pubs = {
        "js": graph.create_publisher(JointState, P.TOPIC_JOINT_STATES, q),
        "imu": graph.create_publisher(Imu, P.TOPIC_IMU, q),
        "cmd": graph.create_publisher(Float64MultiArray, P.TOPIC_DAMPER_CMD, q),
        "exc": graph.create_publisher(Float64MultiArray, P.TOPIC_EXCITATION, excitation_qos()),
        "peaks": graph.create_publisher(Float64MultiArray, P.TOPIC_PERIOD_PEAKS, q),
        "seg": graph.create_publisher(String, P.TOPIC_SEGMENT, q),
    }
    k = [0]

    def publish() -> None:  # until the client has what it waits for (DDS discovery takes a moment)
        k[0] += 1
        stamp = k[0] * 10_000_000
        js = JointState(name=list(P.JOINT_NAMES), position=[0.01, 0.004, 0.001], velocity=[0.1, 0.0, 0.0],
                        effort=[25.0, 0.0, 0.0])
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pubs["js"].publish(js)
        imu = Imu()
        imu.header.stamp = js.header.stamp
        imu.linear_acceleration.z = 1.25
        pubs["imu"].publish(imu)
        pubs["cmd"].publish(Float64MultiArray(data=P.encode_damper_cmd(int(P.DamperMode.ON), 900.0, 0.0, stamp)))
        pubs["exc"].publish(Float64MultiArray(data=[20.0, 0.01, 0.0, 0.0]))
        pubs["peaks"].publish(Float64MultiArray(data=[0, k[0], 6.0, 0.02, 0.002, 2, 315, 0, stamp, 20.0, 0.01]))
        pubs["seg"].publish(String(data='{"event":"start","index":0,"omega_rad_s":20.0,"status":"running"}'))

    graph.create_timer(0.05, publish)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(live)
    ex.add_node(graph)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set() and ros_context.ok():
            ex.spin_once(timeout_sec=0.05)

    th = threading.Thread(target=spin, daemon=True)
    th.start()
    try:
        async def scenario() -> dict[str, list[tuple[int, dict]]]:
            client = Client(live.bridge.url)
            await client.connect()
            await client.subscribe(list(CHANNELS))
            got = await client.messages({t: 2 for t in CHANNELS}, timeout_s=30.0)
            client.conn.close()
            return got

        got = asyncio.run(scenario())
    finally:
        stop.set()
        th.join(timeout=5.0)
        ex.shutdown(timeout_sec=1.0)
        live.destroy_node()
        graph.destroy_node()
    log_time, s = got["/saq/live/states"][0]
    assert s["x1_m"] == 0.01 and s["tire_m"] == pytest.approx(0.003) and s["damper_force_N"] == 25.0
    assert log_time == round(s["t_s"] * 1e9) and log_time % 10_000_000 == 0
    assert got["/saq/live/acceleration"][0][1]["x1ddot_m_s2"] == 1.25
    cmd = got["/saq/live/damper_cmd"][0][1]
    assert (cmd["mode_name"], cmd["coefficient_Ns_m"]) == ("ON", 900.0)
    assert got["/saq/live/excitation"][0][1]["omega_rad_s"] == 20.0
    assert got["/saq/live/period_peaks"][0][1]["T_acc"] == pytest.approx(6.0 / 0.2)
    assert got["/saq/live/segment"][0][1]["omega_rad_s"] == 20.0


def test_saq_live_command_states_its_url_and_refuses_a_bad_port() -> None:
    proc = subprocess.run([sys.executable, "-m", "saq_sweep.cli", "live", "--port", "0", "--duration", "0.3"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "saq live: Foxglove WebSocket server on ws://127.0.0.1:" in proc.stdout
    assert "config/foxglove/saq_layout.json" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "saq_sweep.cli", "live", "--port", "70000"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.strip() == "saq live: error: --port: must be <= 65535 (got 70000)"


def test_a_host_name_is_refused_before_any_lookup() -> None:
    """A name would be resolved through DNS (traffic off the machine): only IP literals."""
    from saq_sweep.nodes.foxglove import LiveBridge, check_host

    assert check_host("127.0.0.1") == "127.0.0.1" and check_host("::1") == "::1"
    with pytest.raises(ValueError, match="^host: must be an IP address"):
        LiveBridge("nohost.invalid", 0)
    proc = subprocess.run([sys.executable, "-m", "saq_sweep.cli", "live", "--host", "nohost.invalid", "--port", "0"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.startswith("saq live: error: --host: must be an IP address")
    assert proc.stderr.count("\n") == 1
