"""Bags in, transmissibility out: offline analysis of recorded SAQ (or rig) bags.

No rclpy: bags are read with :class:`saq_sweep.io.bags.BagReader` (rosbags).  The steps
live in their own modules: the topic mapping (``mapping``), reading the channels
(``bagdata``), segmentation (``segmentation``); this module judges each segment and
writes the outputs.

Pipeline of :func:`analyze_bag`
===============================

1. **Read** only the topics named by the :class:`TopicMapping` (the SAQ layout of
   :mod:`saq_plant.shared.protocol` by default, or any rig layout from a small YAML file)
   and build one time series per channel.  Sample times are ``header.stamp`` for
   stamped messages (sim time in SAQ bags) and the bag log time otherwise; log
   times of unstamped topics (markers, damper commands) are mapped onto the stamp
   clock through the (log time, stamp) pairs of a stamped topic, so a recording
   made on the wall clock still lines up with sim-time samples.
2. **Segment** by excitation frequency: from ``/saq/segment`` start/end markers if
   the bag has them, else from the ``/saq/excitation`` messages (a new segment at
   each change of segment index), else -- the rig case -- from the base
   displacement itself: upward zero crossings with hysteresis cut it into cycles
   (sliding one-cycle windows), consecutive cycles whose frequency agrees within
   ``freq_tol`` form a segment, and the segment's dominant frequency is refined by
   a least-squares sine fit (ω as a free parameter).
3. **Steady state** per segment: whole periods are laid back from the segment end;
   the peaks max|x1''|, max|x1 - x2|, max|x2 - x3| of each period are compared with
   those of the previous period; the steady part is the run of trailing periods
   whose successive peaks agree within ``tol`` (relative), at most ``max_periods``
   of them.  It is ``converged`` when that run has at least ``min_periods``.  As in
   the sweep node, a quasi-periodic response (sampled controller whose period does
   not divide 2π/ω: the peaks wander by O(ωΔt)) is also steady when the maxima over
   the last ``block`` periods and over the ``block`` before agree within
   ``block_tol``; the steady part is then the last block.
4. **Transmissibility** (§3.2, Fig. 3.2): ``T_acc = max|x1''|/(Aω)``,
   ``T_susp = max|x1-x2|/(Aω)``, ``T_tire = max|x2-x3|/(Aω)`` with each peak the
   largest of the per-period peaks of the steady part.  ω and A come from the excitation
   topic (or the segment marker) when present, otherwise from the sine fit
   ``x3 ≈ a sin ωt + b cos ωt + c`` (A = hypot(a, b)).
   *Inter-sample peaks*: the samples (1 kHz) miss the true maximum by up to
   ``1 - cos(ω Δt / 2)`` (2.8e-3 at 150 rad/s), so each peak is refined by the
   parabola through the largest |sample| and its two neighbours (vertex accepted
   only when the parabola is concave and its vertex lies between the neighbours,
   i.e. not at a switching kink); for a sampled sinusoid the remaining error is
   O((ωΔt)^4), below 1e-5 at 150 rad/s.
5. **Quality** per segment (:class:`SegmentQuality`): periods used/available,
   convergence flag, THD of x1'' (least-squares DFT at the harmonics of ω over
   the whole steady periods: sqrt(Σ_{k=2..10} |X_k|²) / |X_1|, harmonics above
   Nyquist left out), damper-mode switches per period, fitted amplitude, and --
   when the bag's ``/saq/segment`` "end" marker carries its own result
   (``T_acc``/``T_susp``/``T_tire``/``status``/``periods`` keys) -- that reference
   and the largest relative difference to it; without such keys, the last window
   of the plant's ``/saq/period_peaks`` (continuous maxima, graph engine) of that
   segment is the reference.  The numbers are always computed from the raw
   measurement topics; the reference is only compared.

A truncated bag (cut mid-file) is read as far as its complete chunks go; only
complete segments (an end marker, or a following segment, seen) are reported and
exactly one :class:`~saq_sweep.io.bags.BagTruncatedWarning` "<bag> is truncated; N
complete segments reported" is issued.  A missing, empty or non-bag path raises
:class:`~saq_sweep.io.bags.NotABagError`; a bag lacking a required topic or field
raises :class:`ReportError`.

Marker timing: markers are unstamped ``std_msgs`` messages, so their time is the
log time mapped as in step 1.  A ``/saq/segment`` JSON may carry ``"stamp_ns"``
(sim time, integer ns) which is then used instead.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.io.bags import BagTruncatedWarning, NotABagError
from saq_sweep.analysis.bagdata import Series, build_series, read_bags
from saq_sweep.analysis.mapping import REQUIRED_CHANNELS, AnalysisSettings, TopicMapping
from saq_sweep.analysis.segmentation import (SegmentSpan, fit_sine, segments_estimated, segments_from_excitation,
                           segments_from_markers)
from saq_plant.model.steady import Transmissibility

__all__ = ['BagReport', 'SegmentHistory', 'SegmentQuality', 'analyze_bag', 'analyze_segment', 'write_report',
           'segments_csv']


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class SegmentQuality:
    """Per-segment result and quality figures (one row of ``segments.csv``)."""

    index: int
    omega_rad_s: float
    amplitude_m: float
    omega_source: str            # 'segment', 'excitation' or 'estimated'
    t_start_s: float             # segment bounds, s since the first sample
    t_end_s: float
    periods: int                 # whole periods used for T (steady part)
    periods_available: int       # whole periods in the segment
    converged: bool
    T_acc: float
    T_susp: float
    T_tire: float
    amplitude_fit_m: float = math.nan   # sine fit of x3 over the steady part
    thd_acc: float = math.nan           # harmonic distortion of x1''
    switches_per_period: float = math.nan
    marker_status: str = ''             # status of the bag's end marker ('' if none)
    reference: dict[str, Any] | None = None  # result carried by the bag's end marker
    reference_max_rel_diff: float = math.nan
    peak_source: str = 'samples'        # 'samples' or 'period_peaks' (recorded peak-hold windows)
    samples_T: tuple[float, float, float] = (math.nan, math.nan, math.nan)  # sample-based, if superseded

    @property
    def status(self) -> str:
        return 'converged' if self.converged else 'not_converged'


@dataclass(frozen=True)
class SegmentHistory:
    """Samples of the steady part of one segment (for Lissajous/time plots)."""

    index: int
    omega_rad_s: float
    t_s: np.ndarray
    x1ddot_m_s2: np.ndarray
    z_m: np.ndarray
    fd_N: np.ndarray | None


@dataclass
class BagReport:
    paths: tuple[Path, ...]
    label: str
    transmissibility: Transmissibility
    segments: list[SegmentQuality]
    message_counts: dict[str, int] = field(default_factory=dict)
    messages_read: int = 0
    truncated: bool = False
    notes: list[str] = field(default_factory=list)
    reference: Transmissibility | None = None
    histories: list[SegmentHistory] = field(default_factory=list, repr=False)
    settings: AnalysisSettings = field(default_factory=AnalysisSettings)

    @property
    def name(self) -> str:
        return ', '.join(str(p) for p in self.paths)


# ---------------------------------------------------------------------------
# Steady state, peaks, quality
# ---------------------------------------------------------------------------

def _refined_peak(t: np.ndarray, a: np.ndarray, i: int) -> float:
    """Parabola through |samples| i-1, i, i+1 (vertex kept only inside, concave)."""
    y0 = a[i]
    if i <= 0 or i + 1 >= len(a):
        return float(y0)
    h1, h2 = t[i] - t[i - 1], t[i + 1] - t[i]
    if h1 <= 0 or h2 <= 0:
        return float(y0)
    d1, d2 = a[i - 1] - y0, a[i + 1] - y0
    c2 = (d2 / h2 + d1 / h1) / (h1 + h2)
    if c2 >= 0:
        return float(y0)
    c1 = d2 / h2 - c2 * h2
    s = -c1 / (2 * c2)
    if not (-h1 <= s <= h2):
        return float(y0)
    return float(y0 - c1 * c1 / (4 * c2))


def _period_peaks(s: Series, edges: np.ndarray) -> np.ndarray:
    a = np.abs(s.v)
    bounds = np.searchsorted(s.t, edges, side='left')
    out = np.full(len(edges) - 1, np.nan)
    for k in range(len(edges) - 1):
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        if hi - lo < 2:
            continue
        i = lo + int(np.argmax(a[lo:hi]))
        out[k] = _refined_peak(s.t, a, i)
    return out


def _thd(s: Series, t0: float, t1: float, w: float, harmonics: int) -> float:
    lo, hi = np.searchsorted(s.t, [t0, t1])
    t, y = s.t[lo:hi], s.v[lo:hi]
    if len(t) < 8:
        return math.nan
    dt = float(np.median(np.diff(t)))
    nyq = math.pi / dt if dt > 0 else math.inf
    H = max(1, min(harmonics, int(nyq / w * 0.999)))
    tt = t - t0
    k = np.arange(1, H + 1)
    ph = np.outer(tt, k * w)
    X = np.column_stack([np.cos(ph), np.sin(ph), np.ones_like(tt)])
    if X.shape[1] >= len(t):
        return math.nan
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    mag = np.hypot(coef[:H], coef[H:2 * H])
    if mag[0] <= 0:
        return math.nan
    return float(np.sqrt(np.sum(mag[1:] ** 2)) / mag[0])


def _switches(s: Series, t0: float, t1: float) -> int:
    lo, hi = np.searchsorted(s.t, [t0, t1])
    v = s.v[max(lo - 1, 0):hi]  # include the mode in force at t0
    return int(np.count_nonzero(np.diff(v) != 0)) if len(v) > 1 else 0


_QUANT = ('sprung_acceleration', 'suspension_deflection', 'tire_deflection')


def analyze_segment(seg: SegmentSpan, series: dict[str, Series], st: AnalysisSettings,
                     ) -> tuple[SegmentQuality, SegmentHistory | None]:
    req = [series[n] for n in ('base_displacement',) + _QUANT]
    t0 = max(seg.t0, max(float(s.t[0]) if len(s.t) else math.inf for s in req))
    # samples strictly before the end marker / next segment
    t1 = min(seg.t1, min(float(s.t[-1]) if len(s.t) else -math.inf for s in req))
    if math.isfinite(seg.t1):
        for s in req:
            j = int(np.searchsorted(s.t, seg.t1, side='right'))
            if j > 0:
                t1 = min(t1, float(s.t[j - 1]))
    w = seg.omega
    x3 = series['base_displacement']
    nan = math.nan
    if not math.isfinite(w) or w <= 0:
        w = nan
    P = 2 * math.pi / w if math.isfinite(w) and w > 0 else nan
    n_avail = int(math.floor((t1 - t0) / P + 1e-9)) if math.isfinite(P) and t1 > t0 else 0
    base = dict(index=seg.index, omega_rad_s=float(w), amplitude_m=float(seg.amplitude),
                omega_source=seg.source, t_start_s=float(t0), t_end_s=float(t1),
                periods_available=n_avail, marker_status=seg.marker_status,
                reference=seg.reference)
    if n_avail < 1:
        return SegmentQuality(periods=0, converged=False, T_acc=nan, T_susp=nan, T_tire=nan,
                              **base), None
    n_look = min(n_avail, max(st.max_periods + 1, 2 * st.block if st.block > 1 else 0))
    edges = t1 - P * np.arange(n_look, -1, -1, dtype=float)
    peaks = np.column_stack([_period_peaks(series[q], edges) for q in _QUANT])  # (n_look, 3)

    def agree(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
        rel = np.abs(a - b) / np.maximum(np.abs(a), 1e-300)
        return bool(np.all(np.isfinite(rel)) and float(rel.max()) < tol)

    run = 1
    for k in range(n_look - 1, 0, -1):
        if run >= st.max_periods or not agree(peaks[k], peaks[k - 1], st.tol):
            break
        run += 1
    converged = run >= st.min_periods and bool(np.all(np.isfinite(peaks[-1])))
    used = run if converged else min(n_look, st.max_periods)
    B = st.block
    if not converged and B > 1 and n_look >= 2 * B:
        # quasi-periodic response (sampled controller, period not a divisor of 2π/ω): the
        # per-period peaks wander; steady when successive block maxima agree (as the sweep node)
        if agree(np.max(peaks[-B:], axis=0), np.max(peaks[-2 * B:-B], axis=0), st.block_tol):
            converged, used = True, B
    ta = float(edges[-used - 1])
    pk = np.max(peaks[-used:], axis=0) if np.all(np.isfinite(peaks[-used:])) else np.nanmax(peaks[-used:], axis=0)
    lo, hi = np.searchsorted(x3.t, [ta, t1])
    a_fit, _ = fit_sine(x3.t[lo:hi], x3.v[lo:hi], w)
    A = seg.amplitude if math.isfinite(seg.amplitude) and seg.amplitude > 0 else a_fit
    vin = A * w
    T = pk / vin if vin > 0 else np.full(3, nan)
    thd = _thd(series['sprung_acceleration'], ta, t1, w, st.harmonics)
    sw = nan
    if 'damper_mode' in series and len(series['damper_mode'].t):
        sw = _switches(series['damper_mode'], ta, t1) / used
    ref_diff = _reference_diff(seg.reference, T)
    base['amplitude_m'] = float(A)
    q = SegmentQuality(periods=int(used), converged=converged,
                       T_acc=float(T[0]), T_susp=float(T[1]), T_tire=float(T[2]),
                       amplitude_fit_m=float(a_fit), thd_acc=thd, switches_per_period=float(sw),
                       reference_max_rel_diff=float(ref_diff), **base)
    # one steady period for the plots
    tp = t1 - P
    acc, z = series['sprung_acceleration'], series['suspension_deflection']
    lo, hi = np.searchsorted(z.t, [tp, t1], side='left')
    tz = z.t[lo:hi + 1]
    fd = None
    if 'damper_force' in series and len(series['damper_force'].t):
        f = series['damper_force']
        fd = np.interp(tz, f.t, f.v)
    hist = SegmentHistory(seg.index, float(w), tz - tp, np.interp(tz, acc.t, acc.v), z.v[lo:hi + 1], fd)
    return q, hist


# ---------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------

def _reference_diff(reference: dict[str, Any] | None, T: Sequence[float]) -> float:
    """Largest relative difference of ``T`` (T_acc, T_susp, T_tire) to the bag's own result."""
    if not reference:
        return math.nan
    diffs = []
    for q, mine in zip(('T_acc', 'T_susp', 'T_tire'), T):
        r = reference.get(q)
        if isinstance(r, (int, float)) and math.isfinite(r) and r != 0:
            diffs.append(abs(mine - r) / abs(r))
    return max(diffs) if diffs else math.nan


