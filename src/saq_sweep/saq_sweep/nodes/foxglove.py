"""Live view: the running graph on a Foxglove WebSocket server (``foxglove-sdk``).

Plain Python (no rclpy): :class:`LiveBridge` owns a Foxglove server bound to
127.0.0.1 by default and one JSON channel per view; ``saq_sweep.nodes.live.LiveNode``
(the ROS side) subscribes to the graph's topics and hands each sample to the bridge's
``on_*`` methods, which turn them into JSON messages (the ``*_message`` functions).

Channels (JSON encoding, a JSON schema each, :data:`CHANNELS`; the log time of every
message is its sample's **sim time**, ``t_s`` the same in seconds):

==============================  ==========================  ===============================================
channel                         from                        fields
==============================  ==========================  ===============================================
``/saq/live/states``            ``/saq/joint_states``       x1_m, x2_m, x3_m (x3: the excitation), x1dot_m_s,
                                                            x2dot_m_s, x3dot_m_s, susp_m = x1 - x2,
                                                            tire_m = x2 - x3, damper_force_N, friction1_N,
                                                            friction2_N
``/saq/live/acceleration``      ``/saq/imu``                x1ddot_m_s2 (the accelerometer)
``/saq/live/damper_cmd``        ``/saq/damper_cmd``         mode, mode_name, coefficient_Ns_m, force_N,
                                                            switch_after_s, next_mode, next_value
``/saq/live/excitation``        ``/saq/excitation``         omega_rad_s, frequency_hz, amplitude_m,
                                                            segment_index, phase_rad
``/saq/live/period_peaks``      ``/saq/period_peaks``       segment_index, window_index, acc_max_m_s2,
                                                            z_max_m, tire_max_m, switches, steps,
                                                            failsafe_steps, omega_rad_s, amplitude_m, and the
                                                            window's T_acc, T_susp, T_tire = peak / (A omega)
``/saq/live/segment``           ``/saq/segment``            the segment marker's JSON (event, index,
                                                            omega_rad_s, status, ...)
==============================  ==========================  ===============================================

The per-period channels (states, acceleration, damper command) are forwarded at most
``max_rate_hz`` times a second of wall time each (default 200; 0 = every message):
the graph runs ~10x faster than real time, and the command comes every control period.
The window channels (excitation, peaks, segment) are never thinned.  Nothing is sent on a
channel no client subscribed to.  :func:`foxglove_layout` is the layout shipped as
``config/foxglove/saq_layout.json``.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from saq_plant.shared.protocol import DamperMode, decode_damper_cmd

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "CHANNELS", "LiveBridge", "check_host", "states_message", "acceleration_message",
           "damper_cmd_message", "excitation_message", "period_peaks_message", "segment_message",
           "foxglove_layout", "layout_json"]

#: Loopback only unless the user asks otherwise (the project's network rule).
DEFAULT_HOST = "127.0.0.1"
#: Foxglove's usual WebSocket port.
DEFAULT_PORT = 8765
_NS = 1_000_000_000


def _schema(title: str, fields: Mapping[str, str], description: str) -> dict[str, Any]:
    return {"title": title, "description": description, "type": "object",
            "properties": {"t_s": {"type": "number", "description": "sim time (s)"},
                           **{name: {"type": "number" if kind == "n" else "integer" if kind == "i" else "string"}
                              for name, kind in fields.items()}}}


#: Foxglove channel -> JSON schema ("n" number, "i" integer, "s" string).
CHANNELS: Mapping[str, dict[str, Any]] = {
    "/saq/live/states": _schema("saq.QuarterCarState", {
        "x1_m": "n", "x2_m": "n", "x3_m": "n", "x1dot_m_s": "n", "x2dot_m_s": "n", "x3dot_m_s": "n",
        "susp_m": "n", "tire_m": "n", "damper_force_N": "n", "friction1_N": "n", "friction2_N": "n"},
        "sprung (x1), unsprung (x2) and base (x3, the excitation) positions and rates, deflections, forces"),
    "/saq/live/acceleration": _schema("saq.SprungAcceleration", {"x1ddot_m_s2": "n"},
                                      "the sprung-mass accelerometer"),
    "/saq/live/damper_cmd": _schema("saq.DamperCommand", {
        "mode": "i", "mode_name": "s", "coefficient_Ns_m": "n", "force_N": "n", "switch_after_s": "n",
        "next_mode": "i", "next_value": "n"}, "the controller's damper command (saq_plant.shared.protocol)"),
    "/saq/live/excitation": _schema("saq.Excitation", {
        "omega_rad_s": "n", "frequency_hz": "n", "amplitude_m": "n", "segment_index": "i", "phase_rad": "n"},
        "the shaker's schedule: x3 = A sin(omega t + phase)"),
    "/saq/live/period_peaks": _schema("saq.WindowPeaks", {
        "segment_index": "i", "window_index": "i", "acc_max_m_s2": "n", "z_max_m": "n", "tire_max_m": "n",
        "switches": "i", "steps": "i", "failsafe_steps": "i", "omega_rad_s": "n", "amplitude_m": "n",
        "T_acc": "n", "T_susp": "n", "T_tire": "n"}, "continuous maxima over one window of the plant"),
    "/saq/live/segment": {"title": "saq.SegmentMarker", "type": "object", "additionalProperties": True,
                          "description": "a sweep segment's start or end marker (saq_sweep.io.encoding)",
                          "properties": {"event": {"type": "string"}, "index": {"type": "integer"},
                                         "omega_rad_s": {"type": "number"}, "status": {"type": "string"}}},
}
#: Channels thinned to ``max_rate_hz`` (one message per control period or per ``publish_every``).
_THINNED = frozenset({"/saq/live/states", "/saq/live/acceleration", "/saq/live/damper_cmd"})


def _t(stamp_ns: int) -> float:
    return stamp_ns * 1e-9


def _finite(v: float) -> float | None:
    """JSON has no NaN: a non-finite number is null."""
    return float(v) if math.isfinite(v) else None


def states_message(stamp_ns: int, position: Sequence[float], velocity: Sequence[float],
                   effort: Sequence[float]) -> dict[str, Any]:
    """``/saq/live/states`` from ``/saq/joint_states`` (x1, x2, x3; rates; F_d, F_f1, F_f2)."""
    x1, x2, x3 = (float(v) for v in position[:3])
    v = [float(x) for x in velocity[:3]]
    f = [float(x) for x in effort[:3]] + [0.0] * (3 - len(effort[:3]))
    return {"t_s": _t(stamp_ns), "x1_m": x1, "x2_m": x2, "x3_m": x3, "x1dot_m_s": v[0], "x2dot_m_s": v[1],
            "x3dot_m_s": v[2], "susp_m": x1 - x2, "tire_m": x2 - x3, "damper_force_N": f[0], "friction1_N": f[1],
            "friction2_N": f[2]}


def acceleration_message(stamp_ns: int, x1ddot: float) -> dict[str, Any]:
    return {"t_s": _t(stamp_ns), "x1ddot_m_s2": float(x1ddot)}


def _mode_name(mode: int) -> str:
    try:
        return DamperMode(mode).name
    except ValueError:
        return f"unknown({mode})"


def damper_cmd_message(data: Sequence[float]) -> dict[str, Any]:
    """``/saq/live/damper_cmd`` from ``/saq/damper_cmd`` data (its ``seq`` is the sim time)."""
    cmd = decode_damper_cmd(data)
    return {"t_s": cmd.seq * 1e-9, "mode": cmd.mode, "mode_name": _mode_name(cmd.mode),
            "coefficient_Ns_m": cmd.coefficient_Ns_m, "force_N": cmd.force_N, "switch_after_s": cmd.switch_after_s,
            "next_mode": cmd.next_mode, "next_value": cmd.next_value}


def excitation_message(stamp_ns: int, data: Sequence[float]) -> dict[str, Any]:
    """``/saq/live/excitation`` from ``/saq/excitation`` data [omega, A, segment, phase]."""
    w, a, seg, phase = (float(v) for v in data[:4])
    return {"t_s": _t(stamp_ns), "omega_rad_s": w, "frequency_hz": w / (2 * math.pi), "amplitude_m": a,
            "segment_index": int(seg), "phase_rad": phase}


def period_peaks_message(data: Sequence[float]) -> dict[str, Any]:
    """``/saq/live/period_peaks`` from one window report (``PERIOD_PEAKS_FIELDS``), with the
    window's transmissibilities T = peak / (A omega) (``saq_plant.model.steady``)."""
    seg, win, acc, z, tire, sw, steps, fs, end_ns, w, a = (float(v) for v in data[:11])
    scale = a * w
    return {"t_s": end_ns * 1e-9, "segment_index": int(seg), "window_index": int(win), "acc_max_m_s2": acc,
            "z_max_m": z, "tire_max_m": tire, "switches": int(sw), "steps": int(steps), "failsafe_steps": int(fs),
            "omega_rad_s": w, "amplitude_m": a, "T_acc": _finite(acc / scale) if scale > 0 else None,
            "T_susp": _finite(z / scale) if scale > 0 else None, "T_tire": _finite(tire / scale) if scale > 0 else None}


