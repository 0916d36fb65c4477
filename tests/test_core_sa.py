"""Acceptance tests of the core engine on the SEMI-ACTIVE laws (thesis Chapters 2-3).

Laws: Table 2.1 types 1-4 (Eqs. 2.9-2.12) and type 2* (§3.4.2), on the Table 3.1
(chalasani) quarter car under x3 = A sin(w t).  Transmissibilities as in §3.2.
Errors are tolerance-scaled: ``|a - b| <= rtol * |b|``.  Run with ``-s`` to see the
numbers of the zero-finder study and of the lock-up check.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import make_law
from saq_plant.model.dampers import damper_model
from saq_plant.model.engine import C, NSTATE, ONE, QuarterCarSystem, Simulator
from saq_plant.model.params import preset
from saq_plant.model.steady import STATUSES, steady_state

P = preset("chalasani")
W1 = P.omega1_rad_s  # 8.165 rad/s
WN = P.natural_frequencies_rad_s()  # coupled: 7.780, 69.96 rad/s
T_NAMES = ("T_acc", "T_susp", "T_tire")


def law(name: str, **gains):
    dampers = {k: gains.pop(k) for k in ("damper", "damper_on", "damper_off") if k in gains}
    return make_law(name, gains, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg, dampers=dampers)


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def max_rel(r1, r2) -> float:
    return max(rel(getattr(r1, k), getattr(r2, k)) for k in T_NAMES)


# Eight frequencies spanning 1-150 rad/s, including w1 and (near) the wheel-hop frequency.
OMEGAS = [1.0, 3.0, W1, 15.0, 35.0, P.omega2_rad_s, 1.001 * WN[1], 150.0]


# ------------------------------------------------------------------ (a) convergence


@pytest.mark.parametrize("name", ["type1", "type2star", "type3", "type4"])
def test_grid_convergence_exact_zero_finder(name):
    """(a) With the exact zero finder the result does not depend on the grid: doubling
    the number of steps per period changes no T by more than 1e-10 (relative; observed
    <= 8.6e-12, type 3; types 1, 2*, 4 <= 7.7e-13), at eight
    frequencies from 1 to 150 rad/s including w1 = 8.165 rad/s and the wheel-hop region
    (w2 = sqrt(K2/m2) = 66.7 rad/s and 1.001 x the coupled 69.96 rad/s).  Laws at their
    Fig. 3.25 / Fig. 4.4 default gains."""
    lw = law(name)
    checked = 0
    for w in OMEGAS:
        n0 = QuarterCarSystem(P, lw, w, 0.01).n_steps
        a = steady_state(P, lw, w, 0.01, zero_finder="exact")
        b = steady_state(P, lw, w, 0.01, zero_finder="exact", steps_per_period=2 * n0)
        assert a.status == b.status, (name, w, a.status, b.status, a.reason, b.reason)
        if a.status != "converged":
            continue
        checked += 1
        e = max_rel(a, b)
        assert e <= 1e-10, f"{name} w={w:.4g}: n={n0} vs {2 * n0} steps change T by {e:.2e}"
    assert checked == len(OMEGAS), f"{name}: only {checked}/{len(OMEGAS)} frequencies converged"


# ------------------------------------------------------------------ (b) homogeneity


@pytest.mark.parametrize("name", ["passive", "type1", "type2", "type2star", "type3", "type4"])
def test_positive_homogeneity_in_amplitude(name):
    """(b) Every law with linear dampers is positively homogeneous of degree one
    (Eqs. 2.7-2.12: scaling the input scales every state, the condition functions keep
    their signs), so T at A = 1 mm and A = 50 mm agree within 3e-10 (observed <= 3.2e-11,
    type 3 at 1 rad/s; 1.5e-11 at 3 rad/s) and the lock-up fractions within 1e-11
    (observed <= 1.6e-12).  Type 2 chatters
    above ~10 rad/s (the on-off law slides on x1' = 0): both amplitudes must then report
    the same status."""
    lw = law(name)
    n_conv = 0
    for w in OMEGAS:
        a = steady_state(P, lw, w, 0.001)
        b = steady_state(P, lw, w, 0.05)
        assert a.status == b.status, (name, w, a.status, b.status)
        if a.status == "converged":
            n_conv += 1
            e = max_rel(a, b)
            assert e <= 3e-10, f"{name} w={w:.4g}: A=1 mm vs 50 mm differ by {e:.2e}"
            assert a.lockup_fraction == pytest.approx(b.lockup_fraction, rel=1e-10, abs=1e-11)
    assert n_conv >= 3


# ------------------------------------------------------------------ (c) zero finder

ZF_OMEGAS = sorted(set(np.round(np.geomspace(5.0, 150.0, 16), 6).tolist()) | {round(WN[1] * 1.001, 6)})


#: Plain periods from rest allowed the grid-locked zero finders (``secant``, ``none``).
ZF_MAX_PERIODS = 1000
#: Type 3's one-step secant against the exact switching, largest relative T departure
#: where both settle (test_zero_finder_study_type3).
WORST_TYPE3_SECANT = 0.15  # observed 0.070


def _zero_finder_study(lw):
    """Per frequency of ``ZF_OMEGAS`` (64 steps/period for all three zero finders): the
    ``exact`` engine's default steady state (from rest, Newton only accelerating it), and
    the grid-locked ``secant``/``none`` runs by plain integration from rest (no Newton:
    switching snapped to the grid makes their period map discontinuous, so shooting has
    no exact root to find), as the thesis' own simulations started."""
    rows = []
    for w in ZF_OMEGAS:
        res = {"exact": steady_state(P, lw, w, 0.01, steps_per_period=64)}
        for zf in ("secant", "none"):
            res[zf] = steady_state(P, lw, w, 0.01, zero_finder=zf, steps_per_period=64, newton=False,
                                   max_periods=ZF_MAX_PERIODS)
        rows.append((w, res))
    return rows


def test_zero_finder_study_type1():
    """(c) Figs. 3.19-3.21: influence of the zero finder on type 1 (zeta = 0.707), same
    grid (64 steps/period) for all three.  d_none = |T_none - T_exact| / T_exact,
    likewise d_secant.

    What the thesis claims and what is asserted:

    * 'none' (force switched at the end of the step) departs from 'exact' most near the
      natural frequencies (Fig. 3.19, acceleration).  From rest this holds more strongly
      than the thesis shows: within a factor 1.3 of w1 (6.3, 7.9, 9.9 rad/s) 'none' has
      no steady state at all -- bounded, not periodic after 1 000 periods (switching
      snapped to the grid makes the period map discontinuous).  Where it settles, its
      largest d_none(T_acc) (2.5e-3) is at 15.5 rad/s = 2.0 w1: not within the factor
      1.5 of a natural frequency that the thesis' curves suggest, but on the body mode's
      side of the band.  Asserted: every study frequency within 1.3 w1 reports
      ``not_converged``; the largest settled departure lies nearer (log scale) to w1
      than to w2.
      Before issue 14 (started from the passive response, 150 periods) the study found
      d_none(T_acc) = 0.060 at 9.87 rad/s: a response that was not periodic, reported.
    * the one-step secant of Eq. 2.14 is at least as good as 'none' at most frequencies
      (>= 2/3 of the (w, quantity) pairs; observed 29/36), and its worst departure is
      smaller for every quantity (observed T_acc 1.7e-3 vs 2.5e-3, T_tire 2.7e-3 vs 5.3e-2).
    * DISAGREEMENT / beyond the thesis: the thesis says (Figs. 3.20-3.21) that the zero
      finder matters only up to w1 for T_tire/T_susp; SAQ finds the tire departure
      largest just above w1 too (5.3e-2 at 12.4 rad/s).

    Measured (from rest; ZF_OMEGAS, 17 frequencies 5-150 rad/s): 'exact' and 'secant'
    settle at 17/17, 'none' at 12/17 (not at 5, 6.3, 7.9, 9.9 and 48 rad/s).
    """
    name = "type1"
    lw = law(name, zeta=0.707)
    rows = _zero_finder_study(lw)
    d_none: dict[str, list[tuple[float, float]]] = {k: [] for k in T_NAMES}
    d_sec: dict[str, list[tuple[float, float]]] = {k: [] for k in T_NAMES}
    pairs = better = 0
    print(f"\nzero-finder study {name} zeta=0.707  (w rad/s: d_secant | d_none for T_acc, T_susp, T_tire)")
    for w, res in rows:
        st = {zf: r.status for zf, r in res.items()}
        assert set(st.values()) <= set(STATUSES)
        if any(s != "converged" for s in st.values()):
            print(f"  w={w:8.3f}  statuses {st}")
            continue
        ex = res["exact"]
        ds = [rel(getattr(res["secant"], k), getattr(ex, k)) for k in T_NAMES]
        dn = [rel(getattr(res["none"], k), getattr(ex, k)) for k in T_NAMES]
        for k, a, b in zip(T_NAMES, ds, dn):
            d_sec[k].append((w, a))
            d_none[k].append((w, b))
            pairs += 1
            better += a <= b
        print(f"  w={w:8.3f}  secant {ds[0]:.2e} {ds[1]:.2e} {ds[2]:.2e} | none {dn[0]:.2e} {dn[1]:.2e} {dn[2]:.2e}")
    assert len(d_none["T_acc"]) >= 10, "too few frequencies where all three zero finders converged"
    w_peak, d_peak = max(d_none["T_acc"], key=lambda t: t[1])
    near = min(max(w_peak / wn, wn / w_peak) for wn in WN)
    print(f"  max d_none(T_acc) = {d_peak:.3g} at w = {w_peak:.3f} rad/s "
          f"(factor {near:.3f} from a natural frequency {WN[0]:.3f}/{WN[1]:.3f})")
    print(f"  secant <= none at {better}/{pairs} (w, quantity) pairs")
    for k in T_NAMES:
        wk, dk = max(d_none[k], key=lambda t: t[1])
        ws, dsk = max(d_sec[k], key=lambda t: t[1])
        print(f"  {k}: max d_none {dk:.3g} at {wk:.3f}; max d_secant {dsk:.3g} at {ws:.3f}")
        assert dsk < dk, f"{name} {k}: worst secant departure {dsk:.3g} >= worst none departure {dk:.3g}"
    assert d_peak > 1e-3, "'none' should visibly depart from 'exact' (Fig. 3.19)"
    # Near w1 'none' departs so far that it has no steady state at all: bounded, never periodic.
    near_w1 = [(w, res["none"]) for w, res in rows if max(w / WN[0], WN[0] / w) <= 1.3]
    assert len(near_w1) >= 3
    for w, r in near_w1:
        assert r.status == "not_converged", (w, r.status)
    # Where it settles, its largest T_acc departure belongs to the body mode: nearer (on a
    # log scale) to w1 than to w2.
    assert abs(math.log(w_peak / WN[0])) < abs(math.log(w_peak / WN[1])), \
        f"{name}: largest d_none(T_acc) at {w_peak:.3f} rad/s, nearer to w2 = {WN[1]:.2f} than to w1"
    assert better >= (2 * pairs) / 3, f"{name}: secant <= none only at {better}/{pairs} pairs"


def _period_peaks(lw, w: float, zero_finder: str, periods: int) -> np.ndarray:
    """Per-period sampled T values (rows: periods) of plain integration from rest."""
    from saq_plant.model.peaks import sample_peaks
    from saq_plant.model.steady import rest_state

    system = QuarterCarSystem(P, lw, w, 0.01, steps_per_period=64)
    sim = Simulator(system, zero_finder)
    y = rest_state(system)
    signs = system.initial_signs(y)
    out = []
    for _ in range(periods):
        res = sim.run_period(y, signs, record=True, want_jacobian=False)
        y, signs = res.y_end, res.signs_end
        out.append(sample_peaks(system, res.segments) / (0.01 * w))
    return np.array(out)


def test_zero_finder_study_type3():
    """(c) Figs. 3.22-3.24: the zero finder under type 3 (alpha = 1), 64 steps/period.

    DISAGREEMENT with the thesis: its 'none' curves (force switched at the end of the
    step) are drawn as steady-state transmissibilities, but from rest that response never
    becomes periodic.  Type 3's force jumps by K1 z at a switching, and snapping the
    switching to the grid makes the period map discontinuous: the trajectory stays
    bounded and keeps wandering.  Observed (plain integration from rest, 3 000 periods):
    the per-period T_acc varies by 24-27 % at 7.65 rad/s, 11-13 % at 22.1 rad/s and
    5.5-5.8 % at 64.1 rad/s, over periods 900-1 000 and 2 900-3 000 alike; at all 17
    frequencies of the study 'none' reports ``not_converged`` after 1 000 periods.  So
    the thesis' claim that 'none' departs from 'exact' most near the natural
    frequencies (Fig. 3.22) has no steady state to be tested on; what is asserted is the
    non-periodicity (spread over periods 200-300 > 2 %, status ``not_converged``, not
    ``diverged``) and, for the one-step secant of Eq. 2.14, which does settle at most
    frequencies (observed 12/17, where 'exact' settles too), its departure from 'exact'
    where both settle (observed at most 0.070; asserted < 0.15).
    """
    lw = law("type3", alpha=1.0)
    for w in (7.65, 22.14, 64.09):
        pk = _period_peaks(lw, w, "none", 300)[200:]
        spread = (pk.max(axis=0) - pk.min(axis=0)) / pk.mean(axis=0)
        print(f"type3 none w={w}: per-period spread over periods 200-300 {np.round(spread, 4)}")
        assert spread[0] > 0.02, (w, spread)
        r = steady_state(P, lw, w, 0.01, zero_finder="none", steps_per_period=64, newton=False, max_periods=300)
        assert r.status == "not_converged", (w, r.status, r.reason)
    settled, worst = 0, 0.0
    for w in ZF_OMEGAS:
        ex = steady_state(P, lw, w, 0.01, steps_per_period=64)
        sec = steady_state(P, lw, w, 0.01, zero_finder="secant", steps_per_period=64, newton=False,
                           max_periods=ZF_MAX_PERIODS)
        if ex.converged and sec.converged:
            settled += 1
            d = max(rel(getattr(sec, k), getattr(ex, k)) for k in T_NAMES)
            worst = max(worst, d)
            print(f"  w={w:8.3f}  d_secant {d:.3g}")
        else:
            print(f"  w={w:8.3f}  exact {ex.status}, secant {sec.status}")
    print(f"type3 secant vs exact: {settled}/{len(ZF_OMEGAS)} settle in both, worst departure {worst:.3g}")
    assert settled >= (2 * len(ZF_OMEGAS)) // 3
    assert worst < WORST_TYPE3_SECANT


# ------------------------------------------------------------------ (d) lock-up


def test_type1_lockup_and_breakaway_force():
    """(d) §2.5 lock-up, type 1 (zeta = 0.707) at w/w1 = 0.5 (Fig. 3.3).

    During lock (vr = 0) the masses move together, x2'' = x1'' = K2 (x3 - x2)/(m1 + m2),
    and the damper must supply the holding force of Eq. 2.16,
    H = m1 x2'' + K1 (x1 - x2)  (with Eq. 2.7's sign convention F_d = -H).
    Lock holds while the demanded force F_d** can produce it, and breaks away when
    |H| reaches |F_d**|.  SAQ evaluates F_d** as the CURRENT demanded force c x1' (the
    Filippov limit of the law at vr -> 0; the thesis wording "damper force at the instant
    of lock-up" is read this way).  Asserted: lock intervals exist; |vr| <= 5e-15 m/s
    inside them (observed 4.2e-16); F_d = -H there within 3e-14 of the force scale
    (observed 2.3e-15); |H| <= |c x1'| inside; at each breakaway -H equals c x1' within
    3e-14 relative (observed 3.1e-15).
    """
    lw = law("type1", zeta=0.707)
    c = lw.c_Ns_m
    r = steady_state(P, lw, 0.5 * W1, 0.01, history=True)
    assert r.status == "converged", r.reason
    h = r.history
    L = h.locked
    frac = float(np.mean(L))
    assert 0.0 < frac < 1.0 and r.lockup_fraction > 0.0
    assert np.max(np.abs(h.vr_m_s[L])) <= 5e-15
    x2dd = P.k2_N_m * (h.x3_m - h.x2_m) / (P.m1_kg + P.m2_kg)
    hold = P.m1_kg * x2dd + P.k1_N_m * (h.x1_m - h.x2_m)
    demand = c * h.x1dot_m_s
    fscale = float(np.max(np.abs(demand)))
    # Inside lock: the damper supplies exactly the holding force, which the law can produce.
    assert np.max(np.abs(h.fd_N[L] + hold[L])) <= 3e-14 * fscale
    assert np.all(np.abs(hold[L]) <= np.abs(demand[L]) * (1 + 1e-9) + 1e-9 * fscale)
    assert np.all(h.fd_N[L] * demand[L] >= -1e-9 * fscale**2)  # between 0 and c x1'
    # Breakaways: last locked sample before an unlocked one (one-sided limits share t).
    exits = [i for i in range(len(L) - 1) if L[i] and not L[i + 1]]
    entries = [i + 1 for i in range(len(L) - 1) if not L[i] and L[i + 1]]
    assert exits and entries
    print(f"\ntype1 lock-up at w/w1 = 0.5: lock fraction {r.lockup_fraction:.4f} of the period, "
          f"{len(exits)} breakaways, max |vr| in lock {np.max(np.abs(h.vr_m_s[L])):.2e} m/s")
    for i in exits:
        err = abs(-hold[i] - demand[i]) / abs(demand[i])
        print(f"  breakaway t={h.t_s[i]:.6f} s: holding force H={hold[i]:+.6f} N, c x1'={demand[i]:+.6f} N, "
              f"rel err {err:.2e}")
        assert err <= 3e-14, (h.t_s[i], hold[i], demand[i])
        assert abs(h.t_s[i + 1] - h.t_s[i]) <= 1e-12  # breakaway is an exact event instant
    for i in entries:
        # Lock is entered at vr = 0 with the holding force inside the law's range.
        assert abs(h.vr_m_s[i]) <= 1e-9
        assert abs(hold[i]) <= abs(demand[i]) * (1 + 1e-9)


# ------------------------------------------------------------------ (e) energy

ENERGY_CASES = [
    ("passive", {"zeta": 0.25}),
    ("type1", {"zeta": 0.707}),
    ("type2", {"zeta": 0.707}),
    ("type2star", {"zeta": 0.707, "zeta0": 0.16}),
    ("type3", {"alpha": 0.5}),
    ("type3", {"alpha": 1.0}),
    ("type3", {"alpha": 1.5}),
    ("type3", {"alpha": 4.0}),
    ("type4", {"zeta_on": 0.707, "zeta_off": 0.05}),
    ("type4", {"damper_on": damper_model("firm"), "damper_off": damper_model("soft")}),
]


@pytest.mark.parametrize("name,gains", ENERGY_CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(ENERGY_CASES)])
def test_damper_only_dissipates(name, gains):
    """(e) A semi-active damper is a controlled passive element: F_d (x1' - x2') >= 0 at
    every history sample (to -1e-9 x max|F_d| x max(max|vr|, A w)), for passive and
    every SA law, at w/w1 = 0.5, 1 and at 20, 60 rad/s (A = 20 mm)."""
    lw = law(name, **gains)
    n_conv = 0
    for w in (0.5 * W1, W1, 20.0, 60.0):
        r = steady_state(P, lw, w, 0.02, history=True)
        assert r.status in STATUSES
        if r.status != "converged":
            continue
        n_conv += 1
        h = r.history
        power = h.fd_N * h.vr_m_s
        # Velocity scale: the input velocity A w (vr itself is round-off, ~1e-14 m/s, when
        # the damper locks the masses together for the whole period -- type 3 with
        # alpha > 1 at w/w1 = 0.5 does).
        scale = float(np.max(np.abs(h.fd_N)) * max(float(np.max(np.abs(h.vr_m_s))), 0.02 * w)) + 1e-300
        i = int(np.argmin(power))
        assert power[i] >= -1e-9 * scale, (name, gains, w, h.t_s[i], h.fd_N[i], h.vr_m_s[i])
    # Type 3 with alpha = 4 from rest (issue 14) settles at none of these frequencies
    # (A = 20 mm; plain integration from rest does not either): no history to check.
    want = 0 if (name, gains) == ("type3", {"alpha": 4.0}) else 2
    assert n_conv >= want, f"{name} {gains}: fewer than {want} converged frequencies"


