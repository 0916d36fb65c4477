"""An independent reference for guide friction (stick-slip) and the Table A.4 bilinear
dampers: the quarter car integrated from rest with scipy's ``solve_ivp`` (DOP853), event
driven, written apart from ``saq_plant`` / ``saq_controller`` and sharing no code with
them or with ``tests/reference_ivp.py`` (only numpy and scipy).

Model (Rengarajan 1991, Eqs. 2.7-2.8 with the guide friction of Eqs. 5.1-5.4): state
y = (x1, x1', x2, x2'), base x3 = A sin wt, z = x1 - x2, vr = x1' - x2',

    m1 x1'' = N1 - f1,   N1 = -K1 z - F_d,
    m2 x2'' = N2 - f2,   N2 =  K1 z - K2 (x2 - x3) + F_d.

Guide friction (Eqs. 5.3-5.4): F_f/2 on each mass against its own absolute velocity.
Each x_i' = 0 is a stick surface (the thesis' viscous band of Eq. 5.1 replaced by exact
Coulomb stick-slip; Eq. 5.2 is its breakaway condition): a slipping mass has
f_i = (F_f/2) sgn(x_i') and an event at x_i' = 0, where it sticks if the holding force
|N_i| <= F_f/2, else slips on in the direction of N_i; a stuck mass has x_i' = 0 and
x_i'' = 0 (f_i = N_i) with events at N_i = +-F_f/2 (breakaway).  Both may be stuck at
once (then vr = 0 and F_d = 0).

Damper F_d(vr): passive, or type 4 on-off (Table 2.1, Eq. 2.12: the "on" characteristic
where z vr < 0, else "off"; with Table A.4 dampers on = firm, off = soft), each either
linear (F = c vr) or bilinear: F = c1 v up to the break vb and c1 vb + c2 (v - vb) beyond,
in extension (vr > 0) with the extension values, mirrored in compression (vr < 0) with
the compression values; capacity scaling multiplies every force.  Table A.4 (Appendix 1,
"Experimentally evaluated damping values for Nissan 300ZX Adjustable Rear Shock
Absorber") is typed below from the thesis text, not imported: its section headings
(COMPRESSION / EXTENSION) are taken as right and its coefficient symbols (C_e printed in
the compression rows, C_c in the extension rows) as the misprint -- the same reading as
SAQ's ``dampers.py`` docstring, numbers typed independently.

Events: each kink of F_d (vr = 0 and vr = +-vb of every characteristic in use), the
type-4 factor z = 0 (vr = 0 is a kink already), and the friction events above.  Between
events every force is affine in the state and sin wt (each piece is integrated as its own
smooth ODE, extended past its kink until the event), so DOP853 at rtol 1e-12 is
accurate; at an event the integration restarts in the mode (s1, s2, region, zs):
s_i = +1 / -1 slipping, 0 stuck; region the kink interval of vr; zs = sgn z.  The side a
surface is left on is decided from the flow (``decide``, ``probe``).
Steady state: periods from rest until two successive period-boundary states agree
within ``tol`` relative to (A, A w, A, A w); then the peaks of §3.2 (max|x1''|,
max|x1 - x2|, max|x2 - x3|, each divided by A w) on that last period from the dense
output, sampled and refined by a bounded scalar minimisation.  A frequency that does not
settle, or needs more than ``max_events`` restarts in one period, is returned with
``settled = False``, NaN transmissibilities and a reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

#: Table A.4 as printed (m/s, N s/m), typed from the thesis text:
#: setting -> (EXTENSION c1 (v < vb), c2 (v > vb), vb, COMPRESSION c1, c2, vb).
TABLE_A4: dict[str, tuple[float, float, float, float, float, float]] = {
    "soft": (1666.0, 1666.0, 0.15, 1250.0, 1578.0, 0.235),
    "normal": (3000.0, 1428.0, 0.180, 2400.0, 1818.0, 0.160),
    "firm": (3000.0, 1428.0, 0.16, 2500.00, 1107.0, 0.20),
}

DEFAULT_RTOL = 1e-12
DEFAULT_MAX_EVENTS = 400
Mode = tuple[int, int, int, int]  # (s1, s2, region, zs)
Arr = float | np.ndarray  # a scalar, or samples (peaks: vectorised over time)


@dataclass(frozen=True)
class Characteristic:
    """F(v) = c1 v for 0 <= v <= vb, c1 vb + c2 (v - vb) beyond; compression mirrored."""

    ext_c1: float
    ext_c2: float
    ext_vb: float
    comp_c1: float
    comp_c2: float
    comp_vb: float

    def kinks(self) -> tuple[float, ...]:
        return tuple(b for b in (-self.comp_vb, 0.0, self.ext_vb) if math.isfinite(b))

    def piece_at(self, v: float) -> tuple[float, float]:
        """(slope, intercept) of the affine piece holding velocity ``v``."""
        if v >= 0.0:
            if v <= self.ext_vb:
                return self.ext_c1, 0.0
            return self.ext_c2, (self.ext_c1 - self.ext_c2) * self.ext_vb
        if v >= -self.comp_vb:
            return self.comp_c1, 0.0
        return self.comp_c2, -(self.comp_c1 - self.comp_c2) * self.comp_vb

    def force(self, v: float) -> float:
        s, b = self.piece_at(v)
        return s * v + b


def linear(c: float) -> Characteristic:
    return Characteristic(c, c, math.inf, c, c, math.inf)


def table_a4(setting: str, capacity: float = 1.0) -> Characteristic:
    """Table A.4's ``setting`` with every force multiplied by ``capacity``."""
    e1, e2, eb, c1, c2, cb = TABLE_A4[setting]
    k = capacity
    return Characteristic(k * e1, k * e2, eb, k * c1, k * c2, cb)