def _with_window_result(q: SegmentQuality, s: SegmentSpan, series: dict[str, Any]) -> SegmentQuality:
    """Prefer the recorded peak-hold windows (``/saq/period_peaks``) where the bag has them.

    The plant's per-period maxima are those of the continuous response (one-sided limits
    at switching instants, where x1'' jumps), which 1 kHz samples can miss; judged by the
    sweep's own rule (``saq_sweep.analysis.windows``, criteria from the segment's start marker),
    they reproduce the run's result.  The sample-based values stay in ``samples_T``.
    """
    if 'pp_index' not in series or not math.isfinite(s.omega) or not math.isfinite(s.amplitude):
        return q
    from saq_sweep.analysis.windows import WindowCriteria, judge_windows

    sel = np.flatnonzero(series['pp_index'].v == s.index)
    if not len(sel):
        return q
    peaks = [np.array([series['pp_acc'].v[j], series['pp_z'].v[j], series['pp_tire'].v[j]]) for j in sel]
    switches = [float(series['pp_switches'].v[j]) for j in sel] if 'pp_switches' in series else []
    crit = WindowCriteria.from_mapping(s.criteria) if s.criteria else WindowCriteria()
    # The sweep decided on some window and moved on: judge the prefixes, first decision wins.
    judged = None
    for m in range(1, len(peaks) + 1):
        judged = judge_windows(peaks[:m], switches[:m], s.omega, s.amplitude, crit)
        if judged is not None:
            break
    if judged is None:
        return q
    return dataclasses.replace(
        q, T_acc=judged.T_acc, T_susp=judged.T_susp, T_tire=judged.T_tire, converged=judged.converged,
        periods=judged.periods, peak_source='period_peaks', samples_T=(q.T_acc, q.T_susp, q.T_tire),
        switches_per_period=judged.switches_per_period if math.isfinite(judged.switches_per_period)
        else q.switches_per_period,
        reference_max_rel_diff=_reference_diff(s.reference, (judged.T_acc, judged.T_susp, judged.T_tire)),
    )


