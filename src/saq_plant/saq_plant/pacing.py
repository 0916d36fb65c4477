"""Real-time pacing of the plant's simulated clock (``real_time_factor`` r > 0).

With r > 0 the plant releases control period k -- publishes its measurement, which the
controller answers -- no earlier than its *release time* on the wall clock,

    R_k = W_0 + (k - k_0) dt / r,

where (k_0, W_0) is the anchor: the period and the monotonic time at which pacing
(re)started (the first step, or the first step after the plant held for want of a
schedule).  So simulated time advances at r times wall time.  A period whose release
comes later than its deadline -- the release time of the next period, R_k + dt / r:
it missed its whole wall-clock slot -- is *late*; its lateness is start - R_k.  A late
plant is not re-anchored: the following periods are released as soon as they are
computed until it is back on schedule, so sim time keeps to r times wall time on
average (the lateness is reported, not hidden).

This is bookkeeping only, without ROS: ``saq_plant.node.PlantNode`` calls
:meth:`Pacer.due` before publishing, :meth:`Pacer.started` when it publishes, and
reports :meth:`Pacer.status` on ``/diagnostics`` (``saq_plant.shared.protocol.TOPIC_DIAGNOSTICS``;
keys: :data:`DIAGNOSTIC_KEYS`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DIAGNOSTIC_KEYS", "DIAGNOSTIC_NAME", "Pacer"]

#: ``DiagnosticStatus.name`` of the plant's pacing report.
DIAGNOSTIC_NAME = "saq_plant: real-time pacing"

#: The ``DiagnosticStatus.values`` keys (every value a decimal string), in order:
#: the target factor r; the control period on the wall clock (dt / r, s); the periods
#: released since the node started; those of them that were late; the largest lateness
#: start - R_k of any released period (s; 0 before the first); the late periods since
#: the previous report; the plant's sim time (s); sim seconds per wall second from the
#: latest anchor to the latest release (the measured factor, kept while the plant
#: holds; 0 before any).
DIAGNOSTIC_KEYS = ("real_time_factor", "wall_period_s", "released_periods", "late_periods", "worst_lateness_s",
                   "late_since_last_report", "sim_time_s", "measured_factor")


@dataclass
class Pacer:
    """Release times, late-period count and worst lateness of a paced plant.

    ``factor`` = r > 0, ``period_s`` = the control period dt (sim seconds).  Times are
    seconds of one monotonic clock (``time.monotonic()``, the steady clock of the node's
    release timer)."""

    factor: float
    period_s: float
    anchor_k: int = 0
    anchor_s: float | None = None  # None: not anchored (the next step restarts pacing)
    released: int = 0
    late: int = 0
    worst_lateness_s: float = 0.0
    _late_reported: int = 0
    _from_k: int = 0        # the latest anchor, kept after stop() for measured_factor
    _from_s: float = 0.0
    _last_k: int = 0
    _last_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.factor > 0.0:
            raise ValueError(f"real_time_factor: a paced plant needs r > 0 (got {self.factor!r})")

    @property
    def wall_period_s(self) -> float:
        """One control period on the wall clock: dt / r."""
        return self.period_s / self.factor

    @property
    def anchored(self) -> bool:
        return self.anchor_s is not None

    def restart(self, k: int, now_s: float) -> None:
        """Period ``k`` is released now: the release times count from here."""
        self.anchor_k, self.anchor_s = int(k), float(now_s)
        self._from_k, self._from_s = int(k), float(now_s)
        self._last_k, self._last_s = int(k), float(now_s)

    def stop(self) -> None:
        """The plant holds (no schedule): the next step restarts pacing."""
        self.anchor_s = None

    def release_time(self, k: int) -> float:
        """R_k on the monotonic clock (the plant must be anchored)."""
        if self.anchor_s is None:
            raise RuntimeError("release_time: the pacer is not anchored")
        return self.anchor_s + (k - self.anchor_k) * self.wall_period_s

    def due(self, k: int, now_s: float) -> bool:
        """May period ``k`` be released at ``now_s``?  Half a wall period of slack: the
        release timer ticks on the anchor's phase (at R_k plus its latency), so a tick
        never releases the period after the one it is for."""
        return now_s >= self.release_time(k) - 0.5 * self.wall_period_s

    def started(self, k: int, now_s: float) -> float:
        """Period ``k`` is released (published) at ``now_s``: count it; its lateness."""
        lateness = now_s - self.release_time(k)
        self.released += 1
        if lateness > self.wall_period_s:
            self.late += 1
        if lateness > self.worst_lateness_s:
            self.worst_lateness_s = lateness
        self._last_k, self._last_s = int(k), float(now_s)
        return lateness

    def status(self, sim_time_s: float) -> dict[str, float]:
        """The diagnostic values (:data:`DIAGNOSTIC_KEYS`); resets the since-last count."""
        since = self.late - self._late_reported
        self._late_reported = self.late
        measured = 0.0
        if self._last_s > self._from_s:
            measured = (self._last_k - self._from_k) * self.period_s / (self._last_s - self._from_s)
        values = {"real_time_factor": self.factor, "wall_period_s": self.wall_period_s,
                  "released_periods": float(self.released), "late_periods": float(self.late),
                  "worst_lateness_s": self.worst_lateness_s, "late_since_last_report": float(since),
                  "sim_time_s": float(sim_time_s), "measured_factor": measured}
        return {key: values[key] for key in DIAGNOSTIC_KEYS}
