"""Steady-state judgement on per-period peak windows (graph engine and ``saq report``).

The plant node publishes, for every excitation period ("window"), the continuous maxima
of |x1''|, |x1 - x2| and |x2 - x3| (``/saq/period_peaks``).  The sweep node decides from
them when a frequency is steady; ``saq report`` applies the very same rule to the windows
recorded in a bag, so that a report of a graph bag reproduces the run's CSV.

Rule: converged when the last two windows agree within ``tol``; or -- a sampled
controller makes the response only quasi-periodic -- when the maxima over the last
``block`` windows agree with those over the ``block`` before within ``block_tol`` and
the peaks inside the last block spread less than ``block_spread``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .steady import SteadyState

__all__ = ["WindowCriteria", "judge_windows"]


@dataclass(frozen=True)
class WindowCriteria:
    tol: float = 1e-4
    block: int = 10
    block_tol: float = 2e-3
    block_spread: float = 0.02
    settle_periods: int = 2
    max_periods: int = 400

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> "WindowCriteria":
        names = cls.__dataclass_fields__
        return cls(**{k: type(getattr(cls, k))(v) for k, v in d.items() if k in names})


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
    if n >= max(2, c.settle_periods + 1):
        a, b = P[-1], P[-2]
        if np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)) < c.tol:
            best = a
        elif c.block > 1 and n >= 2 * c.block + c.settle_periods:
            last = np.array(P[-c.block:])
            a = np.max(last, axis=0)
            b = np.max(P[-2 * c.block:-c.block], axis=0)
            spread = float(np.max((a - np.min(last, axis=0)) / np.maximum(np.abs(a), 1e-300)))
            if np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)) < c.block_tol and spread < c.block_spread:
                best = a
                reason = (f"quasi-periodic: maxima over {c.block} windows (peaks spread "
                          f"{100 * spread:.2g} % inside the block)")
    k = min(len(switches), c.block)
    sw = float(np.mean(list(switches)[-k:])) if k else math.nan
    if best is not None:
        return SteadyState(omega_rad_s, amplitude_m, "converged", n, float(best[0] / vin),
                           float(best[1] / vin), float(best[2] / vin), reason=reason, switches_per_period=sw,
                           peaks=(float(best[0]), float(best[1]), float(best[2])))
    if P and not np.all(np.isfinite(P[-1])):
        return SteadyState(omega_rad_s, amplitude_m, "diverged", n, math.nan, math.nan, math.nan,
                           reason="non-finite response")
    if n >= c.max_periods:
        return SteadyState(omega_rad_s, amplitude_m, "not_converged", n, math.nan, math.nan, math.nan,
                           reason=f"periods still differ after {c.max_periods} periods", switches_per_period=sw)
    return None
