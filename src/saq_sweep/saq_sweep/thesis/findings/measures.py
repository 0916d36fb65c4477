"""The measures the findings' rules apply: band maxima and means, peak counts, sign
changes of Phi, and the ``needs_inputs`` mark of a finding function."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any
import numpy as np
from saq_sweep.thesis.figures import probe_omegas
from saq_sweep.thesis.findings.inputs import Finding

__all__ = ["phi_sign_changes"]


# ----------------------------------------------------------------------------- helpers


def band_value(sw: Any, band: str, attr: str = "T_acc", how: str = "max") -> float:
    _, sl = probe_omegas("chalasani")
    v = np.asarray(getattr(sw, attr), dtype=float)[sl[band]]
    v = v[np.isfinite(v)]
    if not v.size:
        return math.nan
    return float(v.max()) if how == "max" else float(np.exp(np.mean(np.log(v))))


def rounded(x: float, nd: int = 3) -> float:
    return float(f"{x:.{nd}g}") if math.isfinite(x) else x


def time_fraction(t: np.ndarray, mask: np.ndarray) -> float:
    """Fraction of [t0, t_end] during which ``mask`` holds (sample-and-hold on intervals)."""
    dt = np.diff(t)
    if dt.sum() <= 0:
        return math.nan
    m = np.asarray(mask[:-1], dtype=bool) & np.asarray(mask[1:], dtype=bool)
    return float(dt[m].sum() / dt.sum())


def phi_sign_changes(phi: np.ndarray, rel_tol: float = 1e-9) -> int:
    """Number of sign changes of the condition function over one (periodic) period.

    Zeros (lock-up, vr = 0 held) are skipped; the wrap-around from the end of the period
    to its start counts too.
    """
    phi = np.asarray(phi, dtype=float)
    scale = float(np.max(np.abs(phi))) if phi.size else 0.0
    s = np.sign(np.where(np.abs(phi) > rel_tol * scale, phi, 0.0))
    s = s[s != 0]
    if s.size < 2:
        return 0
    return int(np.count_nonzero(s[1:] != s[:-1]) + (1 if s[-1] != s[0] else 0))


def spike_ratio(h: Any) -> float:
    """Largest jump of x1'' at a break-away from lock-up, relative to max |x1''|."""
    lk = np.asarray(h.locked, dtype=bool)
    a = np.asarray(h.x1ddot_m_s2)
    peak = float(np.max(np.abs(a))) or 1.0
    jumps = [abs(a[i + 1] - a[i]) for i in range(len(lk) - 1) if lk[i] and not lk[i + 1]]
    return float(max(jumps) / peak) if jumps else 0.0


def n_peaks(y: np.ndarray, prominence: float = 0.05) -> int:
    """Local maxima of log10(y) standing out by ``prominence`` decades on both sides."""
    v = np.log10(np.asarray(y, dtype=float))
    v = v[np.isfinite(v)]
    n = 0
    for i in range(1, len(v) - 1):
        if v[i] >= v[i - 1] and v[i] > v[i + 1]:
            if v[i] - v[:i].min() > prominence and v[i] - v[i + 1:].min() > prominence:
                n += 1
    return n


def interp_at(sw: Any, w: float, attr: str = "T_acc") -> float:
    x = np.log(np.asarray(sw.omega_rad_s))
    y = np.asarray(getattr(sw, attr), dtype=float)
    ok = np.isfinite(y)
    return float(np.exp(np.interp(math.log(w), x[ok], np.log(y[ok]))))


def mean_in_band(sw: Any, lo: float, hi: float, attr: str) -> float:
    w = np.asarray(sw.omega_rad_s)
    y = np.asarray(getattr(sw, attr), dtype=float)
    m = (w >= lo) & (w <= hi) & np.isfinite(y)
    return float(np.exp(np.mean(np.log(y[m])))) if m.any() else math.nan


def nmax(v: np.ndarray) -> float:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def count_true(ok: Sequence[bool]) -> str:
    n, k = len(ok), sum(bool(x) for x in ok)
    return "agrees" if k == n else ("partly" if k > 0 else "disagrees")


# ----------------------------------------------------------------------------- findings

FindingFn = Callable[[Mapping[str, Any]], Finding]


def needs_inputs(*needs: str) -> Callable[[FindingFn], FindingFn]:
    """Mark a finding function with the inputs (``required_inputs`` names) it needs."""

    def deco(fn: FindingFn) -> FindingFn:
        fn.needs = needs  # type: ignore[attr-defined]
        return fn

    return deco
