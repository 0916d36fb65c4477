"""Periodic steady state under harmonic base input and the transmissibility sweep.

**Start.** For each excitation frequency w the quarter car starts from rest, x = x' = 0
at t = 0 with x3 = A sin wt, as the thesis' simulations (Ch. 3) and a shaker rig
(Ch. 4) do (``start="rest"``, the default; ``"passive"`` or four numbers give other
starts: a stepped sine's previous state, ``--probe``).  It is integrated period by
period (``saq_plant.model.engine``) until the response repeats: the relative change of
the three peaks max|x1''|, max|x1 - x2|, max|x2 - x3| is below ``tol`` (1e-6) and the
state at the period boundaries repeats -- after one period, or after m <= 8 periods
(a **subharmonic** of order m, ``period_multiple``; its maxima are taken over the m
periods, and every proper divisor d of m must leave a lag-d difference above 100 tol).

**Finding the orbit.** Newton shooting on the m-period map (its exact Jacobian, with
saltation matrices, comes from the engine) may only *accelerate* the from-rest
transient towards the orbit it is heading to (``_Trajectory.accelerate``): from the
trajectory's current state y_k it finds an m-periodic orbit z, which is accepted only
if its Floquet multipliers lie inside the unit circle (``floquet_radius`` < 1), y_k lies
within 50 % of it, and the trajectory integrated on for 3 more blocks of m periods
follows the linearisation about z (|e_j - J^j e_0| <= 0.05 |e_0|, e_j = y_{k+jm} - z).
Otherwise the plain integration carries on (attempts at growing intervals, and
whenever the plain test passes -- a slow transient still moves while two periods agree
within tol, so the orbit is then polished by Newton).  The accepted orbit must pass the
plain test itself: two blocks integrated from z one after the other.  For all six
thesis laws on ``chalasani`` at 40 log-spaced frequencies of 1-150 rad/s this equals
long plain integration from rest within 1e-6 (``tests/test_from_rest.py``,
``benchmarks/check_from_rest.py``).

Transmissibilities are those of §3.2 / Fig. 3.2 (ratios to the input velocity A w):

    T_acc = max|x1''| / (A w),   T_susp = max|x1 - x2| / (A w),   T_tire = max|x2 - x3| / (A w)

with maxima of the continuous response (local extrema refined on the exact solution,
one-sided limits at switching instants included), not of samples
(``saq_plant.model.peaks.continuous_peaks``).

A run that does not settle reports its status instead of numbers:
``not_converged`` (bounded, periods still differ after ``max_periods``),
``diverged`` (the response grows without bound or becomes non-finite), or
``chattering`` (more switchings per period than the engine allows -- Zeno).  An on-off
law whose Filippov solution slides on a switching surface (type 2 on x1' = 0) is
``converged``: the numbers are the limit of infinitely fast switching, and
``sliding_fraction`` / ``sliding_surface`` say how much of the period it slides, where.

**Sweeps** (:func:`sweep_iter`): every frequency from rest, or a stepped sine
(``up``/``down``: each frequency starts from the previous one's final state, as a rig
steps its shaker); ``--probe N`` adds N deterministic starts per frequency
(:func:`probe_states`) and lists the distinct stable orbits found
(:func:`distinct_orbits`).
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .engine import (
    C, NSTATE, ONE, S, V1, X1, X2,
    ChatteringError, PeriodResult, QuarterCarSystem, Segment, Simulator,
)
from .params import QuarterCarParams
from .peaks import continuous_peaks, sample_peaks

__all__ = [
    "STATUSES",
    "SteadyState",
    "TimeHistory",
    "steady_state",
    "sweep",
    "Transmissibility",
    "log_omegas",
    "passive_guess",
    "rest_state",
    "start_state",
    "probe_states",
    "Orbit",
    "distinct_orbits",
    "same_orbit",
    "START_NAMES",
    "SWEEP_STARTS",
    "sweep_order",
    "sweep_iter",
    "carried_start",
    "with_probes",
    "MAX_MULTIPLE",
]

STATUSES = ("converged", "not_converged", "diverged", "chattering")
#: Excitation periods a frequency gets before it is ``not_converged`` (ideal engine;
#: the graph's windows default to the same, ``saq_sweep.windows.WindowCriteria``).
DEFAULT_MAX_PERIODS = 400


@dataclass(frozen=True)
class TimeHistory:
    """One steady-state period (Figs. 3.3-3.5); every array has the length of ``t_s``."""

    omega_rad_s: float
    t_s: np.ndarray
    x1_m: np.ndarray
    x2_m: np.ndarray
    x3_m: np.ndarray
    x1dot_m_s: np.ndarray
    x2dot_m_s: np.ndarray
    x1ddot_m_s2: np.ndarray
    z_m: np.ndarray  # x1 - x2
    vr_m_s: np.ndarray  # x1' - x2'
    phi: np.ndarray  # condition function, Table 2.1
    fd_N: np.ndarray  # damper force F_d
    fd_ref_N: np.ndarray  # active reference force F_d* (the law's "on" force)
    rf_N: np.ndarray  # resultant of inertia and spring force on m1: m1 x1'' + K1 (x1 - x2)
    locked: np.ndarray  # bool: the damper holds vr = 0 (lock-up, §2.5)
    friction1_N: np.ndarray  # guide friction on m1, acting against x1' (Eq. 5.3)
    friction2_N: np.ndarray  # guide friction on m2 (Eq. 5.4)
    stuck1: np.ndarray  # bool: m1 sticks to the guide (Eq. 5.2)
    stuck2: np.ndarray  # bool: m2 sticks to the guide


@dataclass(frozen=True)
class SteadyState:
    omega_rad_s: float
    amplitude_m: float
    status: str
    periods: int
    T_acc: float
    T_susp: float
    T_tire: float
    reason: str = ""
    switches_per_period: float = math.nan
    lockup_fraction: float = 0.0
    #: Share of the period an on-off law slides on a switching surface (its Filippov
    #: solution, realisable only by infinitely fast switching; ``sliding_surface``).
    sliding_fraction: float = 0.0
    sliding_surface: str = ""  # e.g. "x1' = 0" (the factor of Phi it slides on)
    peaks: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    #: Fraction of the period in each named stage of a law that names them
    #: (``stage_name``: firm / soft / demand of the clipped-demand laws); None otherwise.
    stage_fractions: Mapping[str, float] | None = None
    history: TimeHistory | None = None
    #: m: the response repeats after m excitation periods (m > 1: a subharmonic of
    #: order m); the maxima above are taken over those m periods.
    period_multiple: int = 1
    #: Largest |Floquet multiplier| of the m-period map at the orbit (< 1: stable); NaN
    #: where not computed (plain integration without Newton shooting, not converged).
    floquet_radius: float = math.nan
    #: ``not_converged`` only: the largest |Floquet multiplier| (>= 1) of the periodic
    #: orbits Newton shooting found and rejected as unstable -- the motion is bounded
    #: but not periodic because the only periodic orbit there repels; NaN if shooting
    #: found none (or the row converged).
    unstable_floquet_radius: float = math.nan
    #: (x1, x1', x2, x2') at the end of the last integrated period: where a stepped-sine
    #: sweep (``--start up|down``) starts the next frequency; () if unknown.
    final_state: tuple[float, ...] = ()
    #: With ``--probe``: every distinct stable orbit found at this frequency.
    orbits: tuple["Orbit", ...] = ()

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def n_orbits(self) -> int:
        """Distinct stable orbits found: ``len(orbits)`` after a probe, else 1 if converged."""
        return len(self.orbits) if self.orbits else int(self.converged)


@dataclass(frozen=True)
class Orbit:
    """One distinct stable periodic orbit at a frequency (``--probe``), and the starts
    that found it ("rest", "up", "down", "probe 3", ...)."""

    T_acc: float
    T_susp: float
    T_tire: float
    period_multiple: int
    floquet_radius: float
    found_by: tuple[str, ...]


def _history(system: QuarterCarSystem, segments: Sequence[Segment], t_offset: float) -> TimeHistory:
    law_ch = system.law_channel
    p = system.params
    rows_t, rows_y, rows_fd, rows_ref, rows_acc, rows_lock = [], [], [], [], [], []
    rows_ff: list[tuple[float, float]] = []
    rows_stuck: list[tuple[bool, bool]] = []
    n_ch = len(system.channels)
    for seg in segments:
        fd_form = seg.mode.forces[0]
        cs = system.channel_signs(seg.mode.key, 0)
        locked = 0 in cs and law_ch.kind == "continuous"
        ref_signs = tuple(1 if s == 0 else s for s in cs)
        ref_form = law_ch.reference_form(ref_signs)
        stuck = tuple(n_ch > ci and ci in seg.mode.sliding for ci in (1, 2))
        for t, y in zip(seg.times, seg.states):
            rows_t.append(t - t_offset)
            rows_y.append(y)
            rows_fd.append(float(fd_form @ y))
            rows_ref.append(float(ref_form @ y))
            rows_acc.append(float(seg.mode.M[V1] @ y))
            rows_lock.append(locked)
            rows_ff.append(tuple(float(seg.mode.forces[ci] @ y) if n_ch > ci else 0.0 for ci in (1, 2)))  # type: ignore[arg-type]
            rows_stuck.append(stuck)  # type: ignore[arg-type]
    Y = np.array(rows_y)
    t = np.array(rows_t)
    x3 = system.amplitude * Y[:, S]
    z = Y[:, X1] - Y[:, X2]
    vr = Y[:, V1] - Y[:, 3]
    phi = np.array([law_ch.condition_phi(y) for y in Y]) if law_ch.n_factors else np.ones(len(t))
    acc = np.array(rows_acc)
    return TimeHistory(
        omega_rad_s=system.omega,
        t_s=t,
        x1_m=Y[:, X1],
        x2_m=Y[:, X2],
        x3_m=x3,
        x1dot_m_s=Y[:, V1],
        x2dot_m_s=Y[:, 3],
        x1ddot_m_s2=acc,
        z_m=z,
        vr_m_s=vr,
        phi=phi,
        fd_N=np.array(rows_fd),
        fd_ref_N=np.array(rows_ref),
        rf_N=p.m1_kg * acc + p.k1_N_m * z,
        locked=np.array(rows_lock, dtype=bool),
        friction1_N=np.array([f[0] for f in rows_ff]),
        friction2_N=np.array([f[1] for f in rows_ff]),
        stuck1=np.array([s[0] for s in rows_stuck], dtype=bool),
        stuck2=np.array([s[1] for s in rows_stuck], dtype=bool),
    )


def _linear_response(system: QuarterCarSystem) -> tuple[np.ndarray, np.ndarray]:
    """(P, Q): the forced linear response x(t) = P sin wt + Q cos wt (x1, x1', x2, x2') of
    the car with a passive damper -- the law's own for a passive law, else zeta = 0.25 --
    plus the static part for a constant input (added to Q)."""
    if system.law_channel.kind == "passive":
        M = system.mode(tuple(1 for _ in range(system.n_surfaces))).M
    else:
        p = system.params
        c_guess = p.c_from_zeta(0.25)
        M = system.M0 + np.outer(system.law_channel.beta, c_guess * system.signal_forms["vr"])
    w = system.omega
    # y4(t) = P sin + Q cos: solve (M4 - derivative) for the forced response.
    A4 = M[:4, :4]
    bs, bc, b1 = M[:4, S], M[:4, C], M[:4, ONE]
    # d/dt (P s + Q c) = w (P c - Q s) = A4 (P s + Q c) + bs s + bc c + b1
    n = 4
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = A4
    big[:n, n:] = w * np.eye(n)
    big[n:, n:] = A4
    big[n:, :n] = -w * np.eye(n)
    rhs = -np.concatenate([bs, bc])
    zero = np.zeros(n)
    try:
        sol = np.linalg.solve(big, rhs)
        P, Q = sol[:n], sol[n:]
        if np.any(np.abs(b1) > 0):
            Q = Q + np.linalg.lstsq(A4, -b1, rcond=None)[0]
    except np.linalg.LinAlgError:
        return zero, zero
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        return zero, zero
    return P, Q


def passive_guess(system: QuarterCarSystem) -> np.ndarray:
    """A starting point only: the linear steady state of a passive damper at t = 0.

    For a passive law that is its own (exact) steady state; for an SA law, a passive
    zeta = 0.25 car.  The start of :func:`steady_state` before issue 14 (now
    ``start="passive"`` and probe 1 of :func:`probe_states`) and of the transient
    studies in ``saq_sweep.offline.findings``; returns the state at t = 0 (sin = 0,
    cos = 1).
    """
    y = rest_state(system)
    y[:4] = _linear_response(system)[1]
    return y


#: Starting states of :func:`steady_state` by name: ``rest`` (x = x' = 0 at t = 0, the
#: thesis' simulations and a rig) and ``passive`` (:func:`passive_guess`, the start used
#: before issue 14; probe 1 of :func:`probe_states`).
START_NAMES = ("rest", "passive")
#: Largest period multiple m (subharmonic of order m) the steady test looks for.
MAX_MULTIPLE = 8
#: Blocks of m periods the from-start trajectory is integrated on after a Newton orbit
#: was found, to check it is heading there (``_Trajectory.accelerate``).
_HEADING_BLOCKS = 3
#: Relative distance of the trajectory from a Newton orbit above which no heading check
#: is tried (the period map is far from linear there; the check itself decides below).
_HEADING_RADIUS = 0.5
#: The heading check's tolerance: |e_j - J^j e_0| <= _HEADING_RTOL |e_0| (plus round-off).
_HEADING_RTOL = 0.05


def rest_state(system: QuarterCarSystem) -> np.ndarray:
    """The augmented state at rest at t = 0: x = x' = 0, x3 = A sin(0) = 0 (sin = 0,
    cos = 1) -- how the thesis' simulations (Ch. 3) and a shaker rig (Ch. 4) start."""
    y = np.zeros(NSTATE)
    y[C] = 1.0
    y[ONE] = 1.0
    return y