def analyze_bag(path_or_paths: str | Path | Iterable[str | Path],
                mapping: TopicMapping | None = None, *,
                progress: Callable[[int, int], None] | None = None,
                label: str | None = None,
                settings: AnalysisSettings | None = None) -> BagReport:
    """Transmissibility and per-segment quality of one recording (see module doc).

    ``path_or_paths``: a bag (directory or .mcap) or several parts of one
    recording, read in order.  ``progress(done, total)`` is called every few
    thousand messages.  ``settings`` overrides ``mapping.analysis``.
    """
    if isinstance(path_or_paths, (str, Path)):
        paths = (Path(path_or_paths),)
    else:
        paths = tuple(Path(p) for p in path_or_paths)
    if not paths:
        raise NotABagError('no bag given')
    mapping = mapping if mapping is not None else TopicMapping.saq_default()
    st = settings if settings is not None else mapping.analysis
    raw = read_bags(paths, mapping, progress)
    series, markers, origin = build_series(raw['data'])
    truncated = bool(raw['truncated'])
    req = [series[n] for n in REQUIRED_CHANNELS if n in series]
    t_last = min((float(s.t[-1]) for s in req if len(s.t)), default=0.0)
    notes = list(raw['notes'])
    if markers:
        segs = segments_from_markers(markers, origin, t_last, truncated)
    elif 'exc_omega' in series:
        segs = segments_from_excitation(series, t_last, truncated)
    else:
        segs = segments_estimated(series, st, truncated)
    if 'exc_omega' in series and markers:  # ω, A from the excitation topic (primary)
        ew, ea = series['exc_omega'], series['exc_amplitude']
        ei = series['exc_index'].v if 'exc_index' in series else None
        for s in segs:
            if ei is not None:
                sel = np.flatnonzero(ei == s.index)
            else:
                sel = np.flatnonzero((ew.t >= s.t0 - 1e-3) & (ew.t <= s.t1))
            if len(sel):
                s.omega, s.amplitude, s.source = float(ew.v[sel[-1]]), float(ea.v[sel[-1]]), 'excitation'
    if 'pp_index' in series:
        pi = series['pp_index'].v
        for s in segs:
            sel = np.flatnonzero(pi == s.index)
            if s.reference is None and len(sel):
                j = sel[-1]
                vin = series['pp_amplitude'].v[j] * series['pp_omega'].v[j]
                if vin > 0:
                    s.reference = {'T_acc': float(series['pp_acc'].v[j] / vin),
                                   'T_susp': float(series['pp_z'].v[j] / vin),
                                   'T_tire': float(series['pp_tire'].v[j] / vin),
                                   'status': 'period_peaks', 'periods': int(len(sel))}
    dropped = [s for s in segs if not s.complete]
    segs = [s for s in segs if s.complete]
    if dropped and not truncated:
        notes.append(f'{len(dropped)} segment(s) without end marker left out')
    results: list[SegmentQuality] = []
    histories: list[SegmentHistory] = []
    for s in segs:
        q, h = analyze_segment(s, series, st)
        q = _with_window_result(q, s, series)
        results.append(q)
        if h is not None:
            histories.append(h)
        if q.periods_available < st.min_periods:
            notes.append(f'segment {q.index}: only {q.periods_available} whole period(s)')
    lab = label if label is not None else (paths[0].name or str(paths[0]))
    if lab.endswith('.mcap'):
        lab = lab[:-5]
    nanv = math.nan
    trans = Transmissibility(
        omega_rad_s=np.array([q.omega_rad_s for q in results], dtype=float),
        T_acc=np.array([q.T_acc if q.converged else nanv for q in results], dtype=float),
        T_susp=np.array([q.T_susp if q.converged else nanv for q in results], dtype=float),
        T_tire=np.array([q.T_tire if q.converged else nanv for q in results], dtype=float),
        status=tuple(q.status for q in results),
        periods=np.array([q.periods for q in results], dtype=int),
        label=lab,
    )
    reference = None
    if results and all(q.reference for q in results):
        def rv(q: SegmentQuality, k: str) -> float:
            v = q.reference.get(k) if q.reference else None
            return float(v) if isinstance(v, (int, float)) else nanv

        reference = Transmissibility(
            omega_rad_s=trans.omega_rad_s.copy(),
            T_acc=np.array([rv(q, 'T_acc') for q in results]),
            T_susp=np.array([rv(q, 'T_susp') for q in results]),
            T_tire=np.array([rv(q, 'T_tire') for q in results]),
            status=tuple(str((q.reference or {}).get('status', '')) for q in results),
            periods=np.array([int(rv(q, 'periods')) if math.isfinite(rv(q, 'periods')) else 0
                              for q in results], dtype=int),
            label=f'{lab} (bag reference)',
        )
    report = BagReport(paths=paths, label=lab, transmissibility=trans, segments=results,
                       message_counts=dict(sorted(raw['counts'].items())), messages_read=raw['read'],
                       truncated=truncated, notes=notes, reference=reference,
                       histories=histories, settings=st)
    if truncated:
        warnings.warn(f'{report.name} is truncated; {len(results)} complete segments reported',
                      BagTruncatedWarning, stacklevel=2)
    return report