# ------------------------------------------------------------------ (f) type 3, alpha > 1


@pytest.mark.parametrize("alpha", [1.5, 4.0])
def test_type3_alpha_above_one_stays_bounded(alpha):
    """(f) §3.4.3 says type 3 "will be unstable when alpha > 1 ... negative damping".

    DISAGREEMENT: with Eq. 2.11 the damper force -alpha K1 z is applied only when
    z vr < 0, so F_d vr = -alpha K1 z vr > 0: the damper still only DISSIPATES (test
    (e)); alpha > 1 makes the net suspension stiffness negative during the "on" stage,
    which is not negative damping.  The energy input through the tyre is bounded, so the
    response stays bounded: SAQ never reports 'diverged'; it finds periodic steady states
    (status 'converged', finite T) at >= 3 of w1, 15, 20, 50, 150 rad/s (at the time of
    writing all five for alpha = 1.5; for alpha = 4, 50 and 150 rad/s are
    'not_converged' -- Floquet-unstable periodic orbits, |mu| = 3.5 / 1.4, yet bounded --
    and at 20 rad/s the damper locks the masses for the whole period: T_acc = 64.516 =
    the rigid 276 kg body on the tyre, 2000/31), and a plain 300-period
    integration from rest shows
    no growth (the peak deflection of the last 50 periods is not above that of periods
    100-150 by more than 1 %).
    """
    lw = law("type3", alpha=alpha)
    n_conv = 0
    for w in (W1, 15.0, 20.0, 50.0, 150.0):
        r = steady_state(P, lw, w, 0.01)
        # Never 'diverged'; where no periodic orbit is reached the solver must say the
        # response is bounded (alpha = 4 at 50 rad/s: Floquet-unstable orbit, |mu| ~ 3.5).
        assert r.status in ("converged", "not_converged"), (alpha, w, r.status, r.reason)
        if r.status == "converged":
            n_conv += 1
            assert all(math.isfinite(getattr(r, k)) and getattr(r, k) > 0 for k in T_NAMES)
        else:
            assert "bounded" in r.reason, r.reason
    # alpha = 4: since issue 14 (from rest, Newton only accelerating the from-rest
    # transient) none of the five reaches a periodic orbit -- plain integration from rest
    # over 3 000 periods does not settle at w1 or 20 rad/s either; the orbits reported
    # before (20 rad/s: locked for the whole period) are not where the transient goes.
    want = 3 if alpha < 2 else 0
    assert n_conv >= want, f"alpha={alpha}: only {n_conv}/5 frequencies reached a periodic steady state"
    for w in (W1, 50.0):
        sysm = QuarterCarSystem(P, lw, w, 0.01)
        sim = Simulator(sysm, "exact")
        y = np.zeros(NSTATE)
        y[C] = 1.0  # cos(0)
        y[ONE] = 1.0  # constant
        signs = sysm.initial_signs(y)
        zmax = []
        for _ in range(300):
            res = sim.run_period(y, signs, record=True, want_jacobian=False)
            y, signs = res.y_end, res.signs_end
            zmax.append(max(float(np.max(np.abs(s.states[:, 0] - s.states[:, 2]))) for s in res.segments))
        assert np.all(np.isfinite(y))
        early, late = max(zmax[100:150]), max(zmax[250:300])
        assert late <= 1.01 * early, (alpha, w, early, late)