def start_state(system: QuarterCarSystem, start: str | Sequence[float] | np.ndarray) -> np.ndarray:
    """The augmented state at t = 0 for ``start``: a name of :data:`START_NAMES`, or the
    four numbers (x1, x1', x2, x2') in m and m/s (a stepped sine's previous final state,
    a probe)."""
    if isinstance(start, str):
        if start == "rest":
            return rest_state(system)
        if start == "passive":
            return passive_guess(system)
        raise ValueError(f"start: must be one of {', '.join(START_NAMES)} or four numbers (got {start!r})")
    x = np.asarray(start, dtype=float).reshape(-1)
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ValueError(f"start: four finite numbers x1, x1', x2, x2' expected (got {start!r})")
    y = rest_state(system)
    y[:4] = x
    return y


#: The additive (R2, Roberts 2018) low-discrepancy steps of :func:`probe_states`.
_R2 = (0.7548776662466927, 0.5698402909980532)


def probe_states(system: QuarterCarSystem, n: int) -> list[np.ndarray]:
    """``n`` deterministic starting states for ``--probe`` (a search for coexisting orbits).

    With P sin + Q cos the passive zeta = 0.25 linear steady state (:func:`passive_guess`),
    probe 1 is its state at t = 0 (Q: the start before issue 14) and probe k >= 2 is
    s_k (P sin theta_k + Q cos theta_k) -- the linear response at phase theta_k, scaled --
    with s_k = 4^(2 u_k - 1) in [1/4, 4] and theta_k = 2 pi v_k, where (u_k, v_k) =
    frac(0.5 + k (0.75488, 0.56984)) is the R2 low-discrepancy sequence: amplitudes and
    phases spread evenly whatever n.  Every probe starts at excitation phase 0.
    """
    if n < 0:
        raise ValueError(f"probe: must be >= 0 (got {n!r})")
    p, q = _linear_response(system)
    out = []
    for k in range(1, n + 1):
        if k == 1:
            s, th = 1.0, 0.0
        else:
            u, v = ((0.5 + k * a) % 1.0 for a in _R2)
            s, th = 4.0 ** (2.0 * u - 1.0), 2.0 * math.pi * v
        y = rest_state(system)
        y[:4] = s * (p * math.sin(th) + q * math.cos(th))
        out.append(y)
    return out


