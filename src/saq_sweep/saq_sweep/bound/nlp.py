"""The semi-active bound on a road: the transcription, IPOPT, warm starts from every law,
the bracket and the grid check (the problem and its exact model: ``saq_sweep.bound.problem``).

The semi-active set is a viscous range: ``F = c(t) vr`` with ``c`` in ``[c_min, c_max]``
(every such force is dissipative, ``F vr >= 0``).  The transcription: trapezoidal
collocation on the road's samples, ``substeps`` intervals each, ``c`` constant per
interval -- a smooth NLP (the force ``F`` as the variable with ``F vr >= 0`` instead is a
degenerate complementarity problem: IPOPT needed ten times the iterations for a worse
point on the same road).  It is nonconvex: what IPOPT returns is a feasible point, so
it is started from the best passive damper and from every law's own ride, and the best
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from saq_plant.model.params import QuarterCarParams
from saq_plant.model.road import ride
from saq_sweep.analysis.ride import wk_state_space
from saq_sweep.bound.problem import BoundError, BoundProblem, exact_objective, objective_of_ride, passive_optimum

__all__ = ["IPOPT_OPTIONS", "IPOPT_TOL", "IPOPT_MAX_ITER", "WarmStart", "Solve", "LawRide", "GridCheck", "GRID_TOL",
           "BoundResult", "car_rate", "solve_nlp", "solve_semi_active", "active_optimum", "law_ride", "bound_on_road",
           "bounds_on_roads", "solve_start", "check_grid", "BoundError"]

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


# -- the transcription -----------------------------------------------------------


def car_rate(params: QuarterCarParams, x: Any, force: Any, base_rate: Any) -> Any:
    """x' of the module docstring's car for CasADi columns of states ``x`` (4 x n), the
    damper force and x3' per column: the one home of the transcriptions' dynamics."""
    import casadi as ca

    m1, m2, k1, k2 = params.m1_kg, params.m2_kg, params.k1_N_m, params.k2_N_m
    return ca.vertcat(x[2, :] - x[3, :], x[3, :] - base_rate, (-k1 * x[0, :] - force) / m1,
                      (k1 * x[0, :] + force - k2 * x[1, :]) / m2)


def solve_nlp(problem: BoundProblem, warm: WarmStart, *, semi_active: bool, x0: np.ndarray | None = None) -> Solve:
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
        Aw, Bw, Cw, _ = (ca.DM(m) for m in wk_state_space())

        def rate(x: Any, f: Any) -> Any:
            return ca.vertcat(car_rate(p, x[:4, :], f, R), Aw @ x[4:, :] + Bw @ body_acceleration(x, f))

        def weighted(x: Any, f: Any) -> Any:
            return Cw @ x[4:, :]
    else:
        def rate(x: Any, f: Any) -> Any:
            return car_rate(p, x, f, R)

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
    return solve_nlp(problem, warm, semi_active=True)


def active_optimum(problem: BoundProblem) -> Solve:
    """The same objective with the force free (the active optimum: a convex QP)."""
    return solve_nlp(problem, WarmStart("active", np.zeros(problem.n_intervals)), semi_active=False)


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
    schedule = np.repeat(per_sample, problem.substeps)
    if problem.wk:  # the filter's states too: those of the clipped schedule's own ride
        states = exact_objective(problem, schedule)[1]
    else:
        states = np.column_stack([h.z_m, h.tire_m, h.x1dot_m_s, h.x2dot_m_s])
        if problem.substeps > 1:  # states at the substep ends: linear between samples (a start, not a solution)
            t_s = np.arange(len(states)) * problem.sample_s
            t_i = np.arange(problem.n_intervals + 1) * problem.h_s
            states = np.column_stack([np.interp(t_i, t_s, states[:, j]) for j in range(4)])
    warm = WarmStart(choice.name, schedule, states)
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