def segment_message(stamp_ns: int, text: str) -> dict[str, Any]:
    """``/saq/live/segment``: the marker's JSON (``{"raw": text}`` where it is not JSON)."""
    try:
        obj = json.loads(text)
    except ValueError:
        obj = None
    return {"t_s": _t(stamp_ns), **(obj if isinstance(obj, dict) else {"raw": text})}


class _Subscriptions:
    """The foxglove ``ServerListener``: which channels a client subscribed to."""

    def __init__(self) -> None:
        self.lock = threading.Condition()
        self.count: dict[str, int] = {}

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.count[channel.topic] = self.count.get(channel.topic, 0) + 1
            self.lock.notify_all()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.count[channel.topic] = max(0, self.count.get(channel.topic, 0) - 1)
            self.lock.notify_all()


def check_host(host: str) -> str:
    """``host`` if it is an IP address literal (or ``localhost``): a name would be looked
    up in DNS, i.e. traffic leaves the machine before anything is served."""
    import ipaddress

    if host == "localhost":
        return host
    try:
        ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(f"host: must be an IP address such as 127.0.0.1 (got {host!r}; names are not resolved)"
                         ) from None
    return host


class LiveBridge:
    """A Foxglove WebSocket server with the SAQ live channels (its own foxglove Context).

    ``port=0`` picks a free port (:attr:`port` tells which).  ``max_rate_hz``: the most
    messages a second (wall time) forwarded on each per-period channel; 0: all.
    ``clock``: wall time in s (tests).  :meth:`close` stops the server."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *, max_rate_hz: float = 200.0,
                 name: str = "saq live", clock: Callable[[], float] = time.monotonic) -> None:
        import foxglove

        if max_rate_hz < 0 or not math.isfinite(max_rate_hz):
            raise ValueError(f"max_rate_hz: must be a finite number >= 0 (got {max_rate_hz})")
        check_host(host)
        self._interval = 1.0 / max_rate_hz if max_rate_hz > 0 else 0.0
        self._clock = clock
        self._subs = _Subscriptions()
        self._context = foxglove.Context()
        self._channels = {topic: foxglove.Channel(topic, schema=schema, context=self._context)
                          for topic, schema in CHANNELS.items()}
        self._last: dict[str, float] = {}
        self.sent: dict[str, int] = {topic: 0 for topic in CHANNELS}
        self._stamp_ns = 0
        self._server = foxglove.start_server(name=name, host=host, port=port, context=self._context,
                                             server_listener=self._subs)
        self.host = host
        self.port: int = self._server.port

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def wait_for_subscribers(self, topics: Sequence[str], timeout_s: float) -> bool:
        """True once every topic of ``topics`` has a subscribed client (False on timeout)."""
        deadline = time.monotonic() + timeout_s
        with self._subs.lock:
            while not all(self._subs.count.get(t, 0) > 0 for t in topics):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._subs.lock.wait(left)
        return True

    def _log(self, topic: str, build: Callable[[], dict[str, Any]], stamp_ns: int) -> None:
        if not self._subs.count.get(topic):
            return  # nobody watches: build nothing
        if self._interval and topic in _THINNED:
            now = self._clock()
            if now - self._last.get(topic, -math.inf) < self._interval:
                return
            self._last[topic] = now
        msg = build()
        self._channels[topic].log(json.dumps(msg, allow_nan=False).encode(), log_time=max(0, int(stamp_ns)))
        self.sent[topic] += 1

    # -- one method per ROS topic -------------------------------------------------------
    def on_joint_states(self, stamp_ns: int, position: Sequence[float], velocity: Sequence[float],
                        effort: Sequence[float]) -> None:
        self._stamp_ns = max(self._stamp_ns, stamp_ns)
        self._log("/saq/live/states", lambda: states_message(stamp_ns, position, velocity, effort), stamp_ns)

    def on_imu(self, stamp_ns: int, x1ddot: float) -> None:
        self._stamp_ns = max(self._stamp_ns, stamp_ns)
        self._log("/saq/live/acceleration", lambda: acceleration_message(stamp_ns, x1ddot), stamp_ns)

    def on_damper_cmd(self, data: Sequence[float]) -> None:
        if len(data) >= 4:
            self._log("/saq/live/damper_cmd", lambda: damper_cmd_message(data), int(data[3]))

    def on_excitation(self, data: Sequence[float]) -> None:
        """Stamped with the newest sim time seen (the message has no stamp of its own)."""
        if len(data) >= 4:
            self._log("/saq/live/excitation", lambda: excitation_message(self._stamp_ns, data), self._stamp_ns)

    def on_period_peaks(self, data: Sequence[float]) -> None:
        if len(data) >= 11:
            self._stamp_ns = max(self._stamp_ns, int(data[8]))
            self._log("/saq/live/period_peaks", lambda: period_peaks_message(data), int(data[8]))

    def on_segment(self, text: str) -> None:
        self._log("/saq/live/segment", lambda: segment_message(self._stamp_ns, text), self._stamp_ns)

    def close(self) -> None:
        self._server.stop()


# ----------------------------------------------------------------------------- layout


def _plot(title: str, series: Sequence[tuple[str, str]], *, x_path: str | None = None) -> dict[str, Any]:
    """A Plot panel's config: ``series`` = (channel.field, legend label); ``x_path``: an XY
    plot against that field instead of time."""
    cfg: dict[str, Any] = {
        "foxglovePanelTitle": title,
        "paths": [{"value": path, "enabled": True, "timestampMethod": "receiveTime", "label": label}
                  for path, label in series],
        "showLegend": True, "legendDisplay": "floating", "showXAxisLabels": True, "showYAxisLabels": True,
        "isSynced": x_path is None, "xAxisVal": "timestamp" if x_path is None else "custom",
    }
    if x_path is not None:
        cfg["xAxisPath"] = {"value": x_path, "enabled": True}
        for p in cfg["paths"]:
            p["showLine"] = False
    else:
        cfg["followingViewWidth"] = 5  # s of (sim) time in view
    return cfg


def foxglove_layout() -> dict[str, Any]:
    """The Foxglove layout of the live view (``config/foxglove/saq_layout.json``; in the
    app: Layouts -> Import from file): plots of the states, deflections, acceleration,
    damper force and command, the excitation, the window peaks against time and the
    windows' T_acc against omega, and the segment markers."""
    s, c, e, p = "/saq/live/states", "/saq/live/damper_cmd", "/saq/live/excitation", "/saq/live/period_peaks"
    panels = {
        "Plot!saq_positions": _plot("positions x1, x2, x3 (excitation) [m]",
                                    [(f"{s}.x1_m", "x1 sprung"), (f"{s}.x2_m", "x2 unsprung"),
                                     (f"{s}.x3_m", "x3 base")]),
        "Plot!saq_deflections": _plot("suspension and tire deflection [m]",
                                      [(f"{s}.susp_m", "x1 - x2"), (f"{s}.tire_m", "x2 - x3")]),
        "Plot!saq_acceleration": _plot("sprung acceleration x1'' [m/s^2]",
                                       [("/saq/live/acceleration.x1ddot_m_s2", "x1''")]),
        "Plot!saq_damper": _plot("damper force (plant) and commanded force [N]",
                                 [(f"{s}.damper_force_N", "F_d"), (f"{c}.force_N", "command force")]),
        "Plot!saq_command": _plot("damper command: mode and coefficient [N s/m]",
                                  [(f"{c}.mode", "mode"), (f"{c}.coefficient_Ns_m", "coefficient")]),
        "Plot!saq_excitation": _plot("excitation omega [rad/s] and A [m]",
                                     [(f"{e}.omega_rad_s", "omega"), (f"{e}.amplitude_m", "A")]),
        "Plot!saq_peaks": _plot("window peaks: T = peak / (A omega)",
                                [(f"{p}.T_acc", "T_acc"), (f"{p}.T_susp", "T_susp"), (f"{p}.T_tire", "T_tire")]),
        "Plot!saq_transmissibility": _plot("T_acc per window vs omega [rad/s]", [(f"{p}.T_acc", "T_acc")],
                                           x_path=f"{p}.omega_rad_s"),
        "RawMessages!saq_segment": {"topicPath": "/saq/live/segment", "diffEnabled": False, "expansion": "all"},
    }

    def split(direction: str, first: Any, second: Any, pct: float = 50) -> dict[str, Any]:
        return {"direction": direction, "first": first, "second": second, "splitPercentage": pct}

    left = split("column", split("column", "Plot!saq_positions", "Plot!saq_deflections"),
                 split("column", "Plot!saq_acceleration", "Plot!saq_damper"))
    right = split("column", split("column", "Plot!saq_command", "Plot!saq_excitation"),
                  split("column", split("column", "Plot!saq_peaks", "Plot!saq_transmissibility"),
                        "RawMessages!saq_segment", 70))
    return {"configById": panels, "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
            "layout": split("row", left, right)}


def layout_json() -> str:
    """:func:`foxglove_layout` as the shipped file's text."""
    return json.dumps(foxglove_layout(), indent=2, sort_keys=True) + "\n"