def _divisors(m: int) -> list[int]:
    return [d for d in range(1, m) if m % d == 0]


@dataclass
class _Period:
    """One integrated excitation period of the trajectory."""

    y0: np.ndarray  # (4,) state at its start
    res: PeriodResult
    peaks: np.ndarray  # sampled peaks (convergence test)


@dataclass
class _Orbit:
    """A periodic orbit accepted by the steady test: its m periods, one after the other."""

    periods: list[PeriodResult]
    multiple: int
    floquet_radius: float  # NaN where not computed (plain integration without Newton)


class _Diverged(Exception):
    pass


class _Trajectory:
    """Plain period-by-period integration from a starting state (the true trajectory),
    the steady test on it, and Newton shooting that may only accelerate it towards the
    orbit it is heading to (module docstring: "Finding the orbit")."""

    def __init__(self, system: QuarterCarSystem, sim: Simulator, y: np.ndarray, *, tol: float,
                 max_periods: int, max_multiple: int) -> None:
        self.system, self.sim = system, sim
        self.y = y.copy()
        self.signs = system.initial_signs(self.y)
        self.tol, self.max_periods, self.max_multiple = tol, max_periods, max_multiple
        self.ring: deque[_Period] = deque(maxlen=2 * max_multiple + 1)
        self.periods = 0
        self.unstable_multiplier = 0.0
        self.floor = system.amplitude * 1e-9  # absolute state scale below which differences are round-off

    # -- integration ----------------------------------------------------------------
    def _run(self, y: np.ndarray, signs: tuple[int, ...], jacobian: bool) -> PeriodResult:
        res = self.sim.run_period(y, signs, record=True, want_jacobian=jacobian)
        self.periods += 1
        lim = 1e6 * self.system.amplitude * max(1.0, self.system.omega)
        if not np.all(np.isfinite(res.y_end)) or np.max(np.abs(res.y_end[:4])) > lim:
            raise _Diverged()
        return res

    def step(self) -> _Period:
        """One plain period of the true trajectory."""
        res = self._run(self.y, self.signs, False)
        rec = _Period(self.y[:4].copy(), res, sample_peaks(self.system, res.segments))
        self.ring.append(rec)
        self.y, self.signs = res.y_end.copy(), res.signs_end
        return rec

    def scale(self) -> float:
        return float(np.max(np.abs(self.y[:4]))) + self.floor

    # -- the steady test on integrated periods ----------------------------------------
    def lag_residual(self, m: int, count: int | None = None) -> float:
        """max |y_end[i] - y_end[i - m]| over the last ``count`` (default m) periods; inf
        when fewer than m + count periods are held."""
        recs = list(self.ring)
        count = m if count is None else count
        if len(recs) < m + count:
            return math.inf
        return max(float(np.max(np.abs(recs[-1 - i].res.y_end[:4] - recs[-1 - i - m].res.y_end[:4])))
                   for i in range(count))

    def repeats(self) -> int:
        """The smallest m <= max_multiple after which the last m periods repeat the m
        before them within ``tol`` (state and sampled peaks), with a genuinely m-periodic
        response for m > 1 (every proper divisor d of m leaves a lag-d difference above
        100 tol); 0 if none."""
        recs = list(self.ring)
        sc = self.scale()
        for m in range(1, self.max_multiple + 1):
            if len(recs) < 2 * m:
                break
            ok = True
            for i in range(m):
                a, b = recs[-1 - i], recs[-1 - i - m]
                rel = np.max(np.abs(a.peaks - b.peaks) / np.maximum(np.abs(b.peaks), 1e-300))
                if not (rel < self.tol and float(np.max(np.abs(a.res.y_end[:4] - b.res.y_end[:4]))) < self.tol * sc):
                    ok = False
                    break
            if ok and all(self.lag_residual(d, m) > 100.0 * self.tol * sc for d in _divisors(m)):
                return m
        return 0

    def plain_orbit(self, m: int) -> _Orbit:
        recs = list(self.ring)[-m:]
        return _Orbit([r.res for r in recs], m, math.nan)

    # -- Newton shooting -------------------------------------------------------------
    def _block(self, y: np.ndarray, m: int, jacobian: bool,
               signs: tuple[int, ...] | None = None) -> tuple[list[PeriodResult], np.ndarray]:
        """m periods from ``y`` (phase 0); the m-period map's Jacobian (4 x 4) if asked."""
        out: list[PeriodResult] = []
        J = np.eye(4)
        signs = self.system.initial_signs(y) if signs is None else signs
        for _ in range(m):
            res = self._run(y, signs, jacobian)
            out.append(res)
            if jacobian:
                J = res.jacobian[:4, :4] @ J
            y, signs = res.y_end, res.signs_end
        return out, J

    def shoot(self, y0: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray, list[PeriodResult], bool] | None:
        """Newton shooting on the m-period map from ``y0`` (exact Jacobian with saltation
        matrices, ``engine``): the fixed point z, the map's Jacobian there, its m periods,
        and whether those periods started from z's own ``initial_signs`` (then they are
        exactly the block a fresh integration from z gives); None if Newton does not
        converge within 8 iterations."""
        sc = float(np.max(np.abs(y0[:4]))) + self.floor
        y = y0.copy()
        signs: tuple[int, ...] | None = self.signs if y0 is self.y else None
        for _ in range(8):
            if self.periods + m > self.max_periods:
                return None
            fresh = signs is None
            block, J = self._block(y, m, True, signs)
            signs = None
            resid = block[-1].y_end[:4] - y[:4]
            # Grid-locked switching (secant / none) makes the map discontinuous: no exact root.
            if float(np.max(np.abs(resid))) <= (1e-11 if self.sim.zero_finder == "exact" else 0.1 * self.tol) * sc:
                return y, J, block, fresh
            try:
                delta = np.linalg.solve(np.eye(4) - J, resid)
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(delta)) or np.max(np.abs(delta)) > 1e3 * sc:
                return None
            y = y.copy()
            y[:4] = y[:4] + delta
        return None

    def accelerate(self, m: int) -> _Orbit | None:
        """Newton shooting that may only take the trajectory where it is going.

        From the trajectory's current state y_k, Newton finds an m-periodic orbit z.  It
        is accepted only if (1) its Floquet multipliers (eigenvalues of the m-period map's
        Jacobian) lie inside the unit circle, (2) for m > 1 it is not an orbit of a
        divisor of m, (3) y_k lies within 50 % (relative) of z, and (4) the trajectory,
        integrated on for 3 more blocks of m periods, follows the linearisation about z:
        |e_j - J^j e_0| <= 0.05 |e_0| for e_j = y_{k + j m} - z (a trajectory heading
        elsewhere, or still far from linear, leaves it).  With the ``secant`` and ``none``
        zero finders (switching locked to the grid, Figs. 3.19-3.24) J is the exact-event
        map's, not theirs: (3) and (4) are skipped there (the rule before issue 14), and
        the from-rest guarantee holds for ``exact`` only.  Then (5) two successive blocks
        integrated from z agree within ``tol`` -- the usual steady test.  None otherwise;
        the trajectory carries on where it is.
        """
        yk = self.y.copy()
        sc = self.scale()
        shot = self.shoot(self.y, m)
        if shot is None:
            return None
        z, J, block, fresh = shot
        rho = float(np.max(np.abs(np.linalg.eigvals(J))))
        if rho >= 1.0:
            self.unstable_multiplier = max(self.unstable_multiplier, rho)
            return None
        states = np.array([z[:4]] + [b.y_end[:4] for b in block[:-1]])
        if m > 1 and any(max(float(np.max(np.abs(states[(i + d) % m] - states[i]))) for i in range(m)) <= 1e-8 * sc
                         for d in _divisors(m)):
            return None
        e0 = yk[:4] - z[:4]
        n0 = float(np.max(np.abs(e0)))
        exact = self.sim.zero_finder == "exact"
        if exact and n0 > _HEADING_RADIUS * sc:
            return None
        if exact and n0 > 1e-12 * sc:
            pred = e0.copy()
            for _ in range(_HEADING_BLOCKS):
                if self.periods + m > self.max_periods:
                    return None
                for _ in range(m):
                    self.step()
                pred = J @ pred
                off = float(np.max(np.abs(self.y[:4] - z[:4] - pred)))
                if off > _HEADING_RTOL * n0 + 1e-12 * sc:
                    return None
        # (5): two blocks from z, one after the other (their periods are the orbit's).  The
        # first is Newton's last block when that one started from z as a fresh integration
        # would (the Jacobian does not change the trajectory): one period saved.
        need = m if fresh else 2 * m
        if self.periods + need > self.max_periods:
            return None
        first = block if fresh else self._block(z, m, False, None)[0]
        second, _ = self._block(first[-1].y_end, m, False, first[-1].signs_end)
        for a, b in zip(first, second):
            pa, pb = sample_peaks(self.system, a.segments), sample_peaks(self.system, b.segments)
            if np.max(np.abs(pa - pb) / np.maximum(np.abs(pb), 1e-300)) >= self.tol:
                return None
            if float(np.max(np.abs(a.y_end[:4] - b.y_end[:4]))) >= self.tol * sc:
                return None
        return _Orbit(second, m, rho)

    def candidates(self) -> list[int]:
        """Multiples worth a Newton attempt now: 1 when the last three periods switched as
        often as each other; m > 1 when the switch counts repeat with lag m over the last
        2 m periods and the lag-m difference is below a fifth of the lag-1 difference."""
        recs = list(self.ring)
        ev = [r.res.n_events for r in recs]
        out = []
        if len(ev) >= 3 and ev[-1] == ev[-2] == ev[-3]:
            out.append(1)
        r1 = self.lag_residual(1, 1)
        for m in range(2, self.max_multiple + 1):
            if len(ev) >= 2 * m and ev[-m:] == ev[-2 * m:-m] and self.lag_residual(m, 1) < 0.2 * r1:
                out.append(m)
        return out


