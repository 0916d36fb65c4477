"""``saq replay-check``: the controller node on a recording's measurements, against the
damper state the recording holds (ROS-free part: reading, comparing, plotting).

A rig-layout bag (any topic mapping ``saq report`` reads, e.g. ``bags/rig_mapping.yaml``)
is turned into ``/saq/measurements`` samples (:func:`read_measurements`: suspension and
tire deflection, relative velocity, sprung acceleration at the bag's DAQ times; the
sprung velocity is not measured on the rig and is NaN), which the replay node
(``saq_sweep.nodes.replay``, ``mapping`` parameter) feeds to an unchanged controller
node in lockstep.  :func:`compare` then sets the commanded setting beside the setting
the bag recorded (``damper_mode``): per frequency segment (the shaker displacement's
segmentation of ``saq report``) the agreement fraction of the command and of the valve
the command would drive (each change takes ``switch_time_s``; a command arriving during
a move waits for it, as in ``saq_sweep.thesis.rigbag``), the switch-time differences
between that modelled valve and the recorded one, and switches per excitation period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.analysis.mapping import ReportError, TopicMapping
from saq_sweep.analysis.segmentation import SegmentSpan

__all__ = ["Measurements", "SegmentCheck", "read_measurements", "valve_states", "compare", "check_csv",
           "plot_check"]


@dataclass(frozen=True)
class Measurements:
    """A recording as the controller's input and the damper state it recorded."""

    t_ns: np.ndarray          # sample stamps, ns since the first sample
    values: np.ndarray        # (N, 5) in ``saq_plant.shared.protocol.MEASUREMENT_CHANNELS`` order
    mode_t: np.ndarray        # recorded damper setting: change times (s) ...
    mode_v: np.ndarray        # ... and the setting from then on (0 soft, 1 firm, 2 normal)
    segments: list[SegmentSpan]

    def recorded_at(self, t_s: np.ndarray) -> np.ndarray:
        """The recorded setting in force at each time (held from its last change)."""
        i = np.searchsorted(self.mode_t, t_s, side="right") - 1
        return np.where(i >= 0, self.mode_v[np.clip(i, 0, None)], np.nan)


def read_measurements(bag: str | Path, mapping: TopicMapping) -> Measurements:
    """The controller input and the recorded damper setting of ``bag`` (see module doc);
    :class:`ReportError` naming what is missing."""
    from saq_sweep.analysis.bagdata import build_series, read_bags
    from saq_sweep.analysis.segmentation import segments_estimated

    for name in ("relative_velocity", "damper_mode"):
        if getattr(mapping, name) is None:
            raise ReportError(f"--mapping: {name}: needed by the replay check, not in the mapping")
    got = read_bags([Path(bag)], mapping, None)
    series, _markers, _origin = build_series(got["data"])
    base = series["suspension_deflection"]
    if len(base.t) < 2:
        raise ReportError(f"bag: {bag} has fewer than two samples of suspension_deflection")
    t = base.t
    cols = []
    for name in ("suspension_deflection", "tire_deflection", "relative_velocity", "sprung_acceleration"):
        s = series[name]
        if len(s.t) < 2:
            raise ReportError(f"bag: {bag} has no {name} samples ({getattr(mapping, name).topic})")
        cols.append(s.v if np.array_equal(s.t, t) else np.interp(t, s.t, s.v))
    cols.append(np.full(len(t), np.nan))  # sprung_velocity: not measured on the rig
    mode = series["damper_mode"]
    if len(mode.t) == 0:
        raise ReportError(f"bag: {bag} has no damper_mode samples ({mapping.damper_mode.topic})")
    segs = segments_estimated(series, mapping.analysis, bool(got["truncated"]))
    t_ns = np.round((t - t[0]) * 1e9).astype(np.int64)
    return Measurements(t_ns, np.column_stack(cols), mode.t - t[0], mode.v.astype(float),
                        [SegmentSpan(s.index, s.t0 - t[0], s.t1 - t[0], s.omega, s.amplitude, s.source)
                         for s in segs])


