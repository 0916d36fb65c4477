"""``Simulator``: the event loop -- grid steps, guard screening, event location on the
step's Taylor series, Filippov sliding and lock-up, saltation matrices, the period map."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import numpy as np
from saq_plant.model.engine.state import C, ChatteringError, NSTATE, ONE, ROOT_TOL_S, S, SCAN_STEPS, SIXTEENTHS, THIRTY_SECONDS, ZERO_FINDERS
from saq_plant.model.engine.system import QuarterCarSystem, SystemMode

__all__ = ["Simulator", "PeriodResult", "Segment", "swings_through_zero"]


# ----------------------------------------------------------------------------- simulator


@dataclass
class Segment:
    """A piece of trajectory in one mode: grid samples plus exact end points."""

    mode: SystemMode
    t0: float
    y0: np.ndarray
    times: np.ndarray  # sample times (start, grid points inside, end)
    states: np.ndarray  # (len(times), 7)


@dataclass
class _RunState:
    """Mutable bookkeeping of one ``Simulator.run_steps`` call."""

    y: np.ndarray
    signs: tuple[int, ...]
    J: np.ndarray
    record: bool
    want_jacobian: bool
    segments: list[Segment] = field(default_factory=list)
    n_events: int = 0
    sliding_time: dict[str, float] = field(default_factory=dict)


@dataclass
class PeriodResult:
    y_end: np.ndarray
    signs_end: tuple[int, ...]
    jacobian: np.ndarray
    segments: list[Segment]
    n_events: int
    sliding_time: dict[str, float] = field(default_factory=dict)


def swings_through_zero(g: np.ndarray, dg: np.ndarray) -> np.ndarray:
    """Per step (rows ``i`` to ``i + 1`` of ``g``): whether some guard, on its expected
    side (> 0) at both ends, may swing through zero inside.

    ``g``: guard values times their expected signs at the step ends, (n + 1, m);
    ``dg``: their time derivatives times the step length, likewise.  A swing needs an
    interior minimum (slope < 0 at the start, > 0 at the end) and the cubic Hermite
    interpolant of the end values and slopes -- O(h^4) accurate -- coming within a
    quarter of the smaller end value of zero (sampled at 1/4, 1/2, 3/4); the caller
    decides on the exact Taylor series (``Simulator._find_event``).
    """
    return _swing_pairs(g[:-1], g[1:], dg[:-1], dg[1:])


def _swing_pairs(a: np.ndarray, b: np.ndarray, da: np.ndarray, db: np.ndarray) -> np.ndarray:
    """``swings_through_zero`` for steps given by their end values ``a``, ``b`` and
    scaled slopes ``da``, ``db`` (each (k, m))."""
    swing = (da < 0.0) & (db > 0.0) & (a > 0.0) & (b > 0.0)
    if not swing.any():
        return np.zeros(len(a), dtype=bool)
    low = np.full(a.shape, np.inf)
    for s_ in (0.25, 0.5, 0.75):
        h00, h10 = 2 * s_**3 - 3 * s_**2 + 1, s_**3 - 2 * s_**2 + s_
        h01, h11 = -2 * s_**3 + 3 * s_**2, s_**3 - s_**2
        low = np.minimum(low, h00 * a + h10 * da + h01 * b + h11 * db)
    return (swing & (low < 0.25 * np.minimum(a, b))).any(axis=1)


def poly_eval(coeffs: np.ndarray | Sequence[float], tau: float) -> float:
    """Horner's rule on plain floats (``coeffs`` ascending): the loop runs on Python
    floats, several times faster than on numpy scalars, with the same IEEE results."""
    acc = 0.0
    for c in reversed(coeffs.tolist() if isinstance(coeffs, np.ndarray) else coeffs):
        acc = acc * tau + c
    return acc


def poly_root(coeffs: np.ndarray, a: float, b: float, fa: float, fb: float) -> float:
    """Root of the Taylor polynomial in [a, b] with fa*fb <= 0: Newton safeguarded by bisection.

    Terms whose size on [a, b] is below 1e-18 of the largest are left out (they cannot
    change a double); on a grid step (|M h| <= 0.5, ``QuarterCarSystem``) that is about
    the last ten of the 26."""
    span = max(abs(a), abs(b))
    sizes = np.abs(coeffs) * span ** np.arange(len(coeffs))
    keep = int(np.nonzero(sizes > 1e-18 * sizes.max())[0][-1]) + 1 if sizes.max() > 0.0 else 1
    cs = coeffs[:keep].tolist()
    dcs = [k * c for k, c in enumerate(cs)][1:]
    x = a + (b - a) * abs(fa) / (abs(fa) + abs(fb)) if fa != fb else 0.5 * (a + b)
    lo, hi, flo = a, b, fa
    for _ in range(100):
        fx = poly_eval(cs, x)
        if fx == 0.0:
            return x
        if (fx > 0) == (flo > 0):
            lo, flo = x, fx
        else:
            hi = x
        d = poly_eval(dcs, x)
        xn = x - fx / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) < ROOT_TOL_S or hi - lo < ROOT_TOL_S:
            return xn
        x = xn
    return x


class Simulator:
    """Integrates one ``QuarterCarSystem`` period by period."""

    def __init__(self, system: QuarterCarSystem, zero_finder: str = "exact", max_events_per_period: int = 400) -> None:
        if zero_finder not in ZERO_FINDERS:
            raise ValueError(f"zero_finder must be one of {', '.join(ZERO_FINDERS)} (got {zero_finder!r})")
        self.sys = system
        self.zero_finder = zero_finder
        self.max_events = max_events_per_period

    # Taylor-series propagation inside one grid step ----------------------------------

    @staticmethod
    def _taylor_stack(mode: SystemMode, y: np.ndarray) -> np.ndarray:
        return mode.taylor @ y  # (K, 7): y(tau) = sum tau^k W_k

    @staticmethod
    def _eval_stack(W: np.ndarray, tau: float) -> np.ndarray:
        p = tau ** np.arange(W.shape[0])
        return p @ W

    @staticmethod
    def _taylor_matrix(mode: SystemMode, tau: float) -> np.ndarray:
        K = mode.taylor.shape[0]
        p = tau ** np.arange(K)
        return (p @ mode.taylor.reshape(K, NSTATE * NSTATE)).reshape(NSTATE, NSTATE)

    def _after_event(
        self, signs: tuple[int, ...], guard: tuple[str, int, int], y: np.ndarray, mode: SystemMode
    ) -> tuple[int, ...]:
        """New signs after the guard ``guard`` of ``mode`` fired at state ``y``."""
        sysm = self.sys
        new = list(signs)
        kind, idx, side = guard
        if kind == "surface":
            j = idx
            ci, _ = sysm.surface_owner[j]
            flipped = list(signs)
            flipped[j] = -signs[j]
            # Does the force of the owning channel jump across this surface?
            before = sysm.channels[ci].force_form(sysm.channel_signs(signs, ci)) if 0 not in sysm.channel_signs(signs, ci) else None
            after_cs = sysm.channel_signs(flipped, ci)
            if before is not None and 0 not in after_cs:
                after = sysm.channels[ci].force_form(after_cs)
                jump = abs(float((after - before) @ y))
                scale = max(abs(float(after @ y)), abs(float(before @ y)), 1e-300)
                if jump > 1e-9 * scale and jump > 0.0:
                    candidate = list(signs)
                    candidate[j] = 0
                    cand = tuple(candidate)
                    try:
                        ok, _ = sysm.sliding_consistent(cand, y)
                    except np.linalg.LinAlgError:
                        ok = False
                    if ok:
                        return cand
            new = flipped
            # A crossing is real only if the new side's field carries the state into the
            # new side.  If it pushes back (and no sliding mode exists: the old side's field
            # does not point at the surface either), the trajectory merely touched the
            # surface (grazing): keep the old side instead of flipping back and forth.
            sigma = sysm.surface_forms[j]
            cand_new = tuple(new)
            if 0 not in sysm.channel_signs(cand_new, ci):
                rate_new = float(sigma @ (sysm.mode(cand_new).M @ y)) * cand_new[j]
                if rate_new < 0.0:
                    rate_old = float(sigma @ (mode.M @ y)) * signs[j]
                    if rate_old >= -1e-12 * max(1.0, abs(rate_new)):
                        return tuple(signs)
        else:  # sliding exit of channel idx towards ``side``
            new[sysm.sliding_surface(signs, idx)] = side
        # Remaining sliding channels must stay consistent; release the ones that are not.
        return sysm.release_inconsistent_sliding(tuple(new), y)

    def run_period(
        self,
        y0: np.ndarray,
        signs: tuple[int, ...],
        *,
        record: bool = False,
        want_jacobian: bool = True,
    ) -> PeriodResult:
        """Integrate exactly one excitation period from t = 0 (mod T)."""
        res = self.run_steps(y0, signs, record=record, want_jacobian=want_jacobian)
        # Re-anchor the harmonic clock exactly (one period): removes round-off drift.
        res.y_end[S], res.y_end[C], res.y_end[ONE] = y0[S], y0[C], 1.0
        return res

    def run_steps(
        self,
        y0: np.ndarray,
        signs: tuple[int, ...],
        *,
        record: bool = False,
        want_jacobian: bool = True,
    ) -> PeriodResult:
        """Integrate ``system.n_steps`` grid steps (one period, or one plant step)."""
        sysm = self.sys
        n, h = sysm.n_steps, sysm.h
        run = _RunState(
            y=np.array(y0, dtype=float),
            signs=signs,
            J=np.eye(NSTATE) if want_jacobian else np.empty(0),
            record=record,
            want_jacobian=want_jacobian,
        )
        k = 0  # grid index of the current step start
        tau0 = 0.0  # offset inside step k where the current segment starts
        skip_surface: int | None = None  # surface just crossed (the state sits on it)
        while k < n:
            mode = sysm.mode(run.signs)
            if tau0 > 0.0:
                # Finish the partial step we are in (after an event) on the Taylor series.
                W = self._taylor_stack(mode, run.y)
                rem = h - tau0
                y_end = self._eval_stack(W, rem)
                ev = self._find_event(mode, W, 0.0, rem, run.y, y_end, run.signs, skip_surface, partial=True)
                if ev is None:
                    self._advance(run, mode, k * h + tau0, rem, y_end)
                    k, tau0, skip_surface = k + 1, 0.0, None
                    continue
                t_start = k * h + tau0
            else:
                # Whole grid steps with the precomputed powers of expm(M h), scanned a block
                # of at most SCAN_STEPS at a time: after an event only the steps up to the
                # next one are computed, not every step to the period's end again.
                ahead = min(n - k, SCAN_STEPS)
                # states at grid k .. k + ahead (row 0: run.y), as one matrix-vector product:
                # the stacked (m, 9, 9) @ (9,) product loops matrix by matrix, slower.
                Ys = (mode.powers.reshape(-1, NSTATE)[: (ahead + 1) * NSTATE] @ run.y).reshape(ahead + 1, NSTATE)
                Y = Ys[1:]
                r = self.first_violation(mode, run.signs, Ys, skip_surface)
                if r is None:
                    self._advance_grid(run, mode, k * h, Ys)
                    k, skip_surface = k + ahead, None
                    continue
                if r > 0:
                    self._advance_grid(run, mode, k * h, Ys[: r + 1])
                    k, skip_surface = k + r, None
                W = self._taylor_stack(mode, run.y)
                ev = self._find_event(mode, W, 0.0, h, run.y, Y[r], run.signs, skip_surface, partial=False)
                if ev is None:
                    # Crossing lost in refinement (grazing): take the step and carry on.
                    self._advance_grid(run, mode, k * h, Ys[r : r + 2])
                    k, skip_surface = k + 1, None
                    continue
                t_start = k * h
            tau_ev, gi, y_ev = ev
            self._advance(run, mode, t_start, tau_ev, y_ev)
            run.signs, run.J, skip_surface = self._handle_event(mode, run.signs, gi, y_ev, run.J, want_jacobian)
            run.n_events += 1
            if run.n_events > self.max_events:
                raise ChatteringError(f"more than {self.max_events} switchings in one period")
            tau0 += tau_ev
            if tau0 >= h * (1.0 - 1e-12):
                k, tau0 = k + 1, 0.0
        return PeriodResult(run.y.copy(), run.signs, run.J, run.segments, run.n_events, run.sliding_time)

    def first_violation(
        self, mode: SystemMode, signs: tuple[int, ...], states: np.ndarray, skip_surface: int | None = None
    ) -> int | None:
        """Index ``r`` of the first grid step (from ``states[r]`` to ``states[r + 1]``) in
        which some guard changes sign or may swing through zero and back.

        ``states``: the grid states of ``mode`` (with ``signs``), the starting state first
        (row 0) and then the states after 1, 2, ... steps; None: no guard of the mode
        changes sign at any of them and none can swing through zero inside a step, so no
        event falls in these steps.  ``skip_surface``: a surface the state starts on (just
        crossed).
        """
        if not mode.guards.size:
            return None
        G = states @ mode.guards.T  # (n + 1, m): every guard at every grid point
        expected = self._expected_signs(mode, signs, G[0], skip_surface)
        gs = G * expected[None, :]
        rows = np.nonzero((gs[1:] < 0.0).any(axis=1))[0]
        first = int(rows[0]) if rows.size else None
        # A guard can cross twice inside one step and be back on its side at the step's
        # end (a grazing swing through zero: vr dipping below 0 for a fraction of a
        # step).  Screen every step before ``first`` for it: both end values on the
        # expected side but the slopes pointing into each other (an interior extremum),
        # and the cubic Hermite interpolant of the end values and slopes reaching the
        # other side; ``_find_event`` then locates the zeros on the step's Taylor series
        # (a false alarm is a step taken as usual).
        upto = len(states) - 1 if first is None else first
        if upto > 0:
            gs = gs[: upto + 1]
            # A swing inside step i puts the grid values' minimum at point i or i + 1:
            # only steps next to a discrete local minimum of some guard are screened
            # (their slopes computed), the rest cannot hold one.
            # At the two ends the neighbour is missing: the slope there decides.
            falling_in = np.empty(gs.shape, dtype=bool)
            falling_in[0] = (mode.guard_rates @ states[0]) * expected < 0.0
            falling_in[1:] = gs[1:] <= gs[:-1]  # point j is no higher than j - 1
            rising_out = np.empty(gs.shape, dtype=bool)
            rising_out[:-1] = gs[:-1] <= gs[1:]  # point j is no higher than j + 1
            rising_out[-1] = (mode.guard_rates @ states[upto]) * expected > 0.0
            steps = np.nonzero((falling_in[:-1] & rising_out[1:]).any(axis=1))[0]
            if steps.size:
                rows = np.unique(np.concatenate([steps, steps + 1]))
                ds_rows = (states[rows] @ mode.guard_rates.T) * (expected[None, :] * self.sys.h)
                ia, ib = np.searchsorted(rows, steps), np.searchsorted(rows, steps + 1)
                hit = np.nonzero(_swing_pairs(gs[steps], gs[steps + 1], ds_rows[ia], ds_rows[ib]))[0]
                if hit.size:
                    return int(steps[hit[0]])
        return first

    def _advance_grid(self, run: "_RunState", mode: SystemMode, t0: float, states: np.ndarray) -> None:
        """Move along ``len(states) - 1`` whole grid steps of ``mode`` starting at time
        ``t0``; ``states``: the grid states, ``run.y`` first."""
        m = len(states) - 1
        if run.want_jacobian:
            run.J = mode.powers[m] @ run.J
        if run.record:
            times = t0 + self.sys.h * np.arange(0, m + 1)
            run.segments.append(Segment(mode, t0, run.y.copy(), times, states))
        self._account_sliding(mode, m * self.sys.h, run.sliding_time)
        run.y = states[-1]

    def _advance(self, run: "_RunState", mode: SystemMode, t0: float, dt: float, y_end: np.ndarray) -> None:
        """Move ``dt`` (inside one grid step) along ``mode`` to ``y_end``."""
        if run.want_jacobian:
            run.J = self._taylor_matrix(mode, dt) @ run.J
        if run.record:
            run.segments.append(Segment(mode, t0, run.y.copy(), np.array([t0, t0 + dt]), np.array([run.y, y_end])))
        self._account_sliding(mode, dt, run.sliding_time)
        run.y = y_end

    def _account_sliding(self, mode: SystemMode, dt: float, acc: dict[str, float]) -> None:
        for ci in mode.sliding:
            account = self.sys.channels[ci].sliding_account
            acc[account] = acc.get(account, 0.0) + dt

    def _expected_signs(
        self, mode: SystemMode, signs: tuple[int, ...], g_start: np.ndarray, skip_surface: int | None
    ) -> np.ndarray:
        """The sign each guard of ``mode`` must keep: a surface its side (``signs``, which
        is the mode's key); an exit guard g = F_eq - F_side its sign at entry (strictly
        inside the range; -side when it starts on the bound)."""
        if not mode.sliding:
            return mode.surface_signs
        exp = mode.surface_signs.copy()
        for i, (kind, idx, side) in enumerate(mode.guard_ids):
            if kind != "surface":
                exp[i] = 1.0 if g_start[i] > 0 else -1.0
                if g_start[i] == 0.0:
                    exp[i] = -side
        return exp

    def _find_event(
        self,
        mode: SystemMode,
        W: np.ndarray,
        a: float,
        b: float,
        y_a: np.ndarray,
        y_b: np.ndarray,
        signs: tuple[int, ...],
        skip_surface: int | None,
        partial: bool,
    ) -> tuple[float, int, np.ndarray] | None:
        """First guard crossing in (a, b] of a step; returns (tau, guard row, state)."""
        if not mode.guards.size:
            return None
        g_a = mode.guards @ y_a
        expected = self._expected_signs(mode, signs, g_a, skip_surface)
        fas = (g_a * expected).tolist()
        fbs = ((mode.guards @ y_b) * expected).tolist()
        best: tuple[float, int] | None = None
        coeff_all = W @ mode.guards.T  # (K, n_guards): Taylor coefficients of each guard
        slopes = (coeff_all[1] * expected).tolist()  # d(guard)/dtau at the step start
        rates_b: np.ndarray | None = None  # guard slopes at the step end, when needed
        for i, (kind, idx, side) in enumerate(mode.guard_ids):
            fa, fb = fas[i], fbs[i]
            just_crossed = kind == "surface" and idx == skip_surface
            if fb >= 0.0 and not just_crossed and not (fa > 0.0 and slopes[i] < 0.0):
                continue  # on its side at both ends, not heading into the surface at the start
            e = expected[i]
            coeffs = coeff_all[:, i] * e
            if just_crossed:
                # The step starts on this surface (round-off may put it a hair on the old
                # side): a new crossing needs the guard to go positive and then negative.
                ts = a + (b - a) * SIXTEENTHS
                vals = (np.vander(ts, len(coeffs), increasing=True) @ coeffs).tolist()
                first_pos = next((q for q, v in enumerate(vals) if v > 0.0), None)
                if first_pos is None:
                    continue
                first_neg = next((q for q in range(first_pos + 1, len(vals)) if vals[q] < 0.0), None)
                if first_neg is None:
                    continue
                tau = poly_root(coeffs, float(ts[first_neg - 1]), float(ts[first_neg]), vals[first_neg - 1], vals[first_neg])
            elif fb >= 0.0:
                # both ends on the expected side: a swing through zero inside the step?
                # (slope into the surface at the start, out of it at the end)
                if rates_b is None:
                    rates_b = mode.guard_rates @ y_b
                if not rates_b[i] * e > 0.0:
                    continue
                ts = a + (b - a) * THIRTY_SECONDS
                vals = (np.vander(ts - a, len(coeffs), increasing=True) @ coeffs).tolist()
                first_neg = next((q for q, v in enumerate(vals) if v < 0.0), None)
                if first_neg is None:
                    continue
                lo_t = a if first_neg == 0 else float(ts[first_neg - 1])
                lo_v = fa if first_neg == 0 else vals[first_neg - 1]
                tau = poly_root(coeffs, lo_t - a, float(ts[first_neg]) - a, lo_v, vals[first_neg]) + a
            elif self.zero_finder == "exact" or kind == "exit":
                tau = poly_root(coeffs, a, b, max(fa, 0.0), fb)
            else:
                tau = self._approximate_time(mode, W, a, b, y_a, y_b)
            if best is None or tau < best[0]:
                best = (tau, i)
        if best is None:
            return None
        tau, i = best
        return tau, i, self._eval_stack(W, tau)

    def _approximate_time(self, mode: SystemMode, W: np.ndarray, a: float, b: float, y_a: np.ndarray, y_b: np.ndarray) -> float:
        """Thesis-style switching time: secant on Phi (Eq. 2.14), or the step end ('none')."""
        if self.zero_finder == "none":
            return b
        phi_a = self.sys.law_channel.condition_phi(y_a)
        phi_b = self.sys.law_channel.condition_phi(y_b)
        denom = abs(phi_a) + abs(phi_b)
        if denom == 0.0:
            return b
        return a + abs(phi_a) / denom * (b - a)

    def _handle_event(
        self,
        mode: SystemMode,
        signs: tuple[int, ...],
        gi: int,
        y_ev: np.ndarray,
        J: np.ndarray,
        want_jacobian: bool,
    ) -> tuple[tuple[int, ...], np.ndarray, int | None]:
        guard = mode.guard_ids[gi]
        new_signs = self._after_event(signs, guard, y_ev, mode)
        if want_jacobian:
            new_mode = self.sys.mode(new_signs)
            f_a = mode.M @ y_ev
            f_b = new_mode.M @ y_ev
            g = mode.guards[gi]
            denom = float(g @ f_a)
            if denom != 0.0 and self.zero_finder == "exact":
                J = (np.eye(NSTATE) + np.outer(f_b - f_a, g) / denom) @ J
        skip = guard[1] if guard[0] == "surface" else self.sys.sliding_surface(signs, guard[1])
        return new_signs, J, skip