def _settle(traj: _Trajectory, newton: bool) -> tuple[str, str, _Orbit | None]:
    """Integrate ``traj`` until it settles: (status, reason, orbit)."""
    next_try, gap = 1, 2
    while traj.periods < traj.max_periods:
        traj.step()
        m = traj.repeats()
        if m:
            plain = traj.plain_orbit(m)
            if newton:  # polish: the plain test passes while a slow transient still moves
                orbit = traj.accelerate(m)
                if orbit is not None:
                    return "converged", "", orbit
            return "converged", "", plain
        if newton and traj.periods >= next_try:
            for m in traj.candidates():
                orbit = traj.accelerate(m)
                if orbit is not None:
                    return "converged", "", orbit
            next_try, gap = traj.periods + gap, min(2 * gap, 64)
    reason = f"bounded, but periods still differ after {traj.max_periods} periods"
    if traj.unstable_multiplier > 0.0:
        reason = (f"bounded but not periodic after {traj.max_periods} periods: the periodic orbit found by "
                  f"shooting is unstable (largest Floquet multiplier |mu| = {traj.unstable_multiplier:.3g})")
    return "not_converged", reason, None


def steady_state(
    params: QuarterCarParams,
    law: object,
    omega_rad_s: float,
    amplitude_m: float,
    *,
    zero_finder: str = "exact",
    tol: float = 1e-6,
    max_periods: int = DEFAULT_MAX_PERIODS,
    steps_per_period: int | None = None,
    newton: bool = True,
    history: bool = False,
    start: str | Sequence[float] | np.ndarray = "rest",
    max_multiple: int = MAX_MULTIPLE,
) -> SteadyState:
    """Periodic steady state at one frequency, reached from ``start`` (default: rest);
    see the module docstring.  ``newton=False``: plain integration only."""
    if not (math.isfinite(tol) and tol >= 0.0):
        raise ValueError(f"tol: must be a finite number >= 0 (got {tol!r})")
    if max_periods < 1:
        raise ValueError(f"max_periods: must be >= 1 (got {max_periods!r})")
    if max_multiple < 1:
        raise ValueError(f"max_multiple: must be >= 1 (got {max_multiple!r})")
    system = QuarterCarSystem(params, law, omega_rad_s, amplitude_m, steps_per_period=steps_per_period)  # type: ignore[arg-type]
    sim = Simulator(system, zero_finder)
    traj = _Trajectory(system, sim, start_state(system, start), tol=tol, max_periods=max_periods,
                       max_multiple=max_multiple)
    nan3 = (math.nan, math.nan, math.nan)
    try:
        status, reason, orbit = _settle(traj, newton)
    except ChatteringError as exc:
        return SteadyState(omega_rad_s, amplitude_m, "chattering", traj.periods + 1, *nan3, reason=f"Zeno: {exc}")
    except _Diverged:
        return SteadyState(omega_rad_s, amplitude_m, "diverged", traj.periods, *nan3,
                           reason="response grows without bound")
    if orbit is None:
        return SteadyState(omega_rad_s, amplitude_m, status, traj.periods, *nan3, reason=reason,
                           final_state=tuple(float(v) for v in traj.y[:4]),
                           unstable_floquet_radius=traj.unstable_multiplier if traj.unstable_multiplier > 0.0
                           else math.nan)
    return _orbit_result(system, orbit, traj.periods, history)


