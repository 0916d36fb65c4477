"""Road node: drives a road profile as the plant's base excitation and records the bag.

The node beside the plant and the controller that ``saq road --engine graph`` runs in
place of the sweep node.  Its configuration and schedule are plain Python
(``saq_sweep.nodes.road_drive``): the road (ISO 8608 random profile or an event, from
``saq_plant.model.road``), the speed, the plant's control period.  Once it sees the
plant matched (as the sweep node does) it

1. publishes a ``/saq/segment`` start marker (index 0, ``"road"``: the road's record);
2. sends the profile window by window in the road form of ``/saq/excitation``
   (``saq_plant.shared.protocol``: samples m control periods apart, the base linear between
   them) -- one window, then the plant's window report on ``/saq/period_peaks``, then
   the next window: the lockstep of the shaker sweep, so the ride does not depend on DDS
   timing;
3. after the last window's report, publishes the end marker (``"road_run"``: the
   stamp of the road's first sample, the sample count and spacing in control periods,
   the switches and fail-safe steps) and stops the base (``/saq/excitation`` index -1).

Every topic of ``saq_plant.shared.protocol.GRAPH_TOPICS`` is recorded into the MCAP bag
(``bag_path``) exactly as the sweep node records it (``saq_sweep.nodes.sweep.RecordingNode``);
``saq_sweep.io.road_bag`` reads the ride back from it.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from typing import Any

from std_msgs.msg import Float64MultiArray

from saq_plant.model.road import RoadError
from saq_plant.shared.protocol import ROAD_EXCITATION_LABEL, encode_road_excitation
from saq_plant.shared.ros_support import declare_and_read, warn_undeclared_overrides, run_node, spin_events

from saq_sweep.io.encoding import encode_segment
from saq_sweep.nodes.sweep import RecordingNode
from saq_sweep.nodes.road_drive import ROAD_PARAMETERS, RoadDriveConfig

__all__ = ["RoadNode", "main"]


class RoadNode(RecordingNode):
    """Road schedule + recorder; ``done`` completes with the end marker's record."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_road", in_process_topics: frozenset[str] = frozenset()) -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides)
        self.config = RoadDriveConfig.from_values(declare_and_read(self, ROAD_PARAMETERS))
        self.undeclared_overrides = warn_undeclared_overrides(self)
        try:
            self.profile = self.config.profile()
        except RoadError as exc:
            raise ValueError(str(exc)) from None
        self._windows = self.config.windows(self.profile)
        self._period_ns = int(round(self.config.plant_period_s * 1e9))  # the plant's stamp step
        self.results: list[dict[str, Any]] = []
        self._next = 0
        self._start_stamp_ns: int | None = None
        self._switches = 0
        self._failsafe_steps = 0
        self.open_graph_io(self.config.bag_path, in_process_topics)
        self.get_logger().info(
            f"road: {self.config.spec.label} at {self.config.speed_m_s:g} m/s, {self.profile.length_m:g} m, "
            f"{len(self.profile.z_m)} samples {self.config.periods_per_sample} control period(s) apart, "
            f"{len(self._windows)} windows, bag {self.config.bag_path or '(none)'}")

    def begin(self) -> None:
        self.publish_segment(encode_segment("start", 0, 0.0, 0.0, "running",
                                            extra={"road": self.config.record(self.profile)}).data)
        self._send_window()

    def _send_window(self) -> None:
        first, samples = self._windows[self._next]
        self.publish_excitation(encode_road_excitation(0, self.config.periods_per_sample, first, samples),
                                ROAD_EXCITATION_LABEL)

    def on_report(self, msg: Float64MultiArray) -> None:
        d = msg.data  # saq_plant.shared.protocol.PERIOD_PEAKS_FIELDS
        if self.done.done() or int(d[0]) != 0 or int(d[1]) != self._next:
            return  # another segment's, or a window already answered
        if self._start_stamp_ns is None:
            self._start_stamp_ns = int(d[8]) - int(d[6]) * self._period_ns
        self._switches += int(d[5])
        self._failsafe_steps += int(d[7])
        self._next += 1
        if self._next < len(self._windows):
            self._send_window()
            return
        run = {"start_stamp_ns": int(self._start_stamp_ns), "period_ns": self._period_ns,
               "periods_per_sample": int(self.config.periods_per_sample), "samples": int(len(self.profile.z_m)),
               "windows": len(self._windows), "switches": self._switches, "failsafe_steps": self._failsafe_steps}
        self.results.append(run)
        self.publish_segment(encode_segment("end", 0, 0.0, 0.0, "ok", extra={"road_run": run}).data)
        self.flush_bag()
        self.publish_excitation(list(STOP_EXCITATION))
        self.get_logger().info("road: ride complete")
        self.done.set_result(self.results)

    def stop_ride(self, timeout_s: float = 2.0) -> None:
        """Stop before the ride is over: the base stops, the plant is released, the
        message delivered (acknowledged, up to ``timeout_s``) before the node goes."""
        self.publish_excitation(list(STOP_EXCITATION))
        self.wait_excitation_acked(timeout_s)


#: The stop of the base (segment -1): the plant is released and holds.
STOP_EXCITATION = (1.0, 0.0, -1.0, 0.0)


def _run_road(node: RoadNode, stops: Sequence[int] = ()) -> int:
    spin_events(node, until=node.done, stops=stops)
    if "plant" in node.lost:
        print("road: error: lost the plant before the ride was over", file=sys.stderr)
        return 1  # the bag is finalized on destroy
    if not node.done.done():
        if node.context.ok():  # stopped (SIGINT/SIGTERM): the base stops, the plant holds
            node.stop_ride()
        return 1  # the bag is finalized on destroy
    node.close_bag()
    print(f"# road ride complete: {node.results[-1]}")
    return 0


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_sweep road --ros-args -p road:=iso8608:C -p speed_m_s:=20 -p bag_path:=out/bag``."""
    return run_node(RoadNode, args, "road", work=_run_road)
