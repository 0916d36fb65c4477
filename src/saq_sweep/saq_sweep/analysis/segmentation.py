"""Cutting a recording into excitation segments (``saq report``): from SAQ markers, from
the excitation topic, or estimated from the base displacement's zero crossings with
omega and A fitted by least squares."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from saq_sweep.analysis.bagdata import Series
from saq_sweep.analysis.mapping import AnalysisSettings

__all__ = ['SegmentSpan', 'segments_from_markers', 'segments_from_excitation', 'segments_estimated', 'fit_sine']


# ---------------------------------------------------------------------------
# Segmentation
# ---------------------------------------------------------------------------

@dataclass
class SegmentSpan:
    index: int
    t0: float
    t1: float
    omega: float = math.nan
    amplitude: float = math.nan
    source: str = 'estimated'
    complete: bool = True
    marker_status: str = ''
    reference: dict[str, Any] | None = None
    criteria: dict[str, Any] | None = None  # the sweep's steady-state rule (start marker)


def segments_from_markers(markers: list[tuple[float, str]], origin_ns: int,
                           t_last: float, truncated: bool) -> list[SegmentSpan]:
    segs: list[SegmentSpan] = []
    open_seg: SegmentSpan | None = None
    for t, text in markers:
        try:
            ev = json.loads(text)
        except ValueError:
            continue
        if not isinstance(ev, dict) or ev.get('event') not in ('start', 'end'):
            continue
        if 'stamp_ns' in ev:  # sim time of the marker, if the publisher gives it
            t = (int(ev['stamp_ns']) - origin_ns) * 1e-9
        idx = int(ev.get('index', len(segs)))
        w = float(ev.get('omega_rad_s', math.nan))
        a = float(ev.get('amplitude_m', math.nan))
        if ev['event'] == 'start':
            if open_seg is not None:  # no end marker: ends where the next one starts
                open_seg.t1 = t
                open_seg.complete = True
                segs.append(open_seg)
            open_seg = SegmentSpan(idx, t, math.inf, w, a, 'segment', complete=False)
            if isinstance(ev.get('criteria'), dict):
                open_seg.criteria = dict(ev['criteria'])
        else:
            if open_seg is None or open_seg.index != idx:
                if open_seg is not None:
                    open_seg.t1 = t
                    segs.append(open_seg)
                open_seg = SegmentSpan(idx, -math.inf, t, w, a, 'segment')
            open_seg.t1 = t
            open_seg.complete = True
            open_seg.marker_status = str(ev.get('status', ''))
            refkeys = ('T_acc', 'T_susp', 'T_tire')
            if any(k in ev for k in refkeys):
                open_seg.reference = {k: ev.get(k) for k in refkeys + ('status', 'periods') if k in ev}
            if math.isfinite(w):
                open_seg.omega = w
            if math.isfinite(a):
                open_seg.amplitude = a
            segs.append(open_seg)
            open_seg = None
    if open_seg is not None:
        open_seg.t1 = t_last
        open_seg.complete = not truncated
        segs.append(open_seg)
    return segs


def segments_from_excitation(series: dict[str, Series], t_last: float, truncated: bool) -> list[SegmentSpan]:
    s_w, s_a = series['exc_omega'], series['exc_amplitude']
    key = series['exc_index'].v if 'exc_index' in series else None
    n = len(s_w.t)
    if n == 0:
        return []
    if key is None:
        change = np.flatnonzero((np.diff(s_w.v) != 0) | (np.diff(s_a.v) != 0)) + 1
    else:
        change = np.flatnonzero(np.diff(key) != 0) + 1
    starts = np.concatenate([[0], change])
    segs = []
    for k, i0 in enumerate(starts):
        last = k == len(starts) - 1
        i1 = n - 1 if last else int(starts[k + 1]) - 1
        t1 = t_last if last else float(s_w.t[starts[k + 1]])
        idx = int(key[i0]) if key is not None else k
        segs.append(SegmentSpan(idx, float(s_w.t[i0]), t1, float(s_w.v[i1]), float(s_a.v[i1]),
                         'excitation', complete=not (last and truncated)))
    return segs


def _upward_crossings(t: np.ndarray, y: np.ndarray, h: float) -> np.ndarray:
    """Times of upward zero crossings of ``y`` with a Schmitt band ±h."""
    if len(y) < 3:
        return np.zeros(0)
    state = np.full(len(y), np.nan)
    state[y > h] = 1.0
    state[y < -h] = 0.0
    idx = np.where(~np.isnan(state), np.arange(len(y)), 0)
    np.maximum.accumulate(idx, out=idx)
    filled = state[idx]
    filled[np.isnan(state) & (idx == 0) & np.isnan(state[0])] = np.nan
    rises = np.flatnonzero((filled[1:] == 1.0) & (filled[:-1] == 0.0)) + 1
    zc = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    if len(zc) == 0 or len(rises) == 0:
        return np.zeros(0)
    k = np.searchsorted(zc, rises, side='right') - 1
    k = k[k >= 0]
    i = np.unique(zc[k])
    y0, y1 = y[i], y[i + 1]
    frac = -y0 / (y1 - y0)
    return t[i] + frac * (t[i + 1] - t[i])


def fit_sine(t: np.ndarray, y: np.ndarray, w: float) -> tuple[float, float]:
    """Least-squares a sin(wt) + b cos(wt) + c: (amplitude, residual RMS)."""
    if len(t) < 4:
        return math.nan, math.nan
    tt = t - t[0]
    X = np.column_stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt)])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return float(math.hypot(coef[0], coef[1])), float(np.sqrt(np.mean(r * r)))


def _refine_omega(t: np.ndarray, y: np.ndarray, w0: float) -> float:
    """Frequency of the best least-squares sine fit near ``w0``."""
    from scipy.optimize import minimize_scalar

    if len(t) < 8 or not math.isfinite(w0) or w0 <= 0:
        return w0
    span = float(t[-1] - t[0])
    dw = min(0.02 * w0, 4 * math.pi / max(span, 1e-9))  # within ~2 bins of the estimate
    res = minimize_scalar(lambda w: fit_sine(t, y, w)[1], bounds=(w0 - dw, w0 + dw),
                          method='bounded', options={'xatol': w0 * 1e-10})
    return float(res.x) if res.success else w0


def segments_estimated(series: dict[str, Series], st: AnalysisSettings,
                        truncated: bool) -> list[SegmentSpan]:
    x = series['base_displacement']
    if len(x.t) < 8:
        return []
    y = x.v - np.median(x.v)
    amp = float(np.percentile(np.abs(y), 99))
    if amp <= 0:
        return []
    tc = _upward_crossings(x.t, y, st.hysteresis * amp)
    if len(tc) < st.min_cycles + 1:
        return []
    per = np.diff(tc)
    groups: list[tuple[int, int]] = []  # cycle index ranges [i0, i1)
    i0 = 0
    for i in range(1, len(per) + 1):
        if i < len(per):
            ref = float(np.median(per[i0:i])) if i - i0 < 16 else float(np.median(per[i - 16:i]))
            if abs(per[i] - ref) <= st.freq_tol * ref:
                continue
        if i - i0 >= st.min_cycles:
            groups.append((i0, i))
        i0 = i
    segs = []
    for k, (a, b) in enumerate(groups):
        t0, t1 = float(tc[a]), float(tc[b])
        w0 = 2 * math.pi * (b - a) / (t1 - t0)
        lo, hi = np.searchsorted(x.t, [t0, t1])
        w = _refine_omega(x.t[lo:hi + 1], x.v[lo:hi + 1], w0)
        last = k == len(groups) - 1
        # a truncated bag may have cut the last cycle group short
        segs.append(SegmentSpan(k, t0, t1, w, math.nan, 'estimated', complete=not (last and truncated)))
    return segs