def _orbit_result(system: QuarterCarSystem, orbit: _Orbit, periods: int, history: bool) -> SteadyState:
    """The ``SteadyState`` of an accepted orbit: maxima over its m periods (§3.2)."""
    m, T = orbit.multiple, system.period
    segments = [dataclasses.replace(seg, t0=seg.t0 + j * T, times=seg.times + j * T)
                for j, res in enumerate(orbit.periods) for seg in res.segments]
    peaks = continuous_peaks(system, segments)
    vin = system.amplitude * system.omega

    def share(kind: str) -> float:
        return sum(r.sliding_time.get(kind, 0.0) for r in orbit.periods) / (m * T)

    # An on-off law's Filippov sliding (type 2 on x1' = 0, §3.4.1): the limit of
    # infinitely fast switching, with the equivalent force inside the two settings'
    # range (``QuarterCarSystem.sliding_consistent``) -- reported, with its share.
    slide_frac = share("on-off")
    return SteadyState(
        system.omega,
        system.amplitude,
        "converged",
        periods,
        float(peaks[0] / vin),
        float(peaks[1] / vin),
        float(peaks[2] / vin),
        switches_per_period=sum(r.n_events for r in orbit.periods) / m,
        lockup_fraction=share("continuous"),
        sliding_fraction=slide_frac,
        sliding_surface=_sliding_surface(system, segments) if slide_frac > 0.0 else "",
        peaks=(float(peaks[0]), float(peaks[1]), float(peaks[2])),
        history=_history(system, segments, 0.0) if history else None,
        stage_fractions=stage_fractions(system, segments),
        period_multiple=m,
        floquet_radius=orbit.floquet_radius,
        final_state=tuple(float(v) for v in orbit.periods[-1].y_end[:4]),
    )


