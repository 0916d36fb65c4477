"""A road ride of the node graph read back from its bag (``saq road --engine graph``).

The road node (``saq_sweep.nodes.road``) records every topic; this module turns the bag
into the ``saq_plant.model.road.RideHistory`` that the ideal engine's ride gives, so
that the same ISO 2631-1 / road-holding metrics (``saq_sweep.analysis.ride``) apply:

* the road's start and end markers on ``/saq/segment`` (``"road"``, ``"road_run"``):
  the stamp of the first profile sample, the samples and their spacing in control
  periods;
* the profile itself, from the road-form ``/saq/excitation`` windows
  (``saq_plant.shared.protocol``);
* at every profile sample j (stamp = start + j m dt): x1, x2, x3, x1', x2' and the
  damper force F_d from ``/saq/joint_states`` (published at every sample: the plant's
  ``publish_every`` = m) and x1'' from the accelerometer channel of
  ``/saq/measurements``.  The plant re-sends its t = 0 messages until the controller
  answers; the last one recorded at a stamp is the state there (the road's start
  translates the car, ``saq_plant.core.PlantCore.start_road``).

The recorded x3 must be the profile at every sample (within round-off): the check that
the plant rode the road it was sent.  Time is t_j = j dx / V, as in the ideal ride.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from saq_plant.shared.cdr import read_float64_array, read_joint_state
from saq_plant.model.road import RideHistory
from saq_plant.shared.protocol import (MEASUREMENT_CHANNELS, TOPIC_EXCITATION, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS,
                                TOPIC_SEGMENT, decode_road_excitation)

from saq_sweep.io.bags import BagReader, deserialize_cdr
from saq_plant.shared.errors import SaqError

__all__ = ["RoadBagError", "RoadBag", "read_road_bag"]

_ACC = MEASUREMENT_CHANNELS.index("sprung_acceleration")


class RoadBagError(SaqError):
    """The bag holds no complete road ride (or one inconsistent with its profile)."""


@dataclass(frozen=True)
class RoadBag:
    """The ride (``history``), the profile samples sent, and the two markers' records."""

    history: RideHistory
    profile_m: np.ndarray
    road: dict[str, Any]
    run: dict[str, Any]


def read_road_bag(path: Path | str) -> RoadBag:
    """The road ride recorded in the bag at ``path`` (module docstring)."""
    road: dict[str, Any] | None = None
    run: dict[str, Any] | None = None
    windows: dict[int, tuple[float, ...]] = {}
    states: dict[int, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {}
    acc: dict[int, float] = {}
    with BagReader(path) as reader:
        store = reader.typestore
        for topic, _t, raw, msgtype in reader.raw_messages([TOPIC_SEGMENT, TOPIC_EXCITATION, TOPIC_JOINT_STATES,
                                                            TOPIC_MEASUREMENTS]):
            if topic == TOPIC_JOINT_STATES:
                stamp, pos, vel, eff = read_joint_state(raw)
                states[stamp] = (pos, vel, eff)
            elif topic == TOPIC_MEASUREMENTS:
                stamp, pos, _, _ = read_joint_state(raw, arrays=1)
                acc[stamp] = pos[_ACC]
            elif topic == TOPIC_EXCITATION:
                win = decode_road_excitation(read_float64_array(raw))
                if win is not None:
                    windows[win.first_sample] = win.samples_m
            else:
                marker = json.loads(deserialize_cdr(store, raw, msgtype).data)
                if marker.get("event") == "start" and "road" in marker:
                    road = marker["road"]
                elif marker.get("event") == "end" and "road_run" in marker:
                    run = marker["road_run"]
    if road is None or run is None:
        raise RoadBagError(f"bag: {path} holds no complete road ride (no road start and end markers)")
    n = int(run["samples"])
    profile = np.empty(n)
    j = 0
    while j < n - 1:
        win = windows.get(j)
        if win is None:
            raise RoadBagError(f"bag: {path}: the road window starting at sample {j} is missing")
        profile[j:j + len(win)] = win
        j += len(win) - 1
    step = int(run["period_ns"]) * int(run["periods_per_sample"])
    stamps = int(run["start_stamp_ns"]) + step * np.arange(n)
    try:
        rows = [states[int(s)] for s in stamps]
        x1ddot = np.array([acc[int(s)] for s in stamps])
    except KeyError as exc:
        raise RoadBagError(f"bag: {path}: no recorded state at stamp {exc.args[0]} ns (a road sample)") from None
    pos = np.array([r[0][:3] for r in rows])
    vel = np.array([r[1][:3] for r in rows])
    fd = np.array([r[2][0] for r in rows])
    scale = max(float(np.max(np.abs(profile))), 1e-12)
    worst = float(np.max(np.abs(pos[:, 2] - profile)))
    if worst > 1e-9 * scale:
        raise RoadBagError(f"bag: {path}: the recorded base x3 departs from the road profile by {worst:.3g} m")
    dt = float(road["dx_m"]) / float(road["speed_m_s"])
    history = RideHistory(float(road["speed_m_s"]), dt * np.arange(n), pos[:, 0].copy(), pos[:, 1].copy(),
                          pos[:, 2].copy(), vel[:, 0].copy(), vel[:, 1].copy(), x1ddot, fd, int(run["switches"]))
    return RoadBag(history, profile, road, run)
