"""The periodic semi-active limit under a harmonic base: the least peak acceleration any
schedule c(t) in the range reaches on a periodic orbit (``saq bound --omega``)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from saq_plant.model.params import QuarterCarParams
from saq_sweep.bound.nlp import IPOPT_OPTIONS, car_rate
from saq_sweep.bound.problem import BoundError

__all__ = ["PeriodicLimit", "periodic_limit", "PERIODIC_INTERVALS", "PASSIVE_GRID"]


@dataclass(frozen=True)
class PeriodicLimit:
    """The least peak |x1''| over one period that any schedule c(t) in [c_min, c_max]
    reaches under x3 = A sin(w t), periodicity as the boundary condition, as the
    thesis' T_acc = max|x1''| / (A w) (§3.2).  ``T_acc`` only when IPOPT converged."""

    omega_rad_s: float
    T_acc: float | None
    T_acc_passive_best: float     # the best constant c at this frequency (closed form)
    c_passive_best_N_s_m: float
    status: str
    converged: bool
    iterations: int
    wall_s: float
    c_N_s_m: np.ndarray = field(repr=False)


#: Intervals per period of the periodic transcription.
PERIODIC_INTERVALS = 400
#: Constant dampers tried for the passive start (linear in [c_min, c_max]).
PASSIVE_GRID = 200


def periodic_limit(params: QuarterCarParams, omega_rad_s: float, c_min_N_s_m: float, c_max_N_s_m: float, *,
                   n_intervals: int = PERIODIC_INTERVALS, amplitude_m: float = 0.01) -> PeriodicLimit:
    """The periodic optimum of the peak acceleration at ``omega_rad_s`` (epigraph form:
    minimise s with -s <= x1'' <= s at both ends of every interval, the one-sided values
    where c switches), trapezoidal collocation on ``n_intervals`` per period, started
    from the best constant damper (``passive_transmissibility``, closed form).  The car
    is linear in x3 for a fixed schedule, so T_acc does not depend on ``amplitude_m``."""
    import casadi as ca

    from saq_sweep.analysis.ride import passive_transmissibility

    if not (math.isfinite(omega_rad_s) and omega_rad_s > 0):
        raise BoundError(f"omega: must be > 0 rad/s (got {omega_rad_s!r})")
    if not (0.0 <= c_min_N_s_m < c_max_N_s_m and math.isfinite(c_max_N_s_m)):
        raise BoundError(f"c_max: must be finite and > c_min >= 0 (got {c_min_N_s_m!r}, {c_max_N_s_m!r})")
    if params.friction_N != 0.0:
        raise BoundError("friction: the bound's car has no guide friction (give friction_N = 0)")
    cs = np.linspace(c_min_N_s_m, c_max_N_s_m, PASSIVE_GRID)
    T_passive = np.array([passive_transmissibility(params, c, np.array([omega_rad_s]))[0, 0] for c in cs])
    best = int(np.argmin(T_passive))
    m1, k1 = params.m1_kg, params.k1_N_m
    w, A, N = float(omega_rad_s), float(amplitude_m), int(n_intervals)
    h = 2.0 * math.pi / w / N
    r = A * w * np.cos(w * h * np.arange(N + 1))  # x3' at the nodes
    opti = ca.Opti()
    X = opti.variable(4, N + 1)
    U = opti.variable(1, N)
    s = opti.variable()
    Xa, Xb = X[:, :-1], X[:, 1:]
    Ra, Rb = ca.DM(r[:-1].reshape(1, -1)), ca.DM(r[1:].reshape(1, -1))
    Fa, Fb = U * (Xa[2, :] - Xa[3, :]), U * (Xb[2, :] - Xb[3, :])

    opti.subject_to(Xb - Xa == h / 2 * (car_rate(params, Xa, Fa, Ra) + car_rate(params, Xb, Fb, Rb)))
    opti.subject_to(X[:, 0] == X[:, -1])
    opti.subject_to(opti.bounded(c_min_N_s_m, U, c_max_N_s_m))
    for acc in ((-k1 * Xa[0, :] - Fa) / m1, (-k1 * Xb[0, :] - Fb) / m1):
        opti.subject_to(opti.bounded(-s, acc, s))
    opti.minimize(s)
    opti.set_initial(U, np.full((1, N), cs[best]))
    opti.set_initial(s, float(T_passive[best]) * A * w)
    opti.solver("ipopt", {"print_time": False}, dict(IPOPT_OPTIONS))
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        values, stats = sol.value, sol.stats()
    except RuntimeError:  # a failed solve: its status, never a number
        values, stats = opti.debug.value, opti.stats()
    converged = bool(stats.get("success", False))
    return PeriodicLimit(w, float(values(s)) / (A * w) if converged else None, float(T_passive[best]),
                         float(cs[best]), str(stats.get("return_status", "unknown")), converged,
                         int(stats.get("iter_count", -1)), time.perf_counter() - t0,
                         np.atleast_1d(np.asarray(values(U), dtype=float).ravel()))