def same_orbit(a: SteadyState, b: SteadyState, rtol: float = 1e-6) -> bool:
    """Whether two converged results are the same response: the same period multiple m
    and T_acc, T_susp, T_tire within ``rtol`` (the steady test's 1e-6).  Orbits are told
    apart by their response, not their states: type 3 (alpha = 1) with lock-up at
    4 rad/s on ``chalasani`` has stable orbits whose states differ by 20 % (x2') while
    their maxima agree within 1e-11 -- they count once."""
    if not (a.converged and b.converged) or a.period_multiple != b.period_multiple:
        return False
    return all(abs(getattr(a, k) - getattr(b, k)) <= rtol * abs(getattr(b, k)) for k in ("T_acc", "T_susp", "T_tire"))


def distinct_orbits(found: Sequence[tuple[str, SteadyState]]) -> tuple[Orbit, ...]:
    """The distinct stable orbits among ``(start label, result)`` pairs, in the order
    first found, each with every start that reached it; unconverged results are left
    out."""
    groups: list[tuple[SteadyState, list[str]]] = []
    for label, r in found:
        if not r.converged:
            continue
        for first, labels in groups:
            if same_orbit(r, first):
                labels.append(label)
                break
        else:
            groups.append((r, [label]))
    return tuple(Orbit(r.T_acc, r.T_susp, r.T_tire, r.period_multiple, r.floquet_radius, tuple(labels))
                 for r, labels in groups)