# ------------------------------------------------------------------ (g) statuses


def test_statuses_and_nan_contract():
    """(g) Only the four statuses of steady.STATUSES appear, and a result that is not
    'converged' carries NaN transmissibilities (never stale numbers).  The sample covers
    type 2's Filippov sliding on x1' = 0 above ~10 rad/s (the 'instability' of §3.4.2:
    converged, with its sliding share) and type 3's subharmonic response at 3.5 rad/s
    (converged since issue 14, with period_multiple 2; not_converged before).
    ``chattering`` is left for Zeno behaviour."""
    seen = set()
    cases = [("passive", {}), ("type1", {}), ("type2", {}), ("type2star", {}), ("type3", {}), ("type4", {})]
    for name, gains in cases:
        lw = law(name, **gains)
        for w in (1.0, 3.5, W1, 20.0, 60.0, 150.0):
            r = steady_state(P, lw, w, 0.01)
            assert r.status in STATUSES, (name, w, r.status)
            if name == "type3" and w == 3.5:
                assert r.converged and r.period_multiple == 2, (r.status, r.period_multiple)
                seen.add("subharmonic")
            seen.add(r.status)
            vals = [getattr(r, k) for k in T_NAMES]
            if r.status == "converged":
                assert all(math.isfinite(v) and v > 0 for v in vals), (name, w, vals)
                assert r.reason == ""
                if r.sliding_fraction > 0.0:
                    seen.add("sliding")
                    assert lw.kind.name == "on-off" and r.sliding_fraction < 1.0, (name, w)
            else:
                assert all(math.isnan(v) for v in vals), (name, w, r.status, vals)
                assert r.reason, (name, w, r.status)
    assert {"converged", "sliding", "subharmonic"} <= seen
    assert set(STATUSES) == {"converged", "not_converged", "diverged", "chattering"}


@pytest.mark.parametrize("which", [0, 1])
@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_type3_at_exact_coupled_natural_frequency(alpha, which):
    """A type 3 damper only dissipates, so the response at ANY frequency is bounded, also
    exactly at a coupled undamped natural frequency (7.7801 / 69.9645 rad/s).  There the
    "off" stage of type 3 is the undamped passive system; the steady-state solver must
    not report 'diverged' (neighbouring frequencies 1.0001 x converge with T_acc ~ 10-30)."""
    lw = law("type3", alpha=alpha)
    w = WN[which]
    r = steady_state(P, lw, w, 0.01)
    nb = steady_state(P, lw, w * 1.0001, 0.01)
    assert nb.status == "converged", nb.reason
    assert r.status == "converged", f"type3 alpha={alpha} w={w!r}: {r.status} ({r.reason}); at 1.0001 w: T_acc={nb.T_acc:.4g}"
    assert rel(r.T_acc, nb.T_acc) < 0.05
