"""An independent reference for the ideal engine: the thesis laws integrated from rest
with scipy's ``solve_ivp``, written apart from ``saq_plant.model`` and sharing no code
with it (only scipy and numpy).

The 4-state quarter car of Eqs. 2.7-2.8 (m1 x1'' = -K1 z - F_d, m2 x2'' = K1 z -
K2 (x2 - x3) + F_d, z = x1 - x2, x3 = A sin wt) under the passive damper and the laws of Table 2.1 (and the groundhook
mirror of type 1, F* = -c x2') with their gains in SI units.  Between events every force is smooth; each factor of the condition
function (x1', z, vr = x1' - x2') is a terminal event, and the integration restarts in
the new stage (a stage is the sign pattern of the factors).  A continuous law (types
1, 3, groundhook, hybrid) locks the masses together at vr = 0 (§2.5) while the holding
force F_h = -(K1 z + m1 v') with v' = K2 (x3 - x2) / (m1 + m2) (Eq. 2.16) lies between
the law's forces just above and just below vr = 0 (for type 1: between 0 and c x1');
the locked system is integrated until F_h reaches either end.  The on-off laws of
Eq. 2.10 (types 2 and 2*) switch their force across x1' = 0, where it does not vanish:
where the flows on both sides push the state into the surface they slide on it, by
Filippov's construction (the convex combination of the two flows that keeps x1' = 0;
leaves where either side's x1'' turns outwards) -- the motion SAQ's engine reports above
11.5 rad/s.  The laws with a continuous force (ADD, SH-ADD, PDD, clipped and active
LQR) take their force from ``tests/reference_valves.py``, written from their papers,
and restart at its kinks.  Periods are
integrated until the state at two successive period boundaries agrees (``tol``,
relative to A and A w -- ``Reference.steady``): what a competent solve_ivp user
would test; the peaks (§3.2: max|x1''|, max|x1 - x2|, max|x2 - x3|) are computed once, on
that final period, from the dense output, sampled and refined by a bounded scalar
minimisation.  ``rtol`` is DOP853's relative tolerance (atol is ``rtol`` times 1e-3
of the state's scale, A and A w); ``benchmarks/bench_sweep.py`` times this reference
against ``saq sweep`` and chooses its rtol for the 1e-6 acceptance test.

A frequency that does not settle within ``max_periods``, or whose period needs more
than ``max_events`` restarts (a chattering orbit), is reported with ``settled = False``
and NaN transmissibilities and the reason, not raised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from reference_valves import VALVE_LAWS, ValveLaw

LAW_FACTORS = {"passive": (), "type1": ("v1", "vr"), "type2star": ("v1", "vr"), "type2": ("v1", "vr"), "type3": ("z", "vr"),
               "type4": ("z", "vr"), "groundhook": ("v2", "vr"), "hybrid": ("v1", "v2", "vr")}
LAW_SIGN = {"type1": 1.0, "type2star": 1.0, "type2": 1.0, "type3": -1.0, "type4": -1.0, "groundhook": -1.0}
CONTINUOUS = {"type1", "type3", "groundhook", "hybrid"}
#: The on-off laws whose force jumps across x1' = 0 (Eq. 2.10): Filippov sliding there.
SLIDES_ON_V1 = {"type2", "type2star"}


#: DOP853's relative tolerance unless told otherwise (the tests' tight default).
DEFAULT_RTOL = 1e-12
#: Restarts (events) one period may take before the frequency is given up: the thesis
#: laws switch a handful of times per period; a sliding on-off law restarts endlessly.
DEFAULT_MAX_EVENTS = 400


#: The law registry's SI gain fields under this reference's names.
GAIN_NAMES = {"c_Ns_m": "c", "c0_Ns_m": "c0", "alpha_k1_N_m": "alpha_k1", "c_on_Ns_m": "c_on",
              "c_off_Ns_m": "c_off", "blend": "blend", "c_max_Ns_m": "c_max", "c_min_Ns_m": "c_min",
              "alpha_rad_s": "alpha", "rho_z": "rho_z", "rho_t": "rho_t", "rho_f": "rho_f"}


def si_gains(law: object) -> dict[str, float]:
    """A registry law's SI gains (``law.gains()``) under this reference's names."""
    return {GAIN_NAMES[k]: v for k, v in law.gains().items()}  # type: ignore[attr-defined]


@dataclass
class Result:
    T_acc: float
    T_susp: float
    T_tire: float
    periods: int
    settled: bool = True
    reason: str = ""
    #: The kinds of motion of the final period's segments ("free", "locked", "sliding").
    kinds: frozenset[str] = frozenset()


class Reference:
    def __init__(self, law: str, gains: dict[str, float], m1: float, m2: float, k1: float, k2: float,
                 omega: float, amp: float, *, rtol: float = DEFAULT_RTOL,
                 max_events: int = DEFAULT_MAX_EVENTS) -> None:
        self.law, self.g = law, gains
        self.m1, self.m2, self.k1, self.k2 = m1, m2, k1, k2
        self.w, self.a = omega, amp
        self.T = 2.0 * math.pi / omega
        self.rtol = rtol
        self.atol = 1e-3 * rtol * amp * np.array([1.0, omega, 1.0, omega])
        self.max_events = max_events
        self.valve = (ValveLaw(law, gains, m1, m2, k1, k2, lambda t: amp * np.sin(omega * t))
                      if law in VALVE_LAWS else None)

    # -- the law ---------------------------------------------------------------------
    def factor(self, name: str, y: np.ndarray) -> float:
        return {"v1": y[1], "v2": y[3], "z": y[0] - y[2], "vr": y[1] - y[3]}[name]

    def factor_values(self, t: float, y: np.ndarray) -> list[float]:
        """The switching factors (for a continuous-force law: its kink functions)."""
        if self.valve is not None:
            return self.valve.kink_functions(t, y)
        return [self.factor(f, y) for f in LAW_FACTORS[self.law]]

    def signs(self, t: float, y: np.ndarray) -> tuple[int, ...]:
        return tuple(1 if v > 0.0 else -1 for v in self.factor_values(t, y))

    def force(self, t, y: np.ndarray, stage: tuple[int, ...]):
        """F_d in the stage whose factors have the signs ``stage`` (vectorised over
        columns of ``y``, ``t`` alike, for the peaks)."""
        if self.valve is not None:
            return self.valve.force(t, y)
        vr = y[1] - y[3]
        if self.law == "passive":
            return self.g["c"] * vr
        if self.law == "hybrid":
            s1, s2, sr = stage
            c, b = self.g["c"], self.g["blend"]
            return (b * c * y[1] if s1 * sr > 0 else 0.0) - ((1.0 - b) * c * y[3] if -s2 * sr > 0 else 0.0)
        p = LAW_SIGN[self.law]
        for s in stage:
            p *= s
        on = p > 0
        if self.law == "type1":
            return self.g["c"] * y[1] if on else 0.0
        if self.law == "groundhook":
            return -self.g["c"] * y[3] if on else 0.0
        if self.law == "type3":
            return -self.g["alpha_k1"] * (y[0] - y[2]) if on else 0.0
        if self.law in ("type2", "type2star"):
            c0 = self.g.get("c0", 0.0)
            return (self.g["c"] + c0) * vr if on else c0 * vr
        return (self.g["c_on"] if on else self.g["c_off"]) * vr  # type4

    # -- dynamics --------------------------------------------------------------------
    def rhs(self, t: float, y: np.ndarray, stage: tuple[int, ...]) -> np.ndarray:
        z = y[0] - y[2]
        x3 = self.a * math.sin(self.w * t)
        f = self.force(t, y, stage)
        return np.array([y[1], (-self.k1 * z - f) / self.m1, y[3],
                         (self.k1 * z - self.k2 * (y[2] - x3) + f) / self.m2])

    def locked_accel(self, t: float, y: np.ndarray) -> float:
        return self.k2 * (self.a * math.sin(self.w * t) - y[2]) / (self.m1 + self.m2)

    def holding(self, t: float, y: np.ndarray) -> float:
        return -(self.k1 * (y[0] - y[2]) + self.m1 * self.locked_accel(t, y))

    def rhs_locked(self, t: float, y: np.ndarray) -> np.ndarray:
        v = self.locked_accel(t, y)
        return np.array([y[1], v, y[3], v])

    def side_forces(self, t: float, y: np.ndarray) -> tuple[float, float]:
        """The forces just above and just below vr = 0 (the other factors' signs as at y)."""
        base = self.signs(t, y)[:-1]  # vr is the last factor of every continuous law here
        return self.force(t, y, base + (1,)), self.force(t, y, base + (-1,))

    def lock_holds(self, t: float, y: np.ndarray) -> bool:
        h = self.holding(t, y)
        fp, fm = self.side_forces(t, y)
        return min(fp, fm) <= h <= max(fp, fm)

    # -- Filippov sliding on x1' = 0 (types 2 and 2*) -----------------------------------
    def side_stages(self, y: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
        """The stages on the x1' > 0 and the x1' < 0 side (factors (x1', vr))."""
        s_vr = 1 if y[1] - y[3] > 0.0 else -1
        return (1, s_vr), (-1, s_vr)

    def side_accels(self, t: float, y: np.ndarray) -> tuple[float, float]:
        """x1'' under the flow of either side of x1' = 0."""
        plus, minus = self.side_stages(y)
        return float(self.rhs(t, y, plus)[1]), float(self.rhs(t, y, minus)[1])

    def rhs_sliding(self, t: float, y: np.ndarray) -> np.ndarray:
        """Filippov's flow on x1' = 0: lam f+ + (1 - lam) f- with lam chosen so that
        x1'' = 0 (both flows differ in the damper force only)."""
        plus, minus = self.side_stages(y)
        a_plus, a_minus = self.side_accels(t, y)
        lam = a_minus / (a_minus - a_plus)
        f = lam * self.force(t, y, plus) + (1.0 - lam) * self.force(t, y, minus)
        x3 = self.a * math.sin(self.w * t)
        return np.array([0.0, 0.0, y[3], (self.k1 * (y[0] - y[2]) - self.k2 * (y[2] - x3) + f) / self.m2])

    def slides(self, t: float, y: np.ndarray) -> bool:
        """Both sides' flows push into x1' = 0."""
        a_plus, a_minus = self.side_accels(t, y)
        return a_plus < 0.0 < a_minus

    # -- one period --------------------------------------------------------------------
    def period(self, t0: float, y0: np.ndarray, state: tuple[str, tuple[int, ...]]) -> tuple[np.ndarray, tuple, list]:
        t, y, (kind, on) = t0, y0.copy(), state
        t_end = t0 + self.T
        segs = []
        opts = dict(method="DOP853", rtol=self.rtol, atol=self.atol, dense_output=True)
        while t < t_end - 1e-15:
            if len(segs) >= self.max_events:
                raise _TooManyEvents(f"more than {self.max_events} restarts in one period at t = {t:.6g} s")
            if kind == "locked":
                def ev_plus(tt, yy):
                    return self.holding(tt, yy) - self.side_forces(tt, yy)[0]

                def ev_minus(tt, yy):
                    return self.holding(tt, yy) - self.side_forces(tt, yy)[1]

                for e in (ev_plus, ev_minus):
                    e.terminal = True
                sol = solve_ivp(self.rhs_locked, (t, t_end), y, events=(ev_plus, ev_minus), **opts)
            elif kind == "sliding":
                evs = [lambda tt, yy: self.side_accels(tt, yy)[0], lambda tt, yy: self.side_accels(tt, yy)[1],
                       lambda tt, yy: yy[1] - yy[3]]  # either side turns outwards; vr changes the stages
                for e in evs:
                    e.terminal = True
                sol = solve_ivp(self.rhs_sliding, (t, t_end), y, events=evs, **opts)
            else:
                evs = []
                for k in range(len(self.factor_values(t, y))):
                    def ev(tt, yy, k=k):
                        return self.factor_values(tt, yy)[k]

                    ev.terminal = True
                    evs.append(ev)
                sol = solve_ivp(lambda tt, yy: self.rhs(tt, yy, on), (t, t_end), y, events=evs, **opts)
            segs.append((kind, on, sol.sol, t, sol.t[-1]))
            t_new, y_new = sol.t[-1], sol.y[:, -1].copy()
            if sol.status == 1 and t_new < t_end:
                if t_new - t < 1e-13 and kind == "free":
                    # re-triggered at the start: step over the surface with the old stage
                    sol = solve_ivp(lambda tt, yy: self.rhs(tt, yy, on), (t, min(t + 1e-9, t_end)), y, **opts)
                    t_new, y_new = sol.t[-1], sol.y[:, -1].copy()
                kind, on = self.after_event(t_new, y_new, kind, on, sol)
                if kind == "locked":
                    y_new[3] = y_new[1]  # exactly together
                elif kind == "sliding":
                    y_new[1] = 0.0  # exactly on the surface
            t, y = t_new, y_new
        return y, (kind, on), segs

    def after_event(self, t: float, y: np.ndarray, kind: str, stage: tuple[int, ...],
                    sol) -> tuple[str, tuple[int, ...]]:
        if kind == "locked":
            return "free", self.stage_just_after(t, y)
        if kind == "sliding":
            fired = [len(e) > 0 for e in sol.t_events]
            if fired[2]:  # vr = 0 on the surface: the side stages change, the sliding goes on
                return ("sliding", stage) if self.slides(t, y) else ("free", self.stage_just_after(t, y))
            plus, minus = self.side_stages(y)
            return "free", plus if fired[0] else minus  # leaves to the side whose flow turned outwards
        vr = y[1] - y[3]
        if self.law in CONTINUOUS and abs(vr) < 1e-10 * max(1.0, abs(y[1])) and self.lock_holds(t, y):
            return "locked", stage
        if self.law in SLIDES_ON_V1 and abs(y[1]) < 1e-10 * self.a * self.w and self.slides(t, y):
            return "sliding", stage
        return "free", self.stage_just_after(t, y)

    def stage_just_after(self, t: float, y: np.ndarray) -> tuple[int, ...]:
        """The stage an instant after ``t``: a stage whose own flow keeps it (factors at
        zero move with their rate)."""
        h = 1e-9 * self.T
        if self.valve is not None:  # the force does not depend on the stage
            return self.signs(t + h, y + h * self.rhs(t, y, ()))
        n = len(LAW_FACTORS[self.law])
        stages = [()]
        for _ in range(n):
            stages = [st + (s,) for st in stages for s in (1, -1)]
        for stage in [self.signs(t, y)] + stages:
            if self.signs(t + h, y + h * self.rhs(t, y, stage)) == stage:
                return stage
        return self.signs(t + h, y + h * self.rhs(t, y, self.signs(t, y)))

    # -- steady state ------------------------------------------------------------------
    def peaks(self, segs: list) -> np.ndarray:
        """max|x1''|, max|x1 - x2|, max|x2 - x3| over the period's segments: each
        segment's dense output sampled at 200 points (vectorised: the forces are linear in
        the state within a stage), the largest sample refined by a bounded scalar
        minimisation between its neighbours (scipy's ``minimize_scalar``)."""
        best = np.zeros(3)
        for kind, on, dense, ta, tb in segs:
            if tb <= ta:
                continue

            def quantities(tt: np.ndarray | float, kind: str = kind, on: tuple = on, dense=dense) -> np.ndarray:
                yy = dense(tt)
                x3 = self.a * np.sin(self.w * np.asarray(tt))
                if kind == "locked":
                    acc = self.k2 * (x3 - yy[2]) / (self.m1 + self.m2)
                elif kind == "sliding":
                    acc = 0.0 * x3  # x1' held at 0
                else:
                    acc = (-self.k1 * (yy[0] - yy[2]) - self.force(tt, yy, on)) / self.m1
                return np.array([np.abs(acc), np.abs(yy[0] - yy[2]), np.abs(yy[2] - x3)])

            ts = np.linspace(ta, tb, 200)
            vals = quantities(ts)  # (3, 200)
            for q in range(3):
                i = int(np.argmax(vals[q]))
                lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
                v = float(vals[q, i])
                if hi > lo:
                    r = minimize_scalar(lambda tt, q=q: -float(quantities(tt)[q]), bounds=(lo, hi),
                                        method="bounded", options={"xatol": 1e-13 * self.T})
                    v = max(v, -float(r.fun))
                best[q] = max(best[q], v)
        return best

    def steady(self, tol: float = 1e-9, max_periods: int = 3000) -> Result:
        """Periods from rest until two successive period-boundary states agree:
        max|y_k - y_{k-1}| / (A, A w, A, A w) <= ``tol`` (each component against its own
        scale: at 150 rad/s the body's displacement is a thousandth of the wheel's
        velocity).  On a slow transient the remaining distance to the orbit is a multiple
        of that step (1 / (1 - rho) for a per-period decay rho), so ``tol`` must be below
        the accuracy wanted (``benchmarks/bench_sweep.py`` prints the agreement).  Then
        the peaks of that last period, once."""
        y = np.zeros(4)
        state = ("free", self.stage_just_after(0.0, y))
        nan = math.nan
        scale = np.array([self.a, self.a * self.w, self.a, self.a * self.w])  # each component's own size
        for k in range(1, max_periods + 1):
            try:
                y_new, state, segs = self.period((k - 1) * self.T, y, state)
            except _TooManyEvents as exc:
                return Result(nan, nan, nan, k, settled=False, reason=str(exc))
            if k > 1 and float(np.max(np.abs(y_new - y) / scale)) <= tol:
                p = self.peaks(segs) / (self.a * self.w)
                return Result(float(p[0]), float(p[1]), float(p[2]), k, kinds=frozenset(sg[0] for sg in segs))
            y = y_new
        return Result(nan, nan, nan, max_periods, settled=False,
                      reason=f"no steady state in {max_periods} periods (tol {tol:g})")


class _TooManyEvents(Exception):
    """One period needed more restarts than ``Reference.max_events``."""