def valve_states(t_s: np.ndarray, command: np.ndarray, switch_time_s: float) -> np.ndarray:
    """The setting a valve that needs ``switch_time_s`` per move is in at each sample,
    driven by ``command``: a change starts a move, the old setting holds until it ends,
    and a command arriving during a move waits for it (resolved on the sample grid)."""
    out = np.empty(len(command))
    state = float(command[0]) if len(command) else math.nan
    target: float | None = None
    done_at = 0.0
    for i, (t, c) in enumerate(zip(t_s, command)):
        if target is not None and t >= done_at:
            state, target = target, None
        if target is None and c != state:
            if switch_time_s <= 0.0:
                state = float(c)
            else:
                target, done_at = float(c), t + switch_time_s
        out[i] = state
    return out


def _changes(t: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(times, new values) where ``v`` changes."""
    k = np.flatnonzero(np.diff(v) != 0) + 1
    return t[k], v[k]


@dataclass(frozen=True)
class SegmentCheck:
    """One frequency segment of the check (switches per excitation period)."""

    index: int
    omega_rad_s: float
    periods: float
    samples: int
    agreement_command: float      # share of samples: command == recorded setting
    agreement_valve: float        # share of samples: modelled valve == recorded setting
    switches_command: float       # command changes per period
    switches_valve: float         # modelled valve moves per period
    switches_recorded: float      # recorded setting changes per period
    switch_dt_median_s: float     # |modelled - recorded| switch time, median over recorded switches
    switch_dt_p90_s: float

    def row(self) -> list[str]:
        def f(x: float) -> str:
            return "" if not math.isfinite(x) else repr(float(x))

        return [str(self.index), f(self.omega_rad_s), f(self.omega_rad_s / (2 * math.pi)), f(self.periods),
                str(self.samples), f(self.agreement_command), f(self.agreement_valve), f(self.switches_command),
                f(self.switches_valve), f(self.switches_recorded), f(self.switch_dt_median_s),
                f(self.switch_dt_p90_s)]


CSV_HEADER = ("segment,omega_rad_s,frequency_hz,periods,samples,agreement_command,agreement_valve,"
              "switches_per_period_command,switches_per_period_valve,switches_per_period_recorded,"
              "switch_dt_median_s,switch_dt_p90_s")


def compare(meas: Measurements, command: np.ndarray, switch_time_s: float) -> tuple[list[SegmentCheck], np.ndarray]:
    """Per segment of ``meas``, the commanded setting (one per sample) against the
    recorded one (module doc); also returns the modelled valve setting per sample."""
    t = meas.t_ns * 1e-9
    valve = valve_states(t, command, switch_time_s)
    rec = meas.recorded_at(t)
    vt, vv = _changes(t, valve)
    out = []
    for s in meas.segments:
        inside = (t >= s.t0) & (t < s.t1)
        n = int(inside.sum())
        periods = (s.t1 - s.t0) * s.omega / (2 * math.pi)
        if n < 2 or not periods > 0:
            continue
        ct, _ = _changes(t[inside], command[inside])
        rt = meas.mode_t[(meas.mode_t >= s.t0) & (meas.mode_t < s.t1)]
        rv = meas.mode_v[(meas.mode_t >= s.t0) & (meas.mode_t < s.t1)]
        dts = []
        for tr, v in zip(rt, rv):  # nearest modelled move to the same setting
            cand = vt[vv == v]
            if len(cand):
                dts.append(float(np.min(np.abs(cand - tr))))
        seg_valve = valve[inside]
        out.append(SegmentCheck(
            s.index, float(s.omega), float(periods), n,
            float(np.mean(command[inside] == rec[inside])), float(np.mean(seg_valve == rec[inside])),
            len(ct) / periods, int(np.count_nonzero(np.diff(seg_valve))) / periods, len(rt) / periods,
            float(np.median(dts)) if dts else math.nan, float(np.percentile(dts, 90)) if dts else math.nan))
    return out, valve


def check_csv(rows: list[SegmentCheck]) -> str:
    return "\n".join([CSV_HEADER] + [",".join(r.row()) for r in rows]) + "\n"


def plot_check(runs: dict[str, tuple[list[SegmentCheck], np.ndarray, np.ndarray]], meas: Measurements,
               out: Path, *, title: str, trace_hz: float = 1.0) -> Path:
    """Switches per period and agreement per frequency for each run (label -> (rows,
    command, valve)); a time trace of the segment nearest ``trace_hz``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 10))
    ax_sw, ax_ag, ax_tr = axes
    first = next(iter(runs.values()))[0]
    f = np.array([r.omega_rad_s for r in first]) / (2 * math.pi)
    ax_sw.plot(f, [r.switches_recorded for r in first], "k-o", label="recorded setting")
    for label, (rows, _c, _v) in runs.items():
        fr = np.array([r.omega_rad_s for r in rows]) / (2 * math.pi)
        ax_sw.plot(fr, [r.switches_command for r in rows], "--s", label=f"command, {label}")
        ax_sw.plot(fr, [r.switches_valve for r in rows], ":^", label=f"valve model, {label}")
        ax_ag.plot(fr, [r.agreement_command for r in rows], "--s", label=f"command, {label}")
        ax_ag.plot(fr, [r.agreement_valve for r in rows], ":^", label=f"valve model, {label}")
    ax_sw.axhline(4.0, color="grey", lw=0.8)
    ax_sw.text(f.min() if len(f) else 0.1, 4.3, "4: the law's switches per period", color="grey", fontsize=8)
    for ax in (ax_sw, ax_ag):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    ax_sw.set_yscale("log")
    ax_sw.set_ylabel("switches per period")
    ax_ag.set_ylabel("agreement with recorded setting")
    ax_ag.set_xlabel("excitation frequency (Hz)")
    ax_sw.set_title(title, fontsize=9)
    if meas.segments:
        seg = min(meas.segments, key=lambda s: abs(s.omega / (2 * math.pi) - trace_hz))
        t = meas.t_ns * 1e-9
        inside = (t >= seg.t0) & (t < min(seg.t1, seg.t0 + 3 * 2 * math.pi / seg.omega))
        ax_tr.step(t[inside], meas.recorded_at(t[inside]) + 0.0, "k-", where="post", label="recorded setting")
        for k, (label, (_rows, c, v)) in enumerate(runs.items()):
            off = 0.05 * (k + 1)
            ax_tr.step(t[inside], c[inside] + 2 * off, where="post", lw=0.8, label=f"command, {label}")
            ax_tr.step(t[inside], v[inside] + off, where="post", lw=0.8, label=f"valve model, {label}")
        ax_tr.set_xlabel("time (s)")
        ax_tr.set_ylabel("setting (0 soft, 1 firm; offset)")
        ax_tr.set_title(f"three periods at {seg.omega / (2 * math.pi):.2f} Hz", fontsize=9)
        ax_tr.legend(fontsize=7)
    fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out)
    return out


def controller_values(law: Any, params: Any, input_filter_hz: float) -> dict[str, Any]:
    """The controller node's parameters for the check: the law and its gains, the car
    (the gains' scale), sampled timing and x1' integrated from the accelerometer (a rig
    measures no absolute velocity), and the input low-pass filter."""
    return {**law.ros_parameters(), "preset": params.name, "m1_kg": params.m1_kg, "k1_N_m": params.k1_N_m,
            "m2_kg": params.m2_kg, "k2_N_m": params.k2_N_m, "switch_timing": "sampled",
            "v1_source": "accelerometer", "input_filter_hz": float(input_filter_hz)}
