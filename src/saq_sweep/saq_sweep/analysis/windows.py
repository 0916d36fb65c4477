"""Steady-state judgement on per-period peak windows (graph engine and ``saq report``).

The plant node publishes, for every excitation period ("window"), the continuous maxima
of |x1''|, |x1 - x2| and |x2 - x3| (``/saq/period_peaks``).  The sweep node decides from
them when a frequency is steady; ``saq report`` applies the very same rule to the windows
recorded in a bag, so that a report of a graph bag reproduces the run's CSV.

Rule: converged when each of the last ``periodic_windows`` (3) windows agrees with the
one before within ``tol`` and the distance still to go, extrapolated geometrically from
the last three windows, is below ``extrapolated_tol``; or -- a sampled controller makes
the response only quasi-periodic -- when the maxima over each of the last
``drift_blocks`` blocks of ``block`` windows (more if needed to span ``drift_s``
seconds) agree with those of the last block within ``block_tol`` and the peaks inside
the last block spread less than ``block_spread``.  A frequency is given up as
``not_converged`` only after ``max_periods`` windows *and* ``min_segment_s`` of
simulated time.

Why three windows: a transient that still swings by 100 % from window to window can
bring two successive windows within 1e-4 by coincidence (type 3 at 95 rad/s, window 19
of a sweep, all three peaks at once); three in a row do not.

Why the extrapolation: a transient that decays by a factor r per period changes the
peaks by e (1 - r) while it is still e away from steady.  At 150 rad/s the sprung mode
(~1 Hz, Table 3.1) needs ~30 excitation periods to decay by 1/e, so two windows agree
within 1e-4 while the peaks are still 0.3 % off.  The last two changes d1, d2 give
r = d1/d2 and the distance to go, d1 r/(1 - r) (Aitken's Delta^2 estimate); a growing or
alternating change with |r| >= 1 does not pass unless it is below 1 % of ``tol``.

Why several blocks: a slowly decaying transient that beats against the forced response
(type 3's "off" stage has no damping: at 95-150 rad/s it decays by 1/e in ~7 s, 100-180
periods) also spreads the peaks inside a block, and two successive block maxima can
agree within ``block_tol`` while the envelope is still 2.5 % above its steady value.
The blocks compared therefore span at least ``drift_blocks`` blocks and ``drift_s``
seconds (10 s: over that span a 7 s transient moves the envelope by 3/4 of its distance
to go, so ``block_tol`` holds it to ~0.3 %); a truly quasi-periodic envelope does not
drift at all.

Subharmonics (issue 14): a response that repeats after m > 1 windows (a period-m orbit:
type 3 at 3.61 rad/s on ``chalasani`` is period 4) never passes the rule above, whose
windows differ by a few per cent from one to the next.  It is converged, with
``period_multiple`` m, when for each of the m phases the windows m apart pass that
same rule (``periodic_windows`` repeats within ``tol``, the distance to go extrapolated
along the phase below ``extrapolated_tol``) and the phases' extrapolated limits are not
all equal within ``extrapolated_tol`` (an alternating period-1 transient has two phases
with one limit); the smallest such m <= ``max_multiple`` is taken and
the peaks are the maxima over the last m windows -- as the ideal engine reports them
(``saq_plant.model.steady``, ``MAX_MULTIPLE``).

Why a time floor: transients decay in time, not in excitation periods (type 3 at
150 rad/s is steady after ~1 200 periods, 52 s), while 400 periods at 1 rad/s are
42 minutes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from saq_plant.model.steady import DEFAULT_MAX_PERIODS, MAX_MULTIPLE, SteadyState

__all__ = ["WindowCriteria", "judge_windows"]


@dataclass(frozen=True)
class WindowCriteria:
    tol: float = 1e-4
    block: int = 10
    block_tol: float = 2e-3
    block_spread: float = 0.02
    settle_periods: int = 2
    max_periods: int = DEFAULT_MAX_PERIODS
    drift_blocks: int = 5
    extrapolated_tol: float = 1e-3
    periodic_windows: int = 3
    min_segment_s: float = 120.0
    drift_s: float = 10.0
    max_multiple: int = MAX_MULTIPLE

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> "WindowCriteria":
        names = cls.__dataclass_fields__
        values = {k: type(getattr(cls, k))(v) for k, v in d.items() if k in names}
        # criteria recorded before these tests existed: two blocks, no extrapolation
        values.setdefault("drift_blocks", 2)
        values.setdefault("extrapolated_tol", math.inf)
        values.setdefault("periodic_windows", 2)
        values.setdefault("min_segment_s", 0.0)
        values.setdefault("drift_s", 0.0)
        values.setdefault("max_multiple", 1)  # no subharmonic rule before it was recorded
        return cls(**values)


def _to_go(P: Sequence[np.ndarray], tol: float) -> float:
    """Largest relative distance to the steady state, extrapolated from the last three
    windows as a geometric decay, Aitken's Delta^2 (inf where |r| >= 1)."""
    if len(P) < 3:
        return math.inf
    scale = np.maximum(np.abs(P[-1]), 1e-300)
    d1 = (P[-1] - P[-2]) / scale
    d2 = (P[-2] - P[-3]) / scale
    tiny = np.abs(d1) < 1e-2 * tol
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(d2 != 0.0, d1 / d2, np.inf)
        to_go = np.where(np.abs(r) < 1.0, np.abs(d1 * r / (1.0 - r)), np.inf)
    return float(np.max(np.where(tiny, np.abs(d1), to_go)))