def _sliding_surface(system: QuarterCarSystem, segments: Sequence[Segment]) -> str:
    """The switching surfaces the law channel slides on over ``segments`` ("x1' = 0")."""
    from .signals import SIGNALS

    law = system.law_channel.law
    names = []
    for seg in segments:
        if 0 in seg.mode.sliding:
            j = list(system.channel_signs(seg.mode.key, 0)).index(0)
            name = law.factors[j] if j < len(law.factors) else "vr"
            label = f"{SIGNALS[name].symbol if name in SIGNALS else name} = 0"
            if label not in names:
                names.append(label)
    return ", ".join(names)


def stage_fractions(system: QuarterCarSystem, segments: Sequence[Segment]) -> dict[str, float] | None:
    """Time share of each stage the law names (``stage_name(signs)``) over ``segments``
    (one period); None for a law that names none."""
    namer = getattr(system.law, "stage_name", None)
    if namer is None or not segments:
        return None
    n = system.law_channel.n_factors
    acc: dict[str, float] = {}
    total = 0.0
    for seg in segments:
        dt = float(seg.times[-1] - seg.times[0])
        name = namer(tuple(seg.mode.key[:n]))
        acc[name] = acc.get(name, 0.0) + dt
        total += dt
    return {k: v / total for k, v in sorted(acc.items())} if total > 0 else None


def log_omegas(start: float, stop: float, n: int) -> np.ndarray:
    """``n`` frequencies log-spaced from ``start`` to ``stop`` (rad/s)."""
    if not (math.isfinite(start) and start > 0):
        raise ValueError(f"omega: start must be > 0 (got {start!r})")
    if not (math.isfinite(stop) and stop > 0):
        raise ValueError(f"omega: stop must be > 0 (got {stop!r})")
    if n < 1:
        raise ValueError(f"omega: N must be >= 1 (got {n!r})")
    if n == 1:
        return np.array([float(start)])
    return np.geomspace(start, stop, n)


@dataclass(frozen=True)
class Transmissibility:
    """A transmissibility sweep (§3.2): one row per frequency.

    ``period_multiple``: m of each converged row (0 where not converged: no number);
    ``orbits``: the distinct stable orbits found at the frequency (1 without ``--probe``
    where converged, 0 where not).  Both default to those values from ``status``.
    """

    omega_rad_s: np.ndarray
    T_acc: np.ndarray
    T_susp: np.ndarray
    T_tire: np.ndarray
    status: tuple[str, ...]
    periods: np.ndarray
    label: str = ""
    results: tuple[SteadyState, ...] = field(default=(), repr=False)
    period_multiple: np.ndarray | None = None
    orbits: np.ndarray | None = None

    CSV_HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits"
    #: The six-column header before issue 14; such CSVs still read (every converged row
    #: then has period_multiple 1 and orbits 1).
    OLD_CSV_HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods"

    def __post_init__(self) -> None:
        conv = np.array([st == "converged" for st in self.status], dtype=int)
        for name in ("period_multiple", "orbits"):
            v = getattr(self, name)
            object.__setattr__(self, name, conv.copy() if v is None else np.asarray(v, dtype=int))

    def to_csv(self) -> str:
        assert self.period_multiple is not None and self.orbits is not None
        lines = [self.CSV_HEADER]
        for row in zip(self.omega_rad_s, self.T_acc, self.T_susp, self.T_tire, self.status, self.periods,
                       self.period_multiple, self.orbits):
            lines.append(self.csv_row(*row))
        return "\n".join(lines) + "\n"

    @staticmethod
    def csv_row(omega_rad_s: float, T_acc: float, T_susp: float, T_tire: float, status: str, periods: int,
                period_multiple: int = 1, orbits: int = 1) -> str:
        """One CSV line (no newline) of ``to_csv``: the one home of the row format, also
        used by ``saq sweep`` to append each row as soon as its frequency is done.  A row
        that did not converge has empty T and period_multiple fields."""
        def fmt(v: float) -> str:
            return "" if not math.isfinite(v) else repr(float(v))

        m = str(int(period_multiple)) if status == "converged" and period_multiple > 0 else ""
        return (f"{float(omega_rad_s)!r},{fmt(T_acc)},{fmt(T_susp)},{fmt(T_tire)},{status},{int(periods)},"
                f"{m},{int(orbits)}")

    @classmethod
    def result_row(cls, r: SteadyState) -> str:
        """``csv_row`` of one ``SteadyState``."""
        return cls.csv_row(r.omega_rad_s, r.T_acc, r.T_susp, r.T_tire, r.status, r.periods,
                           r.period_multiple, r.n_orbits)

    @classmethod
    def from_results(cls, results: Iterable[SteadyState], label: str = "") -> "Transmissibility":
        rs = tuple(results)
        return cls(
            omega_rad_s=np.array([r.omega_rad_s for r in rs]),
            T_acc=np.array([r.T_acc for r in rs]),
            T_susp=np.array([r.T_susp for r in rs]),
            T_tire=np.array([r.T_tire for r in rs]),
            status=tuple(r.status for r in rs),
            periods=np.array([r.periods for r in rs], dtype=int),
            label=label,
            results=rs,
            period_multiple=np.array([r.period_multiple if r.converged else 0 for r in rs], dtype=int),
            orbits=np.array([r.n_orbits for r in rs], dtype=int),
        )

    @classmethod
    def from_csv(cls, text: str, label: str = "") -> "Transmissibility":
        """Read ``to_csv``'s format, or the six-column one of before (``OLD_CSV_HEADER``)."""
        lines = [ln for ln in text.strip().splitlines() if ln.strip()]
        header = lines[0].strip() if lines else ""
        if header not in (cls.CSV_HEADER, cls.OLD_CSV_HEADER):
            raise ValueError(f"not a transmissibility CSV (expected header {cls.CSV_HEADER!r}, "
                             f"or the older {cls.OLD_CSV_HEADER!r})")
        width = header.count(",") + 1
        cols: list[list[str]] = [ln.split(",") for ln in lines[1:]]
        for i, c in enumerate(cols, start=2):
            if len(c) != width:
                raise ValueError(f"transmissibility CSV line {i}: {len(c)} fields, expected {width}")

        def num(v: str) -> float:
            return float(v) if v else math.nan

        new = width == 8
        return cls(
            omega_rad_s=np.array([float(c[0]) for c in cols]),
            T_acc=np.array([num(c[1]) for c in cols]),
            T_susp=np.array([num(c[2]) for c in cols]),
            T_tire=np.array([num(c[3]) for c in cols]),
            status=tuple(c[4] for c in cols),
            periods=np.array([int(c[5]) for c in cols], dtype=int),
            label=label,
            period_multiple=np.array([int(c[6]) if c[6] else 0 for c in cols], dtype=int) if new else None,
            orbits=np.array([int(c[7]) for c in cols], dtype=int) if new else None,
        )


