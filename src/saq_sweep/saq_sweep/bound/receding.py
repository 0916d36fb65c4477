"""The bound on a road too long for one NLP: receding horizon with full preview, the kept
parts stitched and the whole schedule re-simulated exactly (``saq bound --horizon``)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from saq_sweep.bound.nlp import BoundResult, Solve, WarmStart, law_ride, solve_nlp
from saq_sweep.bound.problem import BoundError, BoundProblem, exact_objective, passive_optimum

__all__ = ["RecedingHorizon", "receding_horizon", "bound_receding"]


@dataclass(frozen=True)
class RecedingHorizon:
    """A long road solved window by window (``receding_horizon``).  ``J`` is the stitched
    schedule's, re-simulated exactly, and only when every window converged."""

    window_s: float
    preview_s: float
    windows: tuple[tuple[str, bool, int, float], ...]   # (IPOPT status, converged, iterations, wall s) per window
    converged: bool
    J: float | None
    c_N_s_m: np.ndarray = field(repr=False)
    states: np.ndarray = field(repr=False)
    wall_s: float = 0.0


def receding_horizon(problem: BoundProblem, window_s: float, preview_s: float, c_start_N_s_m: float, *,
                     semi_active: bool = True, progress: Any = None) -> RecedingHorizon:
    """The bound on a road too long for one NLP: windows of ``window_s`` solved with
    ``preview_s`` more road in view (full preview, as the clairvoyant optimum has), each
    from the state the previous window's kept part reached, started from the constant
    ``c_start_N_s_m``; the kept parts are stitched and the whole schedule re-simulated
    exactly (``exact_objective``).  ``semi_active=False``: the active optimum the same way
    (the force free; ``c_N_s_m`` then holds the force, N)."""

    if not (math.isfinite(window_s) and window_s >= problem.sample_s):
        raise BoundError(f"horizon: must be at least one road sample, {problem.sample_s:g} s (got {window_s!r})")
    if not (math.isfinite(preview_s) and preview_s >= 0.0):
        raise BoundError(f"preview: must be >= 0 s (got {preview_s!r})")
    say = progress or (lambda _msg: None)
    z = np.asarray(problem.profile.z_m, dtype=float)
    samples = len(z) - 1
    keep_n = max(1, int(round(window_s / problem.sample_s)))
    view_n = int(round(preview_s / problem.sample_s))
    x0 = np.zeros(problem.n_states)
    parts, windows = [], []
    t0 = time.perf_counter()
    for k0 in range(0, samples, keep_n):
        k1 = min(samples, k0 + keep_n + view_n)
        sub = replace(problem, profile=replace(problem.profile, z_m=z[k0:k1 + 1]))
        start = np.full(sub.n_intervals, c_start_N_s_m if semi_active else 0.0)
        s = solve_nlp(sub, WarmStart(f"window {k0}", start), semi_active=semi_active, x0=x0)
        kept = min(keep_n, k1 - k0) * problem.substeps
        part = s.c_N_s_m[:kept]
        parts.append(np.clip(part, problem.c_min_N_s_m, problem.c_max_N_s_m) if semi_active else part)
        windows.append((s.status, s.converged, s.iterations, s.wall_s))
        x0 = s.states[kept]
        say(f"window {len(windows)} ({k0 * problem.sample_s:.2f} s): {s.status}, {s.iterations} iterations, "
            f"{s.wall_s:.1f} s")
    c = np.concatenate(parts)
    if semi_active:
        J, states = exact_objective(problem, c)
    else:
        J, states = exact_objective(problem, np.zeros_like(c), force_N=c)
    ok = all(w[1] for w in windows)
    return RecedingHorizon(window_s, preview_s, tuple(windows), ok, J if ok else None, c, states,
                           time.perf_counter() - t0)


def _as_solve(label: str, rh: RecedingHorizon, *, semi_active: bool) -> Solve:
    """A receding-horizon run as one ``Solve`` (J: the stitched schedule's, exact)."""
    status = "all windows converged" if rh.converged else "; ".join(
        sorted({w[0] for w in rh.windows if not w[1]}))
    force = rh.c_N_s_m * (rh.states[:-1, 2] - rh.states[:-1, 3]) if semi_active else rh.c_N_s_m
    return Solve(label, status, rh.converged, sum(w[2] for w in rh.windows), rh.wall_s, rh.J, rh.c_N_s_m,
                 rh.states, force, rh.J)


def bound_receding(problem: BoundProblem, laws: Sequence[Any], window_s: float, preview_s: float, *,
                   progress: Any = None) -> BoundResult:
    """``bound_on_road`` for a road too long for one NLP: the bound and the active optimum
    by receding horizon (``receding_horizon``), each window started from the best passive
    damper; the laws are ridden for their J (not used as warm starts)."""
    say = progress or (lambda _msg: None)
    c_p, J_p = passive_optimum(problem)
    say(f"passive optimum: c = {c_p:.1f} N s/m, J = {J_p:.6g}")
    rides = [law_ride(problem, choice) for choice in laws]
    active = _as_solve("active (receding horizon)", receding_horizon(problem, window_s, preview_s, 0.0,
                                                                       semi_active=False), semi_active=False)
    say(f"active optimum: {active.status}, J = {active.J}")
    best = _as_solve("receding horizon", receding_horizon(problem, window_s, preview_s, c_p, progress=say),
                     semi_active=True)
    return BoundResult(problem, active, c_p, J_p, tuple(rides), (best,), best.J if best.converged else None,
                       best if best.converged else None,
                       status="converged" if best.converged else "no_solve_converged")