def _periodic(P: Sequence[np.ndarray], c: WindowCriteria) -> bool:
    """Each of the last ``periodic_windows`` windows within ``tol`` of the one before, and
    the extrapolated distance to go below ``extrapolated_tol``."""
    m = max(2, c.periodic_windows)
    if len(P) < m:
        return False
    for j in range(1, m):
        a, b = P[-j], P[-j - 1]
        if not np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)) < c.tol:
            return False
    return math.isinf(c.extrapolated_tol) or _to_go(P, c.tol) < c.extrapolated_tol


def _limit(seq: Sequence[np.ndarray]) -> np.ndarray:
    """The limit of a geometrically converging sequence from its last three terms
    (Aitken's Delta^2; the last term where the last two changes are equal)."""
    x0, x1, x2 = seq[-3], seq[-2], seq[-1]
    d1, d2 = x2 - x1, x1 - x0
    den = d1 - d2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den != 0.0, x2 - d1 * d1 / den, x2)


def _period_multiple(P: Sequence[np.ndarray], c: WindowCriteria) -> int:
    """The smallest m in 2..``max_multiple`` for which every one of the m phases (the
    windows m apart) passes :func:`_periodic` and the phases' limits are not all equal
    (within ``extrapolated_tol``, or ``tol`` without it): a period-1 response approached
    by an alternating transient has two phases that pass but share one limit.  1 if
    there is none."""
    need = max(3, c.periodic_windows)  # windows per phase (the extrapolation needs 3)
    same = c.tol if math.isinf(c.extrapolated_tol) else max(c.tol, c.extrapolated_tol)
    for m in range(2, c.max_multiple + 1):
        if len(P) < m * need + c.settle_periods:
            break
        phases = [P[len(P) - 1 - j::-m][::-1] for j in range(m)]
        if all(_periodic(ph, c) for ph in phases):
            limits = [_limit(ph) for ph in phases]
            if any(np.max(np.abs(lim - limits[0]) / np.maximum(np.abs(limits[0]), 1e-300)) >= same
                   for lim in limits[1:]):
                return m
    return 1


def _drift_blocks(c: WindowCriteria, omega_rad_s: float) -> int:
    """Blocks whose maxima must agree: ``drift_blocks``, or more to span ``drift_s``."""
    windows = c.drift_s * omega_rad_s / (2.0 * math.pi)
    return max(2, c.drift_blocks, math.ceil(windows / c.block))


def judge_windows(
    peaks: Sequence[np.ndarray],
    switches: Sequence[float],
    omega_rad_s: float,
    amplitude_m: float,
    criteria: WindowCriteria,
) -> SteadyState | None:
    """The segment's result once decided (converged / diverged / not_converged), else None."""
    c = criteria
    P = [np.asarray(p, dtype=float) for p in peaks]
    n = len(P)
    vin = amplitude_m * omega_rad_s
    best = None
    reason = ""
    multiple = 1
    if n >= max(2, c.settle_periods + 1):
        if _periodic(P, c):
            best = P[-1]
            reason = f"periodic: {max(2, c.periodic_windows)} successive windows within {c.tol:g}"
        elif (m := _period_multiple(P, c)) > 1:
            best = np.max(np.array(P[-m:]), axis=0)
            multiple = m
            reason = (f"periodic with period {m} windows (a subharmonic of order {m}): each phase "
                      f"{max(2, c.periodic_windows)} repeats within {c.tol:g}")
        elif c.block > 1 and n >= (blocks := _drift_blocks(c, omega_rad_s)) * c.block + c.settle_periods:
            last = np.array(P[-c.block:])
            a = np.max(last, axis=0)
            earlier = np.array([np.max(P[-(j + 1) * c.block:-j * c.block], axis=0) for j in range(1, blocks)])
            drift = float(np.max(np.abs(a - earlier) / np.maximum(np.abs(earlier), 1e-300)))
            spread = float(np.max((a - np.min(last, axis=0)) / np.maximum(np.abs(a), 1e-300)))
            if drift < c.block_tol and spread < c.block_spread:
                best = a
                reason = (f"quasi-periodic: maxima over {c.block} windows, {blocks} blocks agreeing "
                          f"(peaks spread {100 * spread:.2g} % inside the block)")
    k = min(len(switches), c.block)
    sw = float(np.mean(list(switches)[-k:])) if k else math.nan
    if best is not None:
        return SteadyState(omega_rad_s, amplitude_m, "converged", n, float(best[0] / vin),
                           float(best[1] / vin), float(best[2] / vin), reason=reason, switches_per_period=sw,
                           peaks=(float(best[0]), float(best[1]), float(best[2])), period_multiple=multiple)
    if P and not np.all(np.isfinite(P[-1])):
        return SteadyState(omega_rad_s, amplitude_m, "diverged", n, math.nan, math.nan, math.nan,
                           reason="non-finite response")
    if n >= c.max_periods and n * 2.0 * math.pi / omega_rad_s >= c.min_segment_s:
        return SteadyState(omega_rad_s, amplitude_m, "not_converged", n, math.nan, math.nan, math.nan,
                           reason=f"periods still differ after {n} periods", switches_per_period=sw)
    return None