SEGMENTS_HEADER = ('index,omega_rad_s,amplitude_m,omega_source,t_start_s,t_end_s,periods,'
                   'periods_available,status,T_acc,T_susp,T_tire,amplitude_fit_m,thd_acc,'
                   'switches_per_period,marker_status,ref_T_acc,ref_T_susp,ref_T_tire,ref_status,'
                   'ref_max_rel_diff,peak_source,samples_T_acc,samples_T_susp,samples_T_tire')


def segments_csv(report: BagReport) -> str:
    """``segments.csv``: one row per segment (values even when not converged)."""
    def f(v: Any) -> str:
        if v is None:
            return ''
        if isinstance(v, bool):
            return str(int(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return repr(float(v)) if math.isfinite(v) else ''
        return str(v).replace(',', ';')

    lines = [SEGMENTS_HEADER]
    for q in report.segments:
        r = q.reference or {}
        row = [q.index, q.omega_rad_s, q.amplitude_m, q.omega_source, q.t_start_s, q.t_end_s,
               q.periods, q.periods_available, q.status, q.T_acc, q.T_susp, q.T_tire,
               q.amplitude_fit_m, q.thd_acc, q.switches_per_period, q.marker_status,
               r.get('T_acc'), r.get('T_susp'), r.get('T_tire'), r.get('status'),
               q.reference_max_rel_diff, q.peak_source, *q.samples_T]
        lines.append(','.join(f(v) for v in row))
    return '\n'.join(lines) + '\n'


def _summary_yaml(report: BagReport) -> str:
    import yaml

    def num(v: float) -> float | None:
        return float(v) if math.isfinite(v) else None

    doc = {
        'command': 'saq report',
        'bags': [str(p) for p in report.paths],
        'label': report.label,
        'truncated': report.truncated,
        'segments': len(report.segments),
        'converged': sum(1 for q in report.segments if q.converged),
        'messages_read': report.messages_read,
        'message_counts': report.message_counts,
        'settings': {f.name: getattr(report.settings, f.name) for f in fields(report.settings)},
        'notes': report.notes,
    }
    if report.reference is not None:
        diffs = [q.reference_max_rel_diff for q in report.segments if math.isfinite(q.reference_max_rel_diff)]
        doc['reference_max_rel_diff'] = num(max(diffs)) if diffs else None
    return yaml.safe_dump(doc, sort_keys=False)


def write_report(report: BagReport, out_dir: str | Path, *, lissajous: bool = True) -> list[Path]:
    """Write ``transmissibility.csv`` (saq sweep format), ``segments.csv``,
    ``report.yaml``, ``transmissibility.png`` and (with damper force) one
    ``lissajous_<index>.png`` per segment into ``out_dir``, each atomically."""
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.plots.transmissibility import plot_transmissibility

    out = Path(out_dir)
    written = []
    files = {'transmissibility.csv': report.transmissibility.to_csv(),
             'segments.csv': segments_csv(report),
             'report.yaml': _summary_yaml(report)}
    if report.reference is not None:
        files['reference_transmissibility.csv'] = report.reference.to_csv()
    for name, text in files.items():
        write_atomic(out / name, text)
        written.append(out / name)
    written.append(plot_transmissibility([report.transmissibility], out / 'transmissibility.png',
                                         title=report.label))
    if lissajous:
        from saq_sweep.plots.history import plot_lissajous

        for h in report.histories:
            if h.fd_N is not None and len(h.z_m) > 2:
                written.append(plot_lissajous(
                    h.z_m, h.fd_N, out / f'lissajous_{h.index}.png',
                    f'{report.label}: segment {h.index}, ω = {h.omega_rad_s:.4g} rad/s'))
    return written