@dataclass
class Result:
    T_acc: float
    T_susp: float
    T_tire: float
    periods: int
    settled: bool = True
    reason: str = ""
    stuck_s: tuple[float, float] = (0.0, 0.0)  # time each mass is stuck in the last period
    stuck_segments: tuple[int, int] = (0, 0)  # segments of the last period with each mass stuck
    both_stuck_s: float = 0.0  # time both masses are stuck at once in the last period
    restarts: int = 0  # segments in the last period
    start: tuple[np.ndarray, Mode] | None = None  # state and mode at the last period's start


class _TooManyEvents(Exception):
    pass


class FrictionReference:
    """``law``: "passive" (``on`` used throughout) or "type4" (``on`` where z vr < 0,
    else ``off``).  ``friction``: total guide friction F_f (N), F_f/2 on each mass."""

    def __init__(self, law: str, on: Characteristic, off: Characteristic | None, m1: float, m2: float,
                 k1: float, k2: float, friction: float, omega: float, amp: float, *,
                 rtol: float = DEFAULT_RTOL, max_events: int = DEFAULT_MAX_EVENTS) -> None:
        if law not in ("passive", "type4"):
            raise ValueError(f"law: passive or type4 (got {law!r})")
        self.type4 = law == "type4"
        self.chars = (on, off if (self.type4 and off is not None) else on)  # (on, off)
        self.m = (m1, m2)
        self.k1, self.k2 = k1, k2
        self.half = 0.5 * friction
        self.w, self.a = omega, amp
        self.T = 2.0 * math.pi / omega
        self.rtol = rtol
        self.atol = rtol * amp * np.array([1.0, omega, 1.0, omega])
        self.max_events = max_events
        self.breaks = tuple(sorted(set(self.chars[0].kinks()) | set(self.chars[1].kinks())))
        reps = [self._rep(r) for r in range(len(self.breaks) + 1)]
        self.pieces = [[ch.piece_at(v) for v in reps] for ch in self.chars]  # [char][region]
        self.zero_region = self.breaks.index(0.0) + 1  # the region just above vr = 0
        self._affine: dict[Mode, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _rep(self, r: int) -> float:
        b = self.breaks
        if r == 0:
            return b[0] - 1.0
        if r == len(b):
            return b[-1] + 1.0
        return 0.5 * (b[r - 1] + b[r])

    def region_of(self, vr: float) -> int:
        return sum(1 for b in self.breaks if vr > b)

    # -- forces ------------------------------------------------------------------------
    def damper(self, vr: Arr, region: int, zs: int) -> Arr:
        """F_d on the affine piece ``region`` of the characteristic the stage selects."""
        vsign = 1 if region >= self.zero_region else -1
        use_on = (not self.type4) or zs * vsign < 0
        slope, icpt = self.pieces[0 if use_on else 1][region]
        return slope * vr + icpt

    def nets(self, t: Arr, y: np.ndarray, region: int, zs: int) -> tuple[Arr, Arr]:
        """(N1, N2): the forces on each mass other than guide friction."""
        z, vr = y[0] - y[2], y[1] - y[3]
        fd = self.damper(vr, region, zs)
        x3 = self.a * np.sin(self.w * np.asarray(t))
        return -self.k1 * z - fd, self.k1 * z - self.k2 * (y[2] - x3) + fd

    def accels(self, t: Arr, y: np.ndarray, mode: Mode) -> tuple[Arr, Arr]:
        s1, s2, region, zs = mode
        n1, n2 = self.nets(t, y, region, zs)
        a1 = 0.0 * n1 if s1 == 0 else (n1 - s1 * self.half) / self.m[0]
        a2 = 0.0 * n2 if s2 == 0 else (n2 - s2 * self.half) / self.m[1]
        return a1, a2

    def affine(self, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, u, c) with y' = M y + u sin(wt) + c in ``mode``, read off ``accels`` (which
        is affine in y and sin(wt)) once per mode."""
        if mode not in self._affine:
            z4 = np.zeros(4)
            c = np.array(self.accels(0.0, z4, mode))
            u = np.array(self.accels(0.25 * self.T, z4, mode)) - c
            M = np.zeros((4, 4))
            for j in range(4):
                e = np.zeros(4)
                e[j] = 1.0
                M[[1, 3], j] = np.array(self.accels(0.0, e, mode)) - c
            M[0, 1], M[2, 3] = float(mode[0] != 0), float(mode[1] != 0)
            self._affine[mode] = (M, np.array([0.0, u[0], 0.0, u[1]]), np.array([0.0, c[0], 0.0, c[1]]))
        return self._affine[mode]

    def rhs(self, mode: Mode) -> Callable[[float, np.ndarray], np.ndarray]:
        """y' in ``mode`` as a plain-float function (the integrator's hot loop)."""
        M, u, c = self.affine(mode)
        (a0, a1, a2, a3), (b0, b1, b2, b3) = M[1].tolist(), M[3].tolist()
        p1, p3, u1, u3, c1, c3 = float(M[0, 1]), float(M[2, 3]), float(u[1]), float(u[3]), float(c[1]), float(c[3])
        w, sin, array = self.w, math.sin, np.array

        def f(t: float, y: np.ndarray) -> np.ndarray:
            y0, y1, y2, y3 = y.tolist()
            s = sin(w * t)
            return array([p1 * y1, a0 * y0 + a1 * y1 + a2 * y2 + a3 * y3 + u1 * s + c1,
                          p3 * y3, b0 * y0 + b1 * y1 + b2 * y2 + b3 * y3 + u3 * s + c3])

        return f

    # -- events ------------------------------------------------------------------------
    def events(self, mode: Mode) -> list[Callable[[float, np.ndarray], float]]:
        s1, s2, region, zs = mode
        evs: list[Callable[[float, np.ndarray], float]] = []

        def add(name: str, g: Callable[[float, np.ndarray], float], direction: float) -> None:
            g.terminal, g.direction, g.name = True, direction, name  # type: ignore[attr-defined]
            evs.append(g)

        for i, s in enumerate((s1, s2)):
            if self.half == 0.0:
                continue  # frictionless: no stick surface
            if s != 0:
                add(f"v{i}", lambda t, y, i=i: y[2 * i + 1], -float(s))
            else:
                add(f"b{i}", lambda t, y, i=i: self.nets(t, y, region, zs)[i] - self.half, 1.0)
                add(f"b{i}", lambda t, y, i=i: self.nets(t, y, region, zs)[i] + self.half, -1.0)
        if s1 == 0 and s2 == 0:
            return evs  # vr = 0, z constant: no damper event
        if region > 0:
            lo = self.breaks[region - 1]
            add(f"k{region - 1}", lambda t, y: y[1] - y[3] - lo, -1.0)
        if region < len(self.breaks):
            hi = self.breaks[region]
            add(f"k{region}", lambda t, y: y[1] - y[3] - hi, 1.0)
        if self.type4:
            add("z", lambda t, y: y[0] - y[2], -float(zs))
        return evs

    def probe(self, t: float, y: np.ndarray, mode: Mode) -> np.ndarray:
        """The state a short time h = 1e-5 T later along ``mode``'s flow, by its Taylor
        series to third order (exact derivatives of the affine system): decides the side
        of a surface the state sits on when its first derivatives across it vanish (a mass
        breaking away starts with zero acceleration)."""
        M, u, c = self.affine(mode)
        wt, h = self.w * t, 1e-5 * self.T
        d1 = M @ y + u * math.sin(wt) + c
        d2 = M @ d1 + u * self.w * math.cos(wt)
        d3 = M @ d2 - u * self.w ** 2 * math.sin(wt)
        return y + h * d1 + h * h / 2.0 * d2 + h ** 3 / 6.0 * d3

    def decide(self, t: float, y: np.ndarray, mode: Mode, fired: set[str]) -> tuple[Mode, np.ndarray]:
        """The mode an instant after ``t`` (events ``fired`` at ``t``), and ``y`` with the
        velocity of every mass at zero set exactly to 0.  Masses first (the holding force
        N_i is continuous in vr; under type 4 it jumps at z = 0 only where vr != 0, and
        there z' = vr decides the new side), then the damper stage by ``probe``."""
        y = y.copy()
        s = [mode[0], mode[1]]
        zs = mode[3]
        z, vr = y[0] - y[2], y[1] - y[3]
        at_z = self.type4 and ("z" in fired or abs(z) <= 1e-12 * self.a)
        if at_z and vr != 0.0:
            zs = 1 if vr > 0.0 else -1
        elif z != 0.0:
            zs = 1 if z > 0.0 else -1
        region = self.region_of(vr)
        nets = self.nets(t, y, region, zs)  # F_d is continuous in vr: any adjacent piece
        for i in (0, 1):
            if self.half == 0.0 or (s[i] != 0 and f"v{i}" not in fired):
                continue
            y[2 * i + 1] = 0.0
            n = float(nets[i])
            if f"b{i}" not in fired and abs(n) <= self.half:
                s[i] = 0
            else:
                s[i] = 1 if n > 0.0 else -1
        vr = y[1] - y[3]
        region = self.region_of(vr)
        scale = self.a * self.w
        at_kink = any(f"k{j}" in fired or abs(vr - b) <= 1e-12 * max(abs(b), scale)
                      for j, b in enumerate(self.breaks))
        if at_kink or at_z:
            yp = self.probe(t, y, (s[0], s[1], region, zs))
            if at_kink:
                region = self.region_of(yp[1] - yp[3])
            if at_z and yp[0] != yp[2]:
                zs = 1 if yp[0] > yp[2] else -1
        if s[0] == 0 and s[1] == 0 and region not in (self.zero_region - 1, self.zero_region):
            region = self.zero_region  # vr = 0: a piece through the origin
        return (s[0], s[1], region, zs), y

    # -- one period --------------------------------------------------------------------
    def period(self, t0: float, y0: np.ndarray, mode: Mode, dense: bool = False) -> tuple[np.ndarray, Mode, list]:
        t, y = t0, y0.copy()
        t_end = t0 + self.T
        segs: list = []
        while t < t_end - 1e-13 * self.T:
            if len(segs) >= self.max_events:
                raise _TooManyEvents(f"more than {self.max_events} restarts in one period at t = {t:.6g} s")
            evs = self.events(mode)
            sol = solve_ivp(self.rhs(mode), (t, t_end), y, method="DOP853",
                            rtol=self.rtol, atol=self.atol, dense_output=dense, events=evs)
            if sol.status < 0:
                raise _TooManyEvents(f"solve_ivp failed at t = {t:.6g} s: {sol.message}")
            t_new, y_new = float(sol.t[-1]), sol.y[:, -1].copy()
            segs.append((mode, sol.sol, t, t_new))
            if sol.status == 1:
                fired = {evs[k].name for k, te in enumerate(sol.t_events)  # type: ignore[attr-defined]
                         if len(te) and abs(te[0] - t_new) <= 1e-12 * self.T}
                mode, y_new = self.decide(t_new, y_new, mode, fired)
            t, y = t_new, y_new
        return y, mode, segs

    # -- steady state ------------------------------------------------------------------
    def peaks(self, segs: list) -> np.ndarray:
        """max|x1''|, max|x1 - x2|, max|x2 - x3| over the segments: 200 samples of each
        segment's dense output (ends included: one-sided limits at every switch), the
        largest refined by a bounded scalar minimisation between its neighbours."""
        best = np.zeros(3)
        for mode, dense, ta, tb in segs:
            if tb <= ta:
                continue

            def q(tt: Arr, mode: Mode = mode, dense: Callable = dense) -> np.ndarray:
                yy = dense(tt)
                x3 = self.a * np.sin(self.w * np.asarray(tt))
                a1 = self.accels(tt, yy, mode)[0]
                return np.array([np.abs(a1), np.abs(yy[0] - yy[2]), np.abs(yy[2] - x3)])

            ts = np.linspace(ta, tb, 200)
            vals = q(ts)
            for k in range(3):
                i = int(np.argmax(vals[k]))
                v = float(vals[k, i])
                lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
                if hi > lo:
                    r = minimize_scalar(lambda tt, k=k: -float(q(tt)[k]), bounds=(lo, hi), method="bounded",
                                        options={"xatol": 1e-13 * self.T})
                    v = max(v, -float(r.fun))
                best[k] = max(best[k], v)
        return best

    def steady(self, tol: float = 1e-12, max_periods: int = 2000) -> Result:
        """Periods from rest until max|y_k - y_{k-1}| / (A, A w, A, A w) <= ``tol``, then
        the peaks of that last period.  Dense output is kept only for a period predicted
        to be the last (the second, or where the last two differences extrapolate below
        ``tol``); a last period without it is integrated again with it (the same steps)."""
        y = np.zeros(4)
        mode, y = self.decide(0.0, y, (1, 1, self.zero_region, 1), {"v0", "v1"})
        scale = np.array([self.a, self.a * self.w, self.a, self.a * self.w])
        nan = math.nan
        diffs = [math.inf, math.inf]
        for k in range(1, max_periods + 1):
            predicted = diffs[-1] * min(1.0, diffs[-1] / diffs[-2]) if diffs[-2] > 0.0 else 0.0
            dense = k == 2 or predicted <= tol
            try:
                y_new, mode_new, segs = self.period((k - 1) * self.T, y, mode, dense)
                diffs.append(float(np.max(np.abs(y_new - y) / scale)))
                done = k > 1 and diffs[-1] <= tol
                if done and not dense:
                    segs = self.period((k - 1) * self.T, y, mode, dense=True)[2]
            except _TooManyEvents as exc:
                return Result(nan, nan, nan, k, settled=False, reason=str(exc))
            if done:
                p = self.peaks(segs) / (self.a * self.w)
                stuck = [[sg for sg in segs if sg[0][i] == 0 and sg[3] > sg[2]] for i in (0, 1)]
                return Result(float(p[0]), float(p[1]), float(p[2]), k,
                              stuck_s=(sum(sg[3] - sg[2] for sg in stuck[0]), sum(sg[3] - sg[2] for sg in stuck[1])),
                              stuck_segments=(len(stuck[0]), len(stuck[1])), restarts=len(segs),
                              both_stuck_s=sum(sg[3] - sg[2] for sg in stuck[0] if sg[0][1] == 0),
                              start=(y.copy(), mode))
            y, mode = y_new, mode_new
        return Result(nan, nan, nan, max_periods, settled=False,
                      reason=f"no steady state in {max_periods} periods (tol {tol:g})")
