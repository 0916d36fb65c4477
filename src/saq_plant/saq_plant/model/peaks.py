"""Continuous maxima of the three response quantities of the transmissibilities (§3.2).

T_acc, T_susp and T_tire (Fig. 3.2) are ratios of the maxima of |x1''|, |x1 - x2| and
|x2 - x3| to the input velocity A w.  All three are linear forms in the engine's state
``y`` (x1'' through the mode's matrix: x1'' = M[x1'] . y, Eq. 2.7), so on a piece of
trajectory in one mode each is an exact function of time whose derivative is the form
times M.  The maximum of the continuous response over a set of such pieces is the
largest of

* the samples of every piece, its two ends included -- at a switching instant both
  one-sided limits, since x1'' jumps with the damper force; and
* the interior extrema, where the quantity's derivative changes sign between two
  samples.

:func:`peak_forms` defines the quantities for both users.  They refine the interior
extrema in two ways, of different cost:

* :func:`continuous_peaks` (the ideal engine's steady state, ``saq_plant.model.steady``):
  locates the zero of the derivative on the mode's exact Taylor series around the
  largest sampled maxima -- exact to round-off, done once per converged period;
* :func:`hermite_peaks` (the plant node, once per 1 ms control period): takes the
  extremum of the cubic Hermite interpolant through the two samples and their exact
  derivatives, on every interval where the derivative changes sign -- error O(dt^4),
  plain float arithmetic, no per-interval Taylor series.

:func:`sample_peaks` (samples only) is the steady-state solver's convergence measure.

Pure numerics: no rclpy, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from saq_plant.model.engine import V1, QuarterCarSystem, Segment, poly_eval, poly_root

__all__ = [
    "PEAK_QUANTITIES",
    "peak_forms",
    "sample_peaks",
    "refine_extremum",
    "continuous_peaks",
    "hermite_max",
    "hermite_peaks",
]

#: The quantities of :func:`peak_forms`, in order (T_acc, T_susp, T_tire of §3.2).
PEAK_QUANTITIES = ("x1ddot", "z", "tire")


def peak_forms(system: QuarterCarSystem, mode: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear forms of x1'' (Eq. 2.7 in ``mode``), x1 - x2 and x2 - x3 in the state."""
    return mode.M[V1].copy(), system.signal_forms["z"], system.tire_form


def sample_peaks(system: QuarterCarSystem, segments: Sequence[Segment]) -> np.ndarray:
    """Largest |x1''|, |x1 - x2|, |x2 - x3| over the samples of ``segments`` (no refinement)."""
    peaks = np.zeros(3)
    forms: dict[tuple[int, ...], np.ndarray] = {}  # (NSTATE, 3) per mode: one product per segment
    for seg in segments:
        F = forms.get(seg.mode.key)
        if F is None:
            F = forms[seg.mode.key] = np.column_stack(peak_forms(system, seg.mode))
        if len(seg.states):
            np.maximum(peaks, np.abs(seg.states @ F).max(axis=0), out=peaks)
    return peaks


def refine_extremum(seg: Segment, i: int, form: np.ndarray) -> float:
    """Largest |q| on the sample intervals around sample ``i`` of ``seg`` (exact solution)."""
    best = abs(float(seg.states[i] @ form))
    dform = form @ seg.mode.M
    for a in (i - 1, i):
        if a < 0 or a + 1 >= len(seg.times):
            continue
        dt = float(seg.times[a + 1] - seg.times[a])
        if dt <= 0.0:
            continue
        # dq/dt at both samples from the states themselves (exact): only intervals where it
        # changes sign hold an interior extremum, and only those need the Taylor series.
        d0 = float(seg.states[a] @ dform)
        d1 = float(seg.states[a + 1] @ dform)
        if d0 == 0.0 or (d0 > 0) == (d1 > 0):
            continue
        W = seg.mode.taylor @ seg.states[a]
        cq = W @ form
        cd = W @ dform
        t_ext = poly_root(cd, 0.0, dt, d0, d1)  # safeguarded Newton on dq/dt
        best = max(best, abs(poly_eval(cq, t_ext)))
    return best


