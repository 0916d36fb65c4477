"""What the road node drives: a road profile cut into lockstep windows (no ROS).

The road node (``saq_sweep.nodes.road``) rides the car of the node graph over a road
profile of ``saq_plant.model.road`` -- an ISO 8608 random road (ISO 8608:2016,
G_d(n) = G_d(n0) (n / n0)^-2) or a bump / pothole / step -- at a constant speed V, as
the base excitation of the plant.  This module is its configuration and schedule in
plain Python:

* :class:`RoadDriveConfig`: the node's parameters (road spec, speed, length, seed,
  spacing, the plant's control period, window length, bag), validated with one clear
  message naming the parameter;
* the profile (``make_profile``, the same generator and seed as the ideal engine's
  ``saq road``) on the graph's grid (``graph_grid``: a sample interval dx / V is a
  whole number m of control periods, so the plant integrates exactly the piecewise
  linear base of the ideal engine);
* :meth:`RoadDriveConfig.windows`: the profile cut into windows of about ``window_s``,
  each sent as one road-form ``/saq/excitation`` message (``saq_plant.shared.protocol``); a
  window's first sample repeats the previous window's last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from saq_plant.model.road import RoadError, RoadProfile, RoadSpec, graph_grid, make_profile, parse_road
from saq_plant.shared.parameters import defaults, with_defaults
from saq_plant.shared.protocol import CONTROL_PERIOD_S

__all__ = ["ROAD_PARAMETERS", "RoadDriveConfig"]

#: The road node's ROS parameters (``saq_plant.shared.parameters``): declared from this
#: table, and ``RoadDriveConfig`` takes its defaults from it.
ROAD_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "road": (str, "iso8608:C", "iso8608:CLASS (A-H) | bump:H_M:L_M | pothole:D_M:L_M | step:H_M", None),
    "speed_m_s": (float, 20.0, "vehicle speed (m/s)", (1e-6, 1e4)),
    "length_m": (float, 100.0, "road length (m)", (1e-6, 1e7)),
    "seed": (int, 0, "random-phase seed of an ISO 8608 profile", (0, 2**31 - 1)),
    "dx_m": (float, 0.0, "profile spacing (m), a whole number of control periods at the speed; 0 = automatic "
             "(the largest such multiple not over 0.025 m, at least one)", (0.0, 100.0)),
    "control_period_s": (float, CONTROL_PERIOD_S, "the plant's control period (s): the same value as the plant's",
                         (1e-6, 1.0)),
    "window_s": (float, 1.0, "road time per lockstep window (s)", (1e-6, 1e4)),
    "bag_path": (str, "", "bag directory to write ('' = no bag)", None),
}
_DEFAULTS = defaults(ROAD_PARAMETERS)


@dataclass(frozen=True)
class RoadDriveConfig:
    """The road node's configuration (module docstring)."""

    spec: RoadSpec
    speed_m_s: float
    length_m: float
    seed: int = _DEFAULTS["seed"]
    dx_m: float = _DEFAULTS["dx_m"]
    periods_per_sample: int = 1
    control_period_s: float = _DEFAULTS["control_period_s"]
    window_s: float = _DEFAULTS["window_s"]
    bag_path: str = _DEFAULTS["bag_path"]

    @classmethod
    def from_values(cls, v: dict[str, Any]) -> "RoadDriveConfig":
        """From the ROS parameter values (a missing one takes its default from
        ``ROAD_PARAMETERS``); ValueError naming the parameter on bad input."""
        v = with_defaults(ROAD_PARAMETERS, v)
        try:
            spec = parse_road(str(v["road"]))
        except RoadError as exc:
            raise ValueError(str(exc)) from None
        speed = float(v["speed_m_s"])
        dt = float(v["control_period_s"])
        dx_in = float(v["dx_m"])
        try:
            dx, m = graph_grid(speed, dt, dx_in if dx_in > 0.0 else None)
        except RoadError as exc:
            raise ValueError(str(exc).replace("dx:", "dx_m:", 1).replace("speed:", "speed_m_s:", 1)) from None
        window_s = float(v["window_s"])
        if not (math.isfinite(window_s) and window_s > 0):
            raise ValueError(f"window_s: must be > 0 s (got {window_s!r})")
        return cls(spec, speed, float(v["length_m"]), int(v["seed"]), dx, m, dt, window_s, str(v["bag_path"]))

    def ros_parameters(self) -> dict[str, Any]:
        """The node parameters that give this configuration (the one-process graph)."""
        return {"road": self.spec.label, "speed_m_s": float(self.speed_m_s), "length_m": float(self.length_m),
                "seed": int(self.seed), "dx_m": float(self.dx_m), "control_period_s": float(self.control_period_s),
                "window_s": float(self.window_s), "bag_path": self.bag_path}

    @property
    def sample_period_s(self) -> float:
        """dx / V: the time between two profile samples (m control periods)."""
        return self.dx_m / self.speed_m_s

    @property
    def plant_period_s(self) -> float:
        """The control period that makes m periods one sample interval exactly (dx / (V m))."""
        return self.dx_m / self.speed_m_s / self.periods_per_sample

    def profile(self) -> RoadProfile:
        """The road (RoadError naming the parameter: length, road, dx)."""
        return make_profile(self.spec, self.length_m, self.seed, dx_m=self.dx_m)

    def windows(self, profile: RoadProfile) -> list[tuple[int, list[float]]]:
        """(first sample, samples) of each window: about ``window_s`` of road each, the
        last one shorter; consecutive windows share their boundary sample."""
        z = [float(v) for v in profile.z_m]
        per = max(1, int(round(self.window_s / self.sample_period_s)))
        out = []
        j = 0
        while j < len(z) - 1:
            k = min(j + per, len(z) - 1)
            out.append((j, z[j:k + 1]))
            j = k
        return out

    def record(self, profile: RoadProfile) -> dict[str, Any]:
        """The road as the start marker and ``run.yaml`` carry it."""
        out: dict[str, Any] = {"spec": self.spec.label, "speed_m_s": float(self.speed_m_s),
                               "length_m": float(profile.length_m), "dx_m": float(self.dx_m),
                               "samples": int(len(profile.z_m)), "periods_per_sample": int(self.periods_per_sample),
                               "control_period_s": float(self.control_period_s)}
        if self.spec.kind == "iso8608":
            out["seed"] = int(self.seed)
            out["n_band"] = [float(b) for b in (profile.n_band_cycles_m or ())]
        return out
