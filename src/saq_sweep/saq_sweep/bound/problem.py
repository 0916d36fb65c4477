"""A semi-active bound's problem: the car, the road, the objective, the limits, and its
exact re-simulation (the reference every transcription is checked against).

The car is the thesis' 2-DOF quarter car (Eqs. 2.1-2.2, no guide friction) on a base
``x3(t)`` linear between the road's samples (``saq_plant.model.road.ride``).  States
``x = (z, zt, v1, v2)`` with ``z = x1 - x2`` (suspension), ``zt = x2 - x3`` (tyre),
``v1 = x1'``, ``v2 = x2'``; the damper force ``F`` acts on ``m1`` against ``vr = v1 - v2``::

    m1 v1' = -K1 z - F,     m2 v2' = K1 z + F - K2 zt,     z' = vr,     zt' = v2 - x3'

The objective, a weighted sum of three accelerations squared (m^2/s^4)::

    J = (1/T) int_0^T [ rho_a x1''^2 + rho_t (K2 zt / m1)^2 + rho_z (w1^2 z)^2 ] dt

``K2 zt`` is the dynamic tyre force (tyre force less the static load) and ``w1^2 z`` the
deflection as an acceleration, so the weights are pure numbers.  The named weightings
(``OBJECTIVES``): ``lqr`` as the registry's LQR laws weigh the states (``clipped-lqr``,
``active-lqr``), ``comfort`` the body's acceleration alone and ``road-holding`` the
dynamic tyre force alone -- the two ends of the comfort/road-holding trade-off against
which semi-active benchmarks are stated (Poussot-Vassal, Spelta, Sename, Savaresi &
Dugard 2012, Annu. Rev. Control 36(1):148, Sec. 2).  A working-space limit ``|z| <=
z_max`` is a constraint, not a weight: the bound, the active optimum and the best passive
damper all keep it, and a law that breaks it is flagged, not compared; so is the damper's
force limit ``|F| <= f_max``.  With ``wk`` the acceleration term weighs ISO 2631-1's
Wk-weighted ``a_w`` instead of ``x1''``: the filter's eight states
(``saq_sweep.analysis.ride.wk_state_space``) join the car's, driven by ``x1''``, in the
transcription and in the exact re-simulation alike.


:func:`exact_objective` re-simulates a piecewise-constant ``c`` schedule without the
transcription: on each interval the car is linear with constant ``c`` and constant
base rate, so the state and the integral of the objective's integrand follow exactly
from one matrix exponential (Van Loan 1978, "Computing integrals involving the matrix
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from saq_plant.model.params import QuarterCarParams
from saq_plant.model.road import RoadProfile
from saq_plant.shared.errors import SaqError
from saq_sweep.analysis.ride import wk_state_space

__all__ = ["BoundError", "BoundProblem", "exact_objective", "objective_of_ride", "check_working_space",
           "passive_range", "passive_optimum"]


class BoundError(SaqError):
    """Bad input to the bound (the message names the parameter)."""




@dataclass(frozen=True)
class BoundProblem:
    """A car on a road, an objective and a semi-active set (module docstring)."""

    params: QuarterCarParams
    profile: RoadProfile
    speed_m_s: float
    c_min_N_s_m: float
    c_max_N_s_m: float
    rho_t: float = 0.1
    rho_z: float = 1.0
    substeps: int = 1
    rho_a: float = 1.0
    z_max_m: float | None = None
    f_max_N: float | None = None   # |F| <= f_max: the damper's force limit
    wk: bool = False            # weigh a_w (ISO 2631-1 Wk of x1'') instead of x1''

    def __post_init__(self) -> None:
        if self.params.friction_N != 0.0:
            raise BoundError("friction: the bound's car has no guide friction (give friction_N = 0)")
        if not (math.isfinite(self.speed_m_s) and self.speed_m_s > 0.0):
            raise BoundError(f"speed: must be > 0 m/s (got {self.speed_m_s!r})")
        if not (math.isfinite(self.c_min_N_s_m) and self.c_min_N_s_m >= 0.0):
            raise BoundError(f"c_min: must be a finite number >= 0 N s/m (got {self.c_min_N_s_m!r})")
        if not (math.isfinite(self.c_max_N_s_m) and self.c_max_N_s_m > self.c_min_N_s_m):
            raise BoundError(f"c_max: must be finite and > c_min {self.c_min_N_s_m:g} N s/m "
                             f"(got {self.c_max_N_s_m!r})")
        for name in ("rho_a", "rho_t", "rho_z"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise BoundError(f"{name}: must be a finite number >= 0 (got {v!r})")
        if self.rho_a + self.rho_t + self.rho_z == 0.0:
            raise BoundError("rho_a: the weights are all 0 (J would be 0 for any damper)")
        if self.z_max_m is not None and not (math.isfinite(self.z_max_m) and self.z_max_m > 0.0):
            raise BoundError(f"z_max: must be > 0 m (got {self.z_max_m!r})")
        if self.f_max_N is not None and not (math.isfinite(self.f_max_N) and self.f_max_N > 0.0):
            raise BoundError(f"f_max: must be > 0 N (got {self.f_max_N!r})")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise BoundError(f"substeps: must be an integer >= 1 (got {self.substeps!r})")
        if len(self.profile.z_m) < 2:
            raise BoundError("road: needs at least two samples")

    @property
    def n_states(self) -> int:
        """The car's four states, and the Wk filter's eight after them when ``wk``."""
        return 12 if self.wk else 4

    @property
    def sample_s(self) -> float:
        """Time between two road samples (s)."""
        return self.profile.dx_m / self.speed_m_s

    @property
    def h_s(self) -> float:
        """The transcription's interval (s)."""
        return self.sample_s / self.substeps

    @property
    def n_intervals(self) -> int:
        return (len(self.profile.z_m) - 1) * self.substeps

    @property
    def duration_s(self) -> float:
        return (len(self.profile.z_m) - 1) * self.sample_s

    def base_rate_m_s(self) -> np.ndarray:
        """x3' on each interval (the base is linear between samples)."""
        return np.repeat(np.diff(np.asarray(self.profile.z_m, dtype=float)) / self.sample_s, self.substeps)

    def as_dict(self) -> dict[str, Any]:
        return {"car": self.params.as_dict(), "road": self.profile.spec.label, "seed": self.profile.seed,
                "speed_m_s": self.speed_m_s, "length_m": self.profile.length_m,
                "dx_m": self.profile.dx_m, "c_min_N_s_m": self.c_min_N_s_m, "c_max_N_s_m": self.c_max_N_s_m,
                "rho_a": self.rho_a, "rho_t": self.rho_t, "rho_z": self.rho_z, "z_max_m": self.z_max_m,
                "f_max_N": self.f_max_N,
                "acceleration_weighting": "ISO 2631-1 Wk" if self.wk else "none",
                "substeps": self.substeps, "h_s": self.h_s,
                "n_intervals": self.n_intervals}