def continuous_peaks(system: QuarterCarSystem, segments: Sequence[Segment]) -> np.ndarray:
    """Peaks of |x1''|, |z|, |x2 - x3| over ``segments`` (a period), refined around the
    largest sampled maxima on the exact solution (:func:`refine_extremum`)."""
    peaks = np.zeros(3)
    for q in range(3):
        cands: list[tuple[float, int, int]] = []
        for si, seg in enumerate(segments):
            form = peak_forms(system, seg.mode)[q]
            vals = np.abs(seg.states @ form)
            # Sampled local maxima (segment ends included): the continuous maximum lies
            # within one sample interval of one of them.
            padded = np.concatenate(([-1.0], vals, [-1.0]))
            local = np.nonzero((vals >= padded[:-2]) & (vals >= padded[2:]))[0]
            for i in local[np.argsort(vals[local])[-3:]]:
                cands.append((float(vals[i]), si, int(i)))
        cands.sort(reverse=True)
        best = 0.0
        for _, si, i in cands[:4]:
            seg = segments[si]
            best = max(best, refine_extremum(seg, i, peak_forms(system, seg.mode)[q]))
        peaks[q] = best
    return peaks


def hermite_max(p0: float, p1: float, m0: float, m1: float) -> float:
    """max |p(s)| on [0, 1] of the cubic Hermite with values p0, p1 and slopes m0, m1."""
    a = 2 * p0 + m0 - 2 * p1 + m1
    b = -3 * p0 - 2 * m0 + 3 * p1 - m1
    c = m0
    best = max(abs(p0), abs(p1))
    # stationary points: 3 a s^2 + 2 b s + c = 0
    A, B = 3.0 * a, 2.0 * b
    if A == 0.0:
        roots: tuple[float, ...] = (-c / B,) if B != 0.0 else ()
    else:
        disc = B * B - 4.0 * A * c
        if disc < 0.0:
            roots = ()
        else:
            sq = math.sqrt(disc)
            qq = -0.5 * (B + math.copysign(sq, B))  # numerically stable pair
            roots = (qq / A, c / qq) if qq != 0.0 else (-B / (2.0 * A),)
    for x in roots:
        if 0.0 < x < 1.0:
            best = max(best, abs(((a * x + b) * x + c) * x + p0))
    return best


def hermite_peaks(
    pieces: Iterable[tuple[Any, Sequence[float], np.ndarray]],
    forms: Callable[[Any], tuple[np.ndarray, np.ndarray]],
) -> list[float]:
    """Continuous maxima of |x1''|, |x1 - x2|, |x2 - x3| over ``pieces`` -- (mode, sample
    times, states) -- refined by :func:`hermite_max` where a derivative changes sign.

    ``forms(mode)`` gives the transposed forms of :func:`peak_forms` and of their time
    derivatives (forms times M), each (NSTATE, 3), so that one product per piece gives
    all values.  Plain floats: no per-step array allocations beyond those two products.
    """
    p0 = p1 = p2 = 0.0
    for seg_mode, seg_times, ys in pieces:
        FT, DFT = forms(seg_mode)
        vals = (ys @ FT).tolist()
        ders = (ys @ DFT).tolist()
        for a0, a1, a2 in vals:
            a0, a1, a2 = abs(a0), abs(a1), abs(a2)
            if a0 > p0:
                p0 = a0
            if a1 > p1:
                p1 = a1
            if a2 > p2:
                p2 = a2
        if len(vals) > 1:
            times = list(seg_times)
            for i in range(len(vals) - 1):
                d0, d1 = ders[i], ders[i + 1]
                for q in (0, 1, 2):
                    if d0[q] * d1[q] < 0.0:
                        h = times[i + 1] - times[i]
                        m = hermite_max(vals[i][q], vals[i + 1][q], d0[q] * h, d1[q] * h)
                        if q == 0 and m > p0:
                            p0 = m
                        elif q == 1 and m > p1:
                            p1 = m
                        elif q == 2 and m > p2:
                            p2 = m
    return [p0, p1, p2]
