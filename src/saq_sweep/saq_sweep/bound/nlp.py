"""The semi-active bound on a road: transcription, IPOPT, the bracket, warm starts.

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

The semi-active set is a viscous range: ``F = c(t) vr`` with ``c`` in ``[c_min, c_max]``
(every such force is dissipative, ``F vr >= 0``).  The transcription: trapezoidal
collocation on the road's samples, ``substeps`` intervals each, ``c`` constant per
interval -- a smooth NLP (the force ``F`` as the variable with ``F vr >= 0`` instead is a
degenerate complementarity problem: IPOPT needed ten times the iterations for a worse
point on the same road).  It is nonconvex: what IPOPT returns is a feasible point, so
it is started from the best passive damper and from every law's own ride, and the best
is kept; the active optimum (``F`` free: a convex QP) lies below every one.

:func:`exact_objective` re-simulates a piecewise-constant ``c`` schedule without the
transcription: on each interval the car is linear with constant ``c`` and constant
base rate, so the state and the integral of the objective's integrand follow exactly
from one matrix exponential (Van Loan 1978, "Computing integrals involving the matrix
exponential", IEEE TAC 23(3):395-404).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.linalg

from saq_plant.model.params import QuarterCarParams
from saq_plant.model.road import RoadProfile, ride
from saq_plant.shared.errors import SaqError
from saq_sweep.bound.objectives import DEFAULT_OBJECTIVE, OBJECTIVES, Objective

__all__ = ["BoundError", "Objective", "OBJECTIVES", "DEFAULT_OBJECTIVE", "IPOPT_OPTIONS", "BoundProblem", "WarmStart", "Solve", "LawRide", "BoundResult", "IPOPT_TOL",
           "objective_of_ride", "exact_objective", "solve_semi_active", "active_optimum", "passive_optimum",
           "law_ride", "bounds_on_roads", "check_grid", "GridCheck", "GRID_TOL", "solve_start", "check_working_space", "passive_range", "bound_on_road", "PeriodicLimit", "periodic_limit", "PERIODIC_INTERVALS",
           "RecedingHorizon", "receding_horizon", "bound_receding"]

#: IPOPT's convergence tolerance (its ``tol``: scaled KKT error).
IPOPT_TOL = 1e-9
#: IPOPT's iteration limit per solve.
IPOPT_MAX_ITER = 3000
#: Every solve's IPOPT options.  The adaptive barrier update (Nocedal, Waechter & Waltz
#: 2009, "Adaptive barrier update strategies for nonlinear interior methods", SIAM J.
#: Optim. 19(4):1674) and the warm-start initial point (the start is a feasible ride, not
#: a guess) take the 10 s class-C road from 410 iterations and 72 s to about 230 and 21 s
#: on one core here, for the same J to 1e-4 (``benchmarks/bench_bound.py`` times them).
IPOPT_OPTIONS: dict[str, Any] = {"print_level": 0, "sb": "yes", "tol": IPOPT_TOL, "max_iter": IPOPT_MAX_ITER,
                                 "mu_strategy": "adaptive", "warm_start_init_point": "yes"}
#: A law's force lies in the set when ``F / vr`` is within ``[c_min, c_max]`` (this
#: relative slack) wherever ``|vr|`` exceeds ``VR_FLOOR_M_S``.
SET_SLACK = 1e-6
VR_FLOOR_M_S = 1e-9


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


@dataclass(frozen=True)
class WarmStart:
    """Where a solve starts: ``c`` per interval and the states at the interval ends
    (``(n_intervals + 1, 4)``; ``None``: IPOPT's default)."""

    label: str
    c_N_s_m: np.ndarray
    states: np.ndarray | None = None


@dataclass(frozen=True)
class Solve:
    """One IPOPT solve.  ``J`` (the transcription's) only when it converged (``None``
    otherwise); ``J_exact``: its schedule re-simulated exactly (``exact_objective``), where
    computed."""

    label: str
    status: str
    converged: bool
    iterations: int
    wall_s: float
    J: float | None
    c_N_s_m: np.ndarray = field(repr=False)   # per interval (the active optimum: F in N)
    states: np.ndarray = field(repr=False)    # (n_intervals + 1, 4)
    force_N: np.ndarray = field(repr=False)   # at the start of each interval
    J_exact: float | None = None


@dataclass(frozen=True)
class LawRide:
    """A registry law's own ride (the exact engine) and where its force lies.  ``in_set``:
    its force lies in the semi-active set, within ``f_max``, and its stroke within
    ``z_max`` (each if any)."""

    law: str
    J: float
    in_set: bool
    outside_share: float        # of the samples with |vr| > VR_FLOOR_M_S, outside [c_min, c_max]
    warm: WarmStart = field(repr=False)
    stroke_m: float = 0.0       # max |z| of the ride
    force_max_N: float = 0.0    # max |F| of the ride


#: The grid check's bar: J may change by this much (relative) when the grid is halved.
GRID_TOL = 0.01


@dataclass(frozen=True)
class GridCheck:
    """The best schedule re-solved on a grid of half the step (``substeps`` doubled),
    started from it: the relative change of the exact J, and whether it is within
    ``GRID_TOL`` (a failed solve is never converged)."""

    substeps: int
    J_grid: float
    J_halved: float | None
    relative_change: float | None
    status: str
    iterations: int
    wall_s: float

    @property
    def converged(self) -> bool:
        return self.relative_change is not None and self.relative_change <= GRID_TOL


@dataclass(frozen=True)
class BoundResult:
    """The bracket: ``J_active <= J_bound <= J_passive`` and every in-set law's J.
    ``J_bound`` is what the best schedule achieves, re-simulated exactly: a feasible
    semi-active ride's own J, not the transcription's estimate of it (``best.J``) --
    and only when the grid check (``grid``, where run) holds: ``status`` says why not."""

    problem: BoundProblem
    active: Solve
    passive_c_N_s_m: float
    J_passive: float
    laws: tuple[LawRide, ...]
    solves: tuple[Solve, ...]
    J_bound: float | None         # the best converged solve (None: none converged, or the grid check failed)
    best: Solve | None
    grid: GridCheck | None = None
    status: str = "converged"     # or "no_solve_converged", "grid_not_converged"

    def efficiency(self, J_law: float) -> float | None:
        """(J_passive - J_law) / (J_passive - J_bound): 1 at the bound, 0 at the best passive."""
        if self.J_bound is None or not self.J_passive > self.J_bound:
            return None
        return (self.J_passive - J_law) / (self.J_passive - self.J_bound)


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
    Aw, Bw, Cw, _ = _wk()
    nw = Aw.shape[0]
    A_full = np.block([[A, np.zeros((4, nw))], [Bw @ acc[:, :4], Aw]])
    B_full = np.vstack([B, Bw @ acc[:, 4:]])

    def wide(row: np.ndarray, filter_part: np.ndarray) -> np.ndarray:
        return np.hstack([row[:, :4], filter_part, row[:, 4:]])

    C = np.vstack([wide(np.zeros((1, 6)), ra * Cw), wide(tyre, np.zeros((1, nw))),
                   wide(deflection, np.zeros((1, nw)))])
    return A_full, B_full, C


def _wk() -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    from saq_sweep.analysis.ride import wk_state_space

    return wk_state_space()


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
    x = np.zeros(problem.n_states)
    states = np.empty((len(c) + 1, problem.n_states))
    states[0] = x
    total = 0.0
    for k, (ck, rk, fk) in enumerate(zip(c, r, f)):
        maps = cache.get(ck)
        if maps is None:
            maps = cache[ck] = _interval_map(problem, float(ck), h)
        Phi, Q = maps
        w = np.array([*x, rk, fk])
        total += float(w @ Q @ w)
        x = (Phi @ w)[:problem.n_states]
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


# -- the transcription -----------------------------------------------------------


def _car_rate(params: QuarterCarParams, x: Any, force: Any, base_rate: Any) -> Any:
    """x' of the module docstring's car for CasADi columns of states ``x`` (4 x n), the
    damper force and x3' per column: the one home of the transcriptions' dynamics."""
    import casadi as ca

    m1, m2, k1, k2 = params.m1_kg, params.m2_kg, params.k1_N_m, params.k2_N_m
    return ca.vertcat(x[2, :] - x[3, :], x[3, :] - base_rate, (-k1 * x[0, :] - force) / m1,
                      (k1 * x[0, :] + force - k2 * x[1, :]) / m2)


def _solve(problem: BoundProblem, warm: WarmStart, *, semi_active: bool, x0: np.ndarray | None = None) -> Solve:
    import casadi as ca

    p = problem.params
    m1, k1, k2, w1 = p.m1_kg, p.k1_N_m, p.k2_N_m, p.omega1_rad_s
    N, h = problem.n_intervals, problem.h_s
    opti = ca.Opti()
    X = opti.variable(problem.n_states, N + 1)
    U = opti.variable(1, N)
    R = ca.DM(problem.base_rate_m_s().reshape(1, -1))
    # from rest on the first sample, as ``ride`` (or where the previous window left the car)
    opti.subject_to(X[:, 0] == (ca.DM(np.asarray(x0, dtype=float)) if x0 is not None else 0))
    Xa, Xb = X[:, :-1], X[:, 1:]
    if semi_active:
        Fa, Fb = U * (Xa[2, :] - Xa[3, :]), U * (Xb[2, :] - Xb[3, :])
        opti.subject_to(opti.bounded(problem.c_min_N_s_m, U, problem.c_max_N_s_m))
    else:
        Fa = Fb = U

    def body_acceleration(x: Any, f: Any) -> Any:
        return (-k1 * x[0, :] - f) / m1

    if problem.wk:  # the filter's states, driven by x1''; its output a_w is what J weighs
        Aw, Bw, Cw, _ = (ca.DM(m) for m in _wk())

        def rate(x: Any, f: Any) -> Any:
            return ca.vertcat(_car_rate(p, x[:4, :], f, R), Aw @ x[4:, :] + Bw @ body_acceleration(x, f))

        def weighted(x: Any, f: Any) -> Any:
            return Cw @ x[4:, :]
    else:
        def rate(x: Any, f: Any) -> Any:
            return _car_rate(p, x, f, R)

        weighted = body_acceleration

    def integrand(x: Any, f: Any) -> Any:
        return (problem.rho_a * weighted(x, f) ** 2 + problem.rho_t * (k2 * x[1, :] / m1) ** 2
                + problem.rho_z * (w1 ** 2 * x[0, :]) ** 2)

    opti.subject_to(Xb - Xa == h / 2 * (rate(Xa, Fa) + rate(Xb, Fb)))
    if problem.z_max_m is not None:
        opti.subject_to(opti.bounded(-problem.z_max_m, X[0, 1:], problem.z_max_m))
    if problem.f_max_N is not None:  # at both ends of every interval (the one-sided values where c switches)
        for f in ((Fa, Fb) if semi_active else (U,)):
            opti.subject_to(opti.bounded(-problem.f_max_N, f, problem.f_max_N))
    J = h / 2 * ca.sum2(integrand(Xa, Fa) + integrand(Xb, Fb)) / problem.duration_s
    opti.minimize(J)
    opti.set_initial(U, np.asarray(warm.c_N_s_m, dtype=float).reshape(1, -1))
    if warm.states is not None:
        opti.set_initial(X, np.asarray(warm.states, dtype=float).T)
    opti.solver("ipopt", {"print_time": False}, dict(IPOPT_OPTIONS))
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        values = sol.value
        stats = sol.stats()
    except RuntimeError:  # CasADi raises on a failed solve; the debug values are the last iterate
        values = opti.debug.value
        stats = opti.stats()
    wall = time.perf_counter() - t0
    status = str(stats.get("return_status", "unknown"))
    converged = bool(stats.get("success", False))
    u = np.atleast_1d(np.asarray(values(U), dtype=float).ravel())
    x = np.asarray(values(X), dtype=float).T
    force = u * (x[:-1, 2] - x[:-1, 3]) if semi_active else u
    return Solve(warm.label, status, converged, int(stats.get("iter_count", -1)), wall,
                 float(values(J)) if converged else None, u, x, force)


def solve_semi_active(problem: BoundProblem, warm: WarmStart) -> Solve:
    """The semi-active NLP from ``warm``."""
    return _solve(problem, warm, semi_active=True)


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
        s = _solve(sub, WarmStart(f"window {k0}", start), semi_active=semi_active, x0=x0)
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


def active_optimum(problem: BoundProblem) -> Solve:
    """The same objective with the force free (the active optimum: a convex QP)."""
    return _solve(problem, WarmStart("active", np.zeros(problem.n_intervals)), semi_active=False)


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


def law_ride(problem: BoundProblem, choice: Any) -> LawRide:
    """A registry law (``LawChoice``) on the problem's road by the exact engine: its J, whether
    its force lies in the set, and the warm start it gives (``c = F / vr`` clipped into
    the set, per interval; its states)."""
    h = ride(problem.params, choice.build(problem.params), problem.profile, problem.speed_m_s)
    vr = np.asarray(h.vr_m_s)
    fd = np.asarray(h.fd_N)
    moving = np.abs(vr) > VR_FLOOR_M_S
    c = np.where(moving, fd / np.where(moving, vr, 1.0), problem.c_min_N_s_m)
    lo = problem.c_min_N_s_m * (1 - SET_SLACK) - SET_SLACK
    hi = problem.c_max_N_s_m * (1 + SET_SLACK)
    outside = moving & ((c < lo) | (c > hi))
    stops = moving & (np.abs(fd) > 0) & (fd * vr < 0)  # not dissipative at all
    share = float((outside | stops).sum() / max(1, int(moving.sum())))
    c_in = np.clip(c, problem.c_min_N_s_m, problem.c_max_N_s_m)
    per_sample = 0.5 * (c_in[:-1] + c_in[1:])
    states = np.column_stack([h.z_m, h.tire_m, h.x1dot_m_s, h.x2dot_m_s])
    if problem.substeps > 1:  # states at the substep ends: linear between samples (a start, not a solution)
        t_s = np.arange(len(states)) * problem.sample_s
        t_i = np.arange(problem.n_intervals + 1) * problem.h_s
        states = np.column_stack([np.interp(t_i, t_s, states[:, j]) for j in range(4)])
    if problem.wk:  # the filter's states too: those of the clipped schedule's own ride
        states = exact_objective(problem, np.repeat(per_sample, problem.substeps))[1]
    warm = WarmStart(choice.name, np.repeat(per_sample, problem.substeps), states)
    stroke = float(np.abs(np.asarray(h.z_m)).max())
    force = float(np.abs(fd).max())
    within = ((problem.z_max_m is None or stroke <= problem.z_max_m)
              and (problem.f_max_N is None or force <= problem.f_max_N * (1 + SET_SLACK)))
    return LawRide(choice.name, objective_of_ride(problem, h), share == 0.0 and within, share, warm, stroke, force)


def bound_on_road(problem: BoundProblem, laws: Sequence[Any] = (), *, progress: Any = None,
                  executor: Any = None, grid_check: bool = True) -> BoundResult:
    """The bracket and the bound: the active optimum, the best passive damper, each law's
    ride (``LawChoice``), and the semi-active NLP from the passive optimum and from
    every law's ride; the best converged solve is the bound.  ``executor``
    (``saq_sweep.design.execute.Executor``): where the warm-started solves run, as tasks
    (default: one after the other, here); ``grid_check``: as ``bounds_on_roads``."""
    say = None if progress is None else (lambda _k, msg: progress(msg))
    [(_, result)] = list(bounds_on_roads([problem], laws, progress=say, executor=executor, grid_check=grid_check))
    return result


def bounds_on_roads(problems: Sequence[BoundProblem], laws: Sequence[Any] = (), *, progress: Any = None,
                    executor: Any = None, grid_check: bool = True) -> Iterator[tuple[int, BoundResult]]:
    """``(k, bound_on_road(problems[k], laws))`` as each problem's last solve finishes: the
    references and warm starts of every problem first (here), then every warm-started
    solve of every problem as one batch of tasks on ``executor``, so that a cluster
    with more workers than one problem has starts is kept busy.  ``progress`` gets
    ``(k, message)``.  ``grid_check``: each bound re-solved on the halved grid
    (``check_grid``, here); beyond ``GRID_TOL`` no J_bound is reported."""
    say = progress or (lambda _k, _msg: None)
    prepared = []
    for k, problem in enumerate(problems):
        prepared.append(_references(problem, laws, lambda msg, k=k: say(k, msg)))
    items = [(k, w) for k, (_, _, _, _, starts) in enumerate(prepared) for w in starts]
    runs = executor.map(solve_start, tuple(problems), items) if executor is not None else (
        (i, solve_start(problems, item)) for i, item in enumerate(items))
    solved: dict[int, Solve] = {}
    left = [len(p[4]) for p in prepared]
    for i, s in runs:
        k = items[i][0]
        solved[i] = s
        left[k] -= 1
        say(k, f"from {s.label}: {s.status}, {s.iterations} iterations, {s.wall_s:.1f} s, "
               f"J = {s.J if s.J is not None else 'n/a'}")
        if left[k] == 0:
            mine = [solved[j] for j, (kk, _) in enumerate(items) if kk == k]
            result = _assemble(problems[k], prepared[k], mine)
            if grid_check and result.best is not None:
                grid = check_grid(problems[k], result.best)
                say(k, f"grid check ({grid.substeps} intervals per sample): {grid.status}, J changed by "
                       + ("n/a" if grid.relative_change is None else f"{100 * grid.relative_change:.3g} %"))
                result = replace(result, grid=grid, **({} if grid.converged else
                                                       {"J_bound": None, "status": "grid_not_converged"}))
            yield k, result


def check_grid(problem: BoundProblem, best: Solve) -> GridCheck:
    """``best`` (a converged solve of ``problem``) re-solved with twice the intervals per
    sample, from its own schedule (each value repeated); the change of the exact J."""
    fine = replace(problem, substeps=2 * problem.substeps)
    c = np.repeat(best.c_N_s_m, 2)
    _, states = exact_objective(fine, c)
    s = solve_semi_active(fine, WarmStart("halved grid", c, states))
    J_grid = float(best.J_exact if best.J_exact is not None else exact_objective(problem, best.c_N_s_m)[0])
    J_fine = exact_objective(fine, s.c_N_s_m)[0] if s.converged else None
    change = None if J_fine is None else abs(J_fine - J_grid) / J_fine
    return GridCheck(fine.substeps, J_grid, J_fine, change, s.status, s.iterations, s.wall_s)


def solve_start(problems: Sequence[BoundProblem], item: tuple[int, WarmStart]) -> Solve:
    """One task of :func:`bounds_on_roads`: problem ``item[0]`` from warm start ``item[1]``."""
    k, warm = item
    return solve_semi_active(problems[k], warm)


def _references(problem: BoundProblem, laws: Sequence[Any], say: Any
                ) -> tuple[Solve, float, float, tuple[LawRide, ...], tuple[WarmStart, ...]]:
    """(active optimum, passive c, passive J, the laws' rides, the warm starts)."""
    active = active_optimum(problem)
    say(f"active optimum: {active.status}, {active.iterations} iterations")
    c_p, J_p = passive_optimum(problem)
    say(f"passive optimum: c = {c_p:.1f} N s/m, J = {J_p:.6g}")
    _, passive_states = exact_objective(problem, np.full(problem.n_intervals, c_p))
    starts = [WarmStart("passive-optimal", np.full(problem.n_intervals, c_p), passive_states)]
    rides = []
    for choice in laws:
        r = law_ride(problem, choice)
        rides.append(r)
        starts.append(r.warm)
        say(f"{r.law}: J = {r.J:.6g}, force {'in' if r.in_set else 'outside'} the set")
    return active, c_p, J_p, tuple(rides), tuple(starts)


def _assemble(problem: BoundProblem, prepared: tuple[Any, ...], solved: Sequence[Solve]) -> BoundResult:
    active, c_p, J_p, rides, _ = prepared
    solves = [_with_exact_J(problem, s) for s in solved]
    done = [s for s in solves if s.J_exact is not None]
    best = min(done, key=lambda s: s.J_exact) if done else None  # type: ignore[arg-type, return-value]
    return BoundResult(problem, active, c_p, J_p, rides, tuple(solves),
                       best.J_exact if best is not None else None, best,
                       status="converged" if best is not None else "no_solve_converged")


def _with_exact_J(problem: BoundProblem, s: Solve) -> Solve:
    """``s`` with its schedule's exact J, when it converged (a failed solve gets none)."""
    if not s.converged:
        return s
    return replace(s, J_exact=exact_objective(problem, s.c_N_s_m)[0])


# -- the periodic semi-active limit (harmonic base) ------------------------------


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

    opti.subject_to(Xb - Xa == h / 2 * (_car_rate(params, Xa, Fa, Ra) + _car_rate(params, Xb, Fb, Rb)))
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