# -- the model ------------------------------------------------------------------


def _matrices(p: BoundProblem, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the car with damper ``c`` and the inputs u = (x3', F_extra): x' = A x +
    B u, and the objective's integrand |C [x; u]|^2 (``F_extra`` adds to ``c vr``: the
    active optimum's force, with ``c = 0``)."""
    m1, m2, k1, k2 = p.params.m1_kg, p.params.m2_kg, p.params.k1_N_m, p.params.k2_N_m
    w1 = p.params.omega1_rad_s
    A = np.array([[0.0, 0.0, 1.0, -1.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [-k1 / m1, 0.0, -c / m1, c / m1],
                  [k1 / m2, -k2 / m2, c / m2, -c / m2]])
    B = np.array([[0.0, 0.0], [-1.0, 0.0], [0.0, -1.0 / m1], [0.0, 1.0 / m2]])
    acc = np.array([[-k1 / m1, 0.0, -c / m1, c / m1, 0.0, -1.0 / m1]])  # x1'' as a row of [x; u]
    ra = math.sqrt(p.rho_a)
    tyre = np.array([[0.0, math.sqrt(p.rho_t) * k2 / m1, 0.0, 0.0, 0.0, 0.0]])
    deflection = np.array([[math.sqrt(p.rho_z) * w1 ** 2, 0.0, 0.0, 0.0, 0.0, 0.0]])
    if not p.wk:
        return A, B, np.vstack([ra * acc, tyre, deflection])
    # the Wk filter's states after the car's, driven by x1''; J weighs its output a_w (D = 0)
    Aw, Bw, Cw, _ = wk_state_space()
    nw = Aw.shape[0]
    A_full = np.block([[A, np.zeros((4, nw))], [Bw @ acc[:, :4], Aw]])
    B_full = np.vstack([B, Bw @ acc[:, 4:]])

    def wide(row: np.ndarray, filter_part: np.ndarray) -> np.ndarray:
        return np.hstack([row[:, :4], filter_part, row[:, 4:]])

    C = np.vstack([wide(np.zeros((1, 6)), ra * Cw), wide(tyre, np.zeros((1, nw))),
                   wide(deflection, np.zeros((1, nw)))])
    return A_full, B_full, C


def _interval_map(p: BoundProblem, c: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Q): w(t + h) = Phi w(t) and int_0^h |C w|^2 = w' Q w for w = [x; u], exactly
    (Van Loan) for constant ``c`` and inputs ``u``."""
    A, B, C = _matrices(p, c)
    nx = A.shape[0]
    n = nx + 2
    F = np.zeros((n, n))
    F[:nx, :nx] = A
    F[:nx, nx:] = B
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -F.T
    M[:n, n:] = C.T @ C
    M[n:, n:] = F
    E = scipy.linalg.expm(M * h)
    Phi = E[n:, n:]
    Q = Phi.T @ E[:n, n:]
    return Phi, 0.5 * (Q + Q.T)


def exact_objective(problem: BoundProblem, c_N_s_m: np.ndarray, force_N: np.ndarray | None = None,
                    ) -> tuple[float, np.ndarray]:
    """(J, states at the interval ends) of the piecewise-constant schedule ``c`` (one
    value per interval) -- and of a piecewise-constant force ``force_N`` added to it
    (the active optimum's, with ``c = 0``) -- from rest, without the transcription
    (module docstring)."""
    c = np.asarray(c_N_s_m, dtype=float)
    if c.shape != (problem.n_intervals,):
        raise BoundError(f"c: needs {problem.n_intervals} values, one per interval (got shape {c.shape})")
    f = np.zeros_like(c) if force_N is None else np.asarray(force_N, dtype=float)
    if f.shape != c.shape:
        raise BoundError(f"force: needs {problem.n_intervals} values, one per interval (got shape {f.shape})")
    r = problem.base_rate_m_s()
    h = problem.h_s
    cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    nx = problem.n_states
    x = np.zeros(nx)
    states = np.empty((len(c) + 1, nx))
    states[0] = x
    total = 0.0
    for k, (ck, rk, fk) in enumerate(zip(c, r, f)):
        maps = cache.get(ck)
        if maps is None:
            maps = cache[ck] = _interval_map(problem, float(ck), h)
        Phi, Q = maps
        w = np.array([*x, rk, fk])
        total += float(w @ Q @ w)
        x = (Phi @ w)[:nx]
        states[k + 1] = x
    return total / problem.duration_s, states


def objective_of_ride(problem: BoundProblem, history: Any) -> float:
    """J of an exact-engine ride (``RideHistory``), trapezoidal on the road's samples; with
    ``wk`` the acceleration weighted as the ride metrics weigh it (``wk_weight``)."""
    p = problem.params
    w1 = p.omega1_rad_s
    acc = np.asarray(history.x1ddot_m_s2, dtype=float)
    if problem.wk:
        from saq_sweep.analysis.ride import wk_weight

        acc = wk_weight(acc, problem.sample_s)
    integrand = (problem.rho_a * acc ** 2
                 + problem.rho_t * (p.k2_N_m * np.asarray(history.tire_m) / p.m1_kg) ** 2
                 + problem.rho_z * (w1 ** 2 * np.asarray(history.z_m)) ** 2)
    return float(np.trapezoid(integrand, dx=problem.sample_s) / problem.duration_s)


# -- the limits and the best passive damper ----------------------------------


def _extremes(problem: BoundProblem, c: float) -> tuple[float, float]:
    """(max |z|, max |F|) of the constant damper ``c`` on the problem's road (at the interval ends)."""
    states = exact_objective(problem, np.full(problem.n_intervals, c))[1]
    return float(np.abs(states[:, 0]).max()), float(np.abs(c * (states[:, 2] - states[:, 3])).max())


def _stroke_m(problem: BoundProblem, c: float) -> float:
    return _extremes(problem, c)[0]


def _force_N(problem: BoundProblem, c: float) -> float:
    return _extremes(problem, c)[1]


def check_working_space(problem: BoundProblem) -> None:
    """``BoundError`` when no constant damper in the range keeps the limits on the
    problem's road: the firmest strokes beyond ``z_max``, the softest pushes beyond
    ``f_max`` (then no passive reference exists)."""
    if problem.z_max_m is not None:
        stroke = _stroke_m(problem, problem.c_max_N_s_m)
        if stroke > problem.z_max_m:
            raise BoundError(f"z_max: even the firmest damper, {problem.c_max_N_s_m:.0f} N s/m, strokes {stroke:.4g} m "
                             f"on this road, beyond {problem.z_max_m:g} m")
    if problem.f_max_N is not None:
        force = _force_N(problem, problem.c_min_N_s_m)
        if force > problem.f_max_N:
            raise BoundError(f"f_max: even the softest damper, {problem.c_min_N_s_m:.0f} N s/m, pushes {force:.4g} N "
                             f"on this road, beyond {problem.f_max_N:g} N")


def passive_range(problem: BoundProblem, xatol_N_s_m: float) -> tuple[float, float]:
    """The constant dampers that keep the limits: ``[lo, hi]`` within ``[c_min, c_max]``.
    The stroke falls and the force grows as ``c`` grows (checked at the ends found), so
    each limit cuts one side, found by bisection to ``xatol_N_s_m``."""
    from scipy.optimize import brentq

    check_working_space(problem)
    lo, hi = problem.c_min_N_s_m, problem.c_max_N_s_m
    if problem.z_max_m is not None and _stroke_m(problem, lo) > problem.z_max_m:
        z_max = problem.z_max_m
        lo = float(brentq(lambda c: _stroke_m(problem, c) - z_max, lo, hi, xtol=xatol_N_s_m))
        while _stroke_m(problem, lo) > z_max and lo < hi:  # brentq's root may lie a hair on the striking side
            lo = min(hi, lo + xatol_N_s_m)
    if problem.f_max_N is not None and _force_N(problem, hi) > problem.f_max_N:
        f_max = problem.f_max_N
        hi = float(brentq(lambda c: _force_N(problem, c) - f_max, problem.c_min_N_s_m, hi, xtol=xatol_N_s_m))
        while _force_N(problem, hi) > f_max and hi > problem.c_min_N_s_m:
            hi = max(problem.c_min_N_s_m, hi - xatol_N_s_m)
    if lo > hi or not _keeps_limits(problem, lo) or not _keeps_limits(problem, hi):
        raise BoundError(f"f_max: no constant damper keeps both limits on this road (|z| <= {problem.z_max_m} m needs "
                         f"c >= {lo:.0f} N s/m, |F| <= {problem.f_max_N} N needs c <= {hi:.0f} N s/m)")
    return lo, hi


def _keeps_limits(problem: BoundProblem, c: float) -> bool:
    if problem.z_max_m is None and problem.f_max_N is None:
        return True  # nothing to keep: no ride needed
    stroke, force = _extremes(problem, c)
    return ((problem.z_max_m is None or stroke <= problem.z_max_m)
            and (problem.f_max_N is None or force <= problem.f_max_N))


def passive_optimum(problem: BoundProblem, *, xatol_N_s_m: float = 1.0) -> tuple[float, float]:
    """(c, J) of the best constant ``c`` in ``[c_min, c_max]`` (bounded Brent on
    :func:`exact_objective`) that keeps ``|z| <= z_max`` and ``|F| <= f_max``: with a
    limit the range that keeps it is found first (``passive_range``) and the search runs
    within it; ``BoundError`` when no constant damper keeps the limits."""
    from scipy.optimize import minimize_scalar

    n = problem.n_intervals

    def J(c: float) -> float:
        return exact_objective(problem, np.full(n, c))[0]

    lo, hi = passive_range(problem, xatol_N_s_m)
    if hi - lo <= xatol_N_s_m:
        return lo, J(lo)
    res = minimize_scalar(J, bounds=(lo, hi), method="bounded", options={"xatol": xatol_N_s_m})
    candidates = [(J(lo), lo), (J(hi), hi)]
    if _keeps_limits(problem, float(res.x)):
        candidates.append((float(res.fun), float(res.x)))
    j, c = min(candidates)
    return c, j
