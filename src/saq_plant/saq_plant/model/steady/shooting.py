"""Period-by-period integration to a periodic orbit: transients, Newton shooting on
the period map, the Floquet check, subharmonics (``steady_state``)."""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
import numpy as np
from saq_plant.model.engine import ChatteringError, PeriodResult, QuarterCarSystem, Segment, Simulator
from saq_plant.model.params import QuarterCarParams
from saq_plant.model.peaks import continuous_peaks, sample_peaks
from saq_plant.model.steady.results import DEFAULT_MAX_PERIODS, Orbit, SteadyState, history_of_segments
from saq_plant.model.steady.starts import HEADING_BLOCKS, HEADING_RADIUS, HEADING_RTOL, MAX_MULTIPLE, divisors, start_state

__all__ = ["steady_state", "distinct_orbits", "same_orbit"]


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
            if ok and all(self.lag_residual(d, m) > 100.0 * self.tol * sc for d in divisors(m)):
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
                         for d in divisors(m)):
            return None
        e0 = yk[:4] - z[:4]
        n0 = float(np.max(np.abs(e0)))
        exact = self.sim.zero_finder == "exact"
        if exact and n0 > HEADING_RADIUS * sc:
            return None
        if exact and n0 > 1e-12 * sc:
            pred = e0.copy()
            for _ in range(HEADING_BLOCKS):
                if self.periods + m > self.max_periods:
                    return None
                for _ in range(m):
                    self.step()
                pred = J @ pred
                off = float(np.max(np.abs(self.y[:4] - z[:4] - pred)))
                if off > HEADING_RTOL * n0 + 1e-12 * sc:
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

    def share(account: str) -> float:
        return sum(r.sliding_time.get(account, 0.0) for r in orbit.periods) / (m * T)

    # An on-off law's Filippov sliding (type 2 on x1' = 0, §3.4.1): the limit of
    # infinitely fast switching, with the equivalent force inside the two settings'
    # range (``QuarterCarSystem.sliding_consistent``) -- reported, with its share.
    slide_frac = share("switching")
    return SteadyState(
        system.omega,
        system.amplitude,
        "converged",
        periods,
        float(peaks[0] / vin),
        float(peaks[1] / vin),
        float(peaks[2] / vin),
        switches_per_period=sum(r.n_events for r in orbit.periods) / m,
        lockup_fraction=share("lock-up"),
        sliding_fraction=slide_frac,
        sliding_surface=_sliding_surface(system, segments) if slide_frac > 0.0 else "",
        peaks=(float(peaks[0]), float(peaks[1]), float(peaks[2])),
        history=history_of_segments(system, segments, 0.0) if history else None,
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
    from saq_plant.model.signals import SIGNALS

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
