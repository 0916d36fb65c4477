"""Pareto dominance (all objectives minimised) and a design's distance to a front.

Written with numpy rather than taken from a library: the non-dominated filter of a few
thousand points is one broadcast comparison, and none of SAQ's dependencies offers
one (pymoo or paretoset would be a large dependency for ten lines).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["non_dominated", "FrontDistance", "front_distance"]


def non_dominated(points: Sequence[Sequence[float]]) -> np.ndarray:
    """Boolean mask of the points no other point dominates.  ``q`` dominates ``p`` when
    ``q <= p`` in every objective and ``q < p`` in at least one; equal points do not
    dominate each other (both stay)."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise ValueError(f"points: expected an (n, k) array, got shape {p.shape}")
    if p.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    if not np.all(np.isfinite(p)):
        raise ValueError("points: every objective must be finite")
    le = np.all(p[:, None, :] <= p[None, :, :], axis=2)  # le[q, p]: q <= p everywhere
    lt = np.any(p[:, None, :] < p[None, :, :], axis=2)
    dominated = np.any(le & lt, axis=0)
    return ~dominated


@dataclass(frozen=True)
class FrontDistance:
    """Where a design stands against a front.

    ``improvement``: the largest fraction by which one front design beats it in *every*
    objective at once, max over front designs q of min_i (p_i - q_i) / p_i
    (the multiplicative epsilon indicator, Zitzler et al. 2003, written as a share):
    0.2 means a front design is at least 20 % lower in each objective; <= 0 means no
    front design beats it in all of them (it is on the front or beside it).
    ``best``: the index (into the front) of that front design.
    ``gaps``: per objective, (p_i - q_i) / p_i to that front design."""

    improvement: float
    best: int
    gaps: tuple[float, ...]

    @property
    def on_front(self) -> bool:
        return self.improvement <= 0.0


def front_distance(point: Sequence[float], front: Sequence[Sequence[float]]) -> FrontDistance:
    """``FrontDistance`` of ``point`` to the (non-empty) ``front``; objectives > 0."""
    p = np.asarray(point, dtype=float)
    f = np.asarray(front, dtype=float)
    if f.ndim != 2 or f.shape[0] == 0 or f.shape[1] != p.size:
        raise ValueError(f"front: expected a non-empty (n, {p.size}) array, got shape {f.shape}")
    if np.any(p <= 0.0):
        raise ValueError("point: objectives must be > 0 for a relative distance")
    rel = (p[None, :] - f) / p[None, :]
    worst = rel.min(axis=1)
    best = int(np.argmax(worst))
    return FrontDistance(float(worst[best]), best, tuple(float(x) for x in rel[best]))