#: ``saq sweep --start``: every frequency from rest, or a stepped sine (ascending /
#: descending) in which each frequency starts from the previous one's final state.
SWEEP_STARTS = ("rest", "up", "down")


def sweep_order(omegas_rad_s: Sequence[float], start: str) -> list[float]:
    """The order a sweep solves its frequencies in: ascending for ``up``, descending for
    ``down``, as given for ``rest``."""
    if start not in SWEEP_STARTS:
        raise ValueError(f"start: must be one of {', '.join(SWEEP_STARTS)} (got {start!r})")
    ws = [float(w) for w in omegas_rad_s]
    return sorted(ws) if start == "up" else sorted(ws, reverse=True) if start == "down" else ws


def carried_start(previous: SteadyState | None) -> str | tuple[float, ...]:
    """Where a stepped-sine frequency starts: the previous frequency's final state (a rig
    that keeps shaking while the frequency steps; the excitation's phase restarts at 0,
    where x3 = 0 is continuous), or rest for the first frequency and after a frequency
    that diverged or chattered (its state is not a meaningful start)."""
    if previous is None or not previous.final_state or previous.status in ("diverged", "chattering"):
        return "rest"
    return previous.final_state


def with_probes(params: QuarterCarParams, law: object, result: SteadyState, n: int, *,
                label: str = "rest", **kwargs: object) -> SteadyState:
    """``result`` (found from the start named ``label``) with ``orbits``: the distinct
    stable orbits that it and ``n`` more starts (:func:`probe_states`, "probe k") reach
    at its frequency; ``result`` itself when n = 0."""
    if n < 0:
        raise ValueError(f"probe: must be >= 0 (got {n!r})")
    if n == 0:
        return result
    spp = kwargs.get("steps_per_period")
    system = QuarterCarSystem(params, law, result.omega_rad_s, result.amplitude_m, steps_per_period=spp)  # type: ignore[arg-type]
    found = [(label, result)]
    for k, y in enumerate(probe_states(system, n), start=1):
        found.append((f"probe {k}", steady_state(params, law, result.omega_rad_s, result.amplitude_m,
                                                 start=y[:4], **kwargs)))  # type: ignore[arg-type]
    return dataclasses.replace(result, orbits=distinct_orbits(found))


def sweep_iter(
    params: QuarterCarParams,
    law: object,
    omegas_rad_s: Sequence[float],
    amplitude_m: float,
    *,
    start: str = "rest",
    probe: int = 0,
    previous: SteadyState | None = None,
    **kwargs: object,
) -> Iterator[SteadyState]:
    """Steady state at every frequency of ``omegas_rad_s`` in ``sweep_order``, each as
    soon as it is known.  ``start="up"|"down"``: a stepped sine (each frequency starts
    from ``carried_start`` of the one before; ``previous``: the result before the first
    one, for a resumed sweep).  ``probe``: ``with_probes``."""
    order = sweep_order(omegas_rad_s, start)
    for w in order:
        frm = "rest" if start == "rest" else carried_start(previous)
        r = steady_state(params, law, w, amplitude_m, start=frm, **kwargs)  # type: ignore[arg-type]
        r = with_probes(params, law, r, probe, label=start, **kwargs)
        previous = r
        yield r


def sweep(
    params: QuarterCarParams,
    law: object,
    omegas_rad_s: Sequence[float],
    amplitude_m: float,
    *,
    label: str = "",
    **kwargs: object,
) -> Transmissibility:
    """Steady state at every frequency of ``omegas_rad_s`` (``sweep_iter``'s options)."""
    return Transmissibility.from_results(sweep_iter(params, law, omegas_rad_s, amplitude_m, **kwargs), label=label)
