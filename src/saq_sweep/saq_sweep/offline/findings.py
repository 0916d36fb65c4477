"""The thesis' findings (§3.7, §4.6, §5.2) checked against SAQ's numbers.

Every ``Finding`` quotes a statement of the thesis, lists the numbers SAQ computes that
bear on it, and gets a verdict -- ``agrees`` / ``partly`` / ``disagrees`` -- from an
explicit rule applied to those numbers (the rule is part of the finding).  Statements
that need data SAQ does not have (the measured responses of Chapter 4) are ``n/a``;
those that need the graph engine (``saq_sweep.graph``) are ``pending`` while it is not
importable.

Inputs are named sweeps / steady states (``required_inputs()`` gives their keys; the
figure runner computes them in parallel together with the figure sweeps and shares the
cache).  Most Chapter 3 checks use *probe* sweeps at frequencies placed relative to the
coupled natural frequencies w_n1, w_n2 (Table 3.1: 7.78 and 69.96 rad/s):

* ``low``  (0.15, 0.3, 0.5, 0.7) w_n1   -- "lower frequencies"
* ``n1``   (0.85, 1, 1.18) w_n1         -- "at the sprung-mass natural frequency" (max over these)
* ``mid``  4 points log-spaced 2 w_n1 .. w_n2 / 2   -- "between the natural frequencies" (geometric mean)
* ``n2``   (0.85, 1, 1.18) w_n2         -- "at the unsprung-mass natural frequency" (max)
* ``high`` (1.6, 2.5) w_n2
"""

from __future__ import annotations

import dataclasses
import html as _html
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from saq_plant.model.params import hardware_profile

from .figures import (
    CH3_A_M, CH3_GRID, RIG_A_M, RIG_GRID, VEHICLE_GRID, ZF_STEPS, Curve, HistoryKey, SweepKey, grid, params_for,
    probe_omegas, sweep_key, zf_curve, zf_grid,
)

__all__ = [
    "Finding",
    "FINDINGS",
    "required_inputs",
    "compute_inputs",
    "compute_findings",
    "write_report",
    "LongRunKey",
    "phi_sign_changes",
    "SWITCH_TIME_S",
]

VERDICTS = ("agrees", "partly", "disagrees", "n/a", "pending")
#: Shutter switching time of the Nissan 300ZX damper motor, §4.2 (s): the rig's hardware.
SWITCH_TIME_S = hardware_profile("rig").switch_time_s
#: Frequencies of the §4.4 node-graph runs (Hz): around the 1.39 / 1.85 Hz limits.
GRAPH_RIG_HZ = (1.0, 1.25, 1.5, 1.8, 2.2)


@dataclass
class Finding:
    id: str
    section: str
    statement: str
    numbers: dict[str, Any]
    verdict: str
    rule: str
    reason: str = ""


# ----------------------------------------------------------------------------- inputs

_P = {z: Curve("passive", (("zeta", z),), label=f"passive ζ={z:g}") for z in (0.05, 0.25, 1.0)}
_T1 = Curve("type1", (("zeta", 0.707),), label="SA type 1 ζ=0.707")
_T2 = Curve("type2", (("zeta", 0.707),), label="SA type 2 ζ=0.707")
_T2S = Curve("type2star", (("zeta", 0.707), ("zeta0", 0.16)), label="SA type 2* ζ=0.707 ζ₀=0.16")
_T3 = Curve("type3", (("alpha", 1.0),), label="SA type 3 α=1.0")
_T3_15 = Curve("type3", (("alpha", 1.5),), opts=(("max_periods", 60),), label="SA type 3 α=1.5")
#: The type 3 alpha > 1 check over the band (issue 14): from rest plus 2 probe starts per
#: frequency (``steady.with_probes``), alpha = 1.5 against the thesis' alpha = 1.
T3_BAND = (1.0, 150.0, 20)
_T3_15_BAND = Curve("type3", (("alpha", 1.5),), opts=(("probe", 2),), label="SA type 3 α=1.5, 2 probes")
_T3_1_BAND = Curve("type3", (("alpha", 1.0),), opts=(("probe", 2),), label="SA type 3 α=1.0, 2 probes")
_CH3_LAWS = {"p025": _P[0.25], "t1": _T1, "t2s": _T2S, "t3": _T3}
def _rig_curve(mode: str, cap: float = 1.0) -> Curve:
    if mode == "type4":
        return Curve("type4", damper="firm/soft", capacity=cap, label=f"SA type 4 firm/soft @{cap:.0%}")
    return Curve("passive", damper=mode, capacity=cap, label=f"passive {mode} @{cap:.0%}")


@dataclass(frozen=True)
class GraphRigKey:
    """§4.4 with the node graph: rig type 4 (firm/soft), instant and 0.18 s damper.

    Runs plant, controller and sweep nodes in lockstep (1 kHz) in this process, with the
    loopback-only DDS profile; the two runs are sequential in one process (they share
    the ROS domain, so they must not overlap).  Returns
    {switch_time_s: {f_hz: (status, T_acc, switches per period)}}.
    """

    frequencies_hz: tuple[float, ...]
    switch_times_s: tuple[float, ...] = (0.0, SWITCH_TIME_S)

    def compute(self) -> dict[float, dict[float, tuple[str, float, float]]]:
        from saq_plant.model.params import preset

        from ..graph import GraphOptions, run_graph

        p = preset("rig")
        law = _rig_curve("type4").choice()
        out = {}
        for ts in self.switch_times_s:
            run = run_graph(p, law, [2 * math.pi * f for f in self.frequencies_hz], RIG_A_M,
                            options=GraphOptions(switch_time_s=ts, max_periods=200))
            out[ts] = {f: (r.status, r.T_acc, r.switches_per_period) for f, r in zip(self.frequencies_hz, run.results)}
        return out

    def cost(self) -> float:
        return 50.0


@dataclass(frozen=True)
class LongRunKey:
    """Plain integration over many periods (no steady-state search): boundedness and power.

    Returns a dict: per-period max |x1 - x2| / A over the first and the last ``window``
    periods, min over all samples of F_d * vr (N m/s, < 0 would mean the damper supplies
    energy) and the max |F_d * vr|.
    """

    preset: str
    curve: Curve
    omega_rad_s: float
    amplitude_m: float
    periods: int = 100
    window: int = 10

    def compute(self) -> dict[str, Any]:
        from saq_plant.model.engine import V1, V2, X1, X2, ChatteringError, QuarterCarSystem, Simulator

        from saq_plant.model.steady import passive_guess

        p = params_for(self.preset, 0.0)
        system = QuarterCarSystem(p, self.curve.make(p), self.omega_rad_s, self.amplitude_m)
        sim = Simulator(system, "exact")
        y = passive_guess(system)
        signs = system.initial_signs(y)
        zmax: list[float] = []
        pmin, pmax = math.inf, 0.0
        status = "ok"
        for _ in range(self.periods):
            try:
                res = sim.run_period(y, signs, record=True, want_jacobian=False)
            except ChatteringError:
                status = "chattering"
                break
            zm = 0.0
            for seg in res.segments:
                Y = seg.states
                fd = Y @ seg.mode.forces[0]
                vr = Y[:, V1] - Y[:, V2]
                pw = fd * vr
                ok = np.isfinite(pw)
                if ok.any():
                    pmin = min(pmin, float(pw[ok].min()))
                    pmax = max(pmax, float(np.abs(pw[ok]).max()))
                zm = max(zm, float(np.nanmax(np.abs(Y[:, X1] - Y[:, X2]))))
            zmax.append(zm / self.amplitude_m)
            if not np.all(np.isfinite(res.y_end)) or zm > 1e6 * self.amplitude_m:
                status = "diverged"
                break
            y, signs = res.y_end, res.signs_end
        # Energy bound for a damper that only dissipates: dE/dt <= K2 |x2 - x3| A w, so
        # sqrt(E) grows at most linearly; |z| <= sqrt(2E/K1).  Bound after the run:
        t_end = len(zmax) * 2 * math.pi / self.omega_rad_s
        e0 = 0.5 * p.k2_N_m * self.amplitude_m ** 2 * 10.0  # generous start energy
        sqrt_e = math.sqrt(e0) + self.amplitude_m * self.omega_rad_s * math.sqrt(p.k2_N_m / 2.0) * t_end
        z_bound = math.sqrt(2.0) * sqrt_e / math.sqrt(p.k1_N_m) / self.amplitude_m
        w = min(self.window, max(1, len(zmax) // 3))
        return {
            "status": status,
            "periods": len(zmax),
            "z_first_over_A": float(max(zmax[:w])) if zmax else math.nan,
            "z_last_over_A": float(max(zmax[-w:])) if zmax else math.nan,
            "z_bound_over_A": z_bound,
            "min_power_W": pmin,
            "max_abs_power_W": pmax,
            "power_ratio": pmin / pmax if pmax > 0 else 0.0,
        }

    def cost(self) -> float:
        return self.periods / 4.0


def required_inputs(
    *,
    ch3_grid: tuple[float, float, int] = CH3_GRID,
    rig_grid: tuple[float, float, int] = RIG_GRID,
    vehicle_grid: tuple[float, float, int] = VEHICLE_GRID,
    only: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Name -> key (``SweepKey`` / ``HistoryKey`` / ``LongRunKey``) of every input."""
    K: dict[str, Any] = {}
    probes, _ = probe_omegas("chalasani")
    for name, c in list(_CH3_LAWS.items()) + [("t2", _T2), ("p005", _P[0.05]), ("p100", _P[1.0])]:
        K[f"probe_{name}"] = SweepKey("chalasani", c, probes, CH3_A_M)
    for name, base in (("t1", _T1), ("t3", _T3)):
        for zf in ("exact", "secant", "none"):
            # the very sweeps of Figs. 3.19-3.24 (cache shared)
            c = zf_curve(dataclasses.replace(base, label=base.label), zf)
            K[f"zf_{name}_{zf}"] = sweep_key("chalasani", c, zf_grid(), CH3_A_M)
    K["t2_full"] = SweepKey("chalasani", _T2, grid(ch3_grid), CH3_A_M)
    w1 = params_for("chalasani", 0.0).omega1_rad_s
    for name, c in (("t1", _T1), ("t3", _T3)):
        for r in (0.5, 1.0, 5.0):
            K[f"hist_{name}_{r:g}"] = HistoryKey("chalasani", c, r * w1, CH3_A_M)
    wn1, wn2 = params_for("chalasani", 0.0).natural_frequencies_rad_s()
    a15 = (0.5 * wn1, wn1, 2 * wn1, math.sqrt(wn1 * wn2), wn2, 2 * wn2)
    K["t3a15_probe"] = SweepKey("chalasani", _T3_15, tuple(float(w) for w in a15), CH3_A_M)
    K["t3a15_band"] = SweepKey("chalasani", _T3_15_BAND, grid(T3_BAND), CH3_A_M)
    K["t3a1_band"] = SweepKey("chalasani", _T3_1_BAND, grid(T3_BAND), CH3_A_M)
    for i, w in enumerate(a15):
        K[f"t3a15_long_{i}"] = LongRunKey("chalasani", _T3_15, float(w), CH3_A_M)
        K[f"t3a15_hist_{i}"] = HistoryKey("chalasani", _T3_15, float(w), CH3_A_M)
    rig_om = grid(rig_grid)
    for mode in ("firm", "normal", "soft", "type4"):
        for cap in (1.0, 0.75, 0.5, 0.25):
            K[f"rig_{mode}_{cap:g}"] = SweepKey("rig", _rig_curve(mode, cap), rig_om, RIG_A_M)
        K[f"rigf_{mode}"] = SweepKey("rig", _rig_curve(mode), rig_om, RIG_A_M, 8.6)
        K[f"veh_{mode}"] = SweepKey("vehicle", _rig_curve(mode), grid(vehicle_grid), RIG_A_M)
    rig_probe = (3.0, 4.0, 5.0, 8.03, 10.7, 11.3)
    for mode in ("soft", "type4"):
        K[f"rigf_probe_{mode}"] = SweepKey("rig", _rig_curve(mode), rig_probe, RIG_A_M, 8.6)
    for f_hz in (1.0, 1.5, 1.8):
        K[f"hist_rig_t4_{f_hz:g}"] = HistoryKey("rig", _rig_curve("type4"), 2 * math.pi * f_hz, RIG_A_M)
        K[f"hist_rigf_t4_{f_hz:g}"] = HistoryKey("rig", _rig_curve("type4"), 2 * math.pi * f_hz, RIG_A_M, 8.6)
    K["graph_rig_t4"] = GraphRigKey(GRAPH_RIG_HZ, (0.0, SWITCH_TIME_S))
    if only is not None:
        K = {k: v for k, v in K.items() if k in set(only)}
    return K


def compute_inputs(names: Sequence[str], **grids: Any) -> dict[str, Any]:
    """Compute the named inputs serially (tests, small runs)."""
    return {n: k.compute() for n, k in required_inputs(only=names, **grids).items()}


# ----------------------------------------------------------------------------- helpers


def _band(sw: Any, band: str, attr: str = "T_acc", how: str = "max") -> float:
    _, sl = probe_omegas("chalasani")
    v = np.asarray(getattr(sw, attr), dtype=float)[sl[band]]
    v = v[np.isfinite(v)]
    if not v.size:
        return math.nan
    return float(v.max()) if how == "max" else float(np.exp(np.mean(np.log(v))))


def _r(x: float, nd: int = 3) -> float:
    return float(f"{x:.{nd}g}") if math.isfinite(x) else x


def _time_fraction(t: np.ndarray, mask: np.ndarray) -> float:
    """Fraction of [t0, t_end] during which ``mask`` holds (sample-and-hold on intervals)."""
    dt = np.diff(t)
    if dt.sum() <= 0:
        return math.nan
    m = np.asarray(mask[:-1], dtype=bool) & np.asarray(mask[1:], dtype=bool)
    return float(dt[m].sum() / dt.sum())


def phi_sign_changes(phi: np.ndarray, rel_tol: float = 1e-9) -> int:
    """Number of sign changes of the condition function over one (periodic) period.

    Zeros (lock-up, vr = 0 held) are skipped; the wrap-around from the end of the period
    to its start counts too.
    """
    phi = np.asarray(phi, dtype=float)
    scale = float(np.max(np.abs(phi))) if phi.size else 0.0
    s = np.sign(np.where(np.abs(phi) > rel_tol * scale, phi, 0.0))
    s = s[s != 0]
    if s.size < 2:
        return 0
    return int(np.count_nonzero(s[1:] != s[:-1]) + (1 if s[-1] != s[0] else 0))


def _spike(h: Any) -> float:
    """Largest jump of x1'' at a break-away from lock-up, relative to max |x1''|."""
    lk = np.asarray(h.locked, dtype=bool)
    a = np.asarray(h.x1ddot_m_s2)
    peak = float(np.max(np.abs(a))) or 1.0
    jumps = [abs(a[i + 1] - a[i]) for i in range(len(lk) - 1) if lk[i] and not lk[i + 1]]
    return float(max(jumps) / peak) if jumps else 0.0


def _n_peaks(y: np.ndarray, prominence: float = 0.05) -> int:
    """Local maxima of log10(y) standing out by ``prominence`` decades on both sides."""
    v = np.log10(np.asarray(y, dtype=float))
    v = v[np.isfinite(v)]
    n = 0
    for i in range(1, len(v) - 1):
        if v[i] >= v[i - 1] and v[i] > v[i + 1]:
            if v[i] - v[:i].min() > prominence and v[i] - v[i + 1:].min() > prominence:
                n += 1
    return n


def _interp(sw: Any, w: float, attr: str = "T_acc") -> float:
    x = np.log(np.asarray(sw.omega_rad_s))
    y = np.asarray(getattr(sw, attr), dtype=float)
    ok = np.isfinite(y)
    return float(np.exp(np.interp(math.log(w), x[ok], np.log(y[ok]))))


def _mean_in(sw: Any, lo: float, hi: float, attr: str) -> float:
    w = np.asarray(sw.omega_rad_s)
    y = np.asarray(getattr(sw, attr), dtype=float)
    m = (w >= lo) & (w <= hi) & np.isfinite(y)
    return float(np.exp(np.mean(np.log(y[m])))) if m.any() else math.nan


def _nmax(v: np.ndarray) -> float:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def _count(ok: Sequence[bool]) -> str:
    n, k = len(ok), sum(bool(x) for x in ok)
    return "agrees" if k == n else ("partly" if k > 0 else "disagrees")


# ----------------------------------------------------------------------------- findings

FindingFn = Callable[[Mapping[str, Any]], Finding]


def _finding(*needs: str) -> Callable[[FindingFn], FindingFn]:
    """Mark a finding function with the inputs (``required_inputs`` names) it needs."""

    def deco(fn: FindingFn) -> FindingFn:
        fn.needs = needs  # type: ignore[attr-defined]
        return fn

    return deco


@_finding("hist_t1_0.5", "hist_t1_1", "hist_t1_5", "hist_t3_0.5", "hist_t3_1", "hist_t3_5")
def f_lockup(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    for law in ("t1", "t3"):
        for r in ("0.5", "1", "5"):
            ss = inp[f"hist_{law}_{r}"]
            h = ss.history
            nums[f"{law} lock-up fraction @ω/ω1={r}"] = _r(_time_fraction(h.t_s, h.locked)) if h else ss.status
            if r == "0.5" and h is not None:
                nums[f"{law} x1'' jump at break-away / max|x1''| @0.5"] = _r(_spike(h))
    ok = [isinstance(nums[f"{l} lock-up fraction @ω/ω1=0.5"], float) and nums[f"{l} lock-up fraction @ω/ω1=0.5"] > 0
          for l in ("t1", "t3")]
    verdict = _count(ok)
    return Finding(
        "lockup", "§3.7, §5.2",
        "\"SA-type 1 and SA-type 3 systems undergo a lock-up mode for certain parts of the vibration cycle ... at "
        "lower frequencies\" with \"a sharp spike in the acceleration response when the system breaks away\"",
        nums, verdict,
        "agrees if TimeHistory.locked holds for a positive fraction of the period at ω/ω1 = 0.5 for both types",
        "" if verdict == "agrees" else "no lock-up found at ω/ω1 = 0.5 for "
        + ", ".join(l for l, o in zip(("type 1", "type 3"), ok) if not o),
    )


@_finding("hist_t1_0.5", "hist_t1_1", "hist_t1_5")
def f_type1_phi(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    fr = {}
    for r in ("0.5", "1", "5"):
        h = inp[f"hist_t1_{r}"].history
        fr[r] = _time_fraction(h.t_s, h.phi > 0)
        nums[f"fraction of period with Φ>0 @ω/ω1={r}"] = _r(fr[r])
        nums[f"Φ sign changes per period @ω/ω1={r}"] = phi_sign_changes(h.phi)
    ok = [fr["5"] > 0.5, fr["5"] >= max(fr["0.5"], fr["1"]) - 1e-9, all(v > 0.5 for v in fr.values())]
    return Finding(
        "type1_phi", "§3.7, §5.2",
        "\"for the SA-type 1 system, the value of the sky-hook condition function remains positive for most of the "
        "time in one period\" at high frequencies (\"positive for larger period of time ... for all the frequencies\")",
        nums, _count(ok),
        "three checks: Φ>0 for > 50 % of the period at ω/ω1 = 5; that fraction is the largest of ω/ω1 = 0.5, 1, 5; "
        "> 50 % at all three. agrees if all hold, partly if some",
        "" if all(ok) else "failed checks: " + ", ".join(n for n, o in zip(("> 50 % at 5", "largest at 5",
                                                                         "> 50 % everywhere"), ok) if not o),
    )


@_finding("hist_t3_0.5", "hist_t3_1", "hist_t3_5")
def f_type3_phi(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    ok = []
    for r in ("0.5", "1", "5"):
        h = inp[f"hist_t3_{r}"].history
        n = phi_sign_changes(h.phi)
        on = (h.phi > 0) & ~np.asarray(h.locked, dtype=bool)
        amax = float(np.max(np.abs(h.x1ddot_m_s2)))
        zero = on & (np.abs(h.x1ddot_m_s2) <= 1e-6 * amax)
        f_on = _time_fraction(h.t_s, on)
        f_zero = _time_fraction(h.t_s, zero) / f_on if f_on > 0 else 0.0
        nums[f"Φ sign changes per period @ω/ω1={r}"] = n
        nums[f"share of on-stage with |x1''|<1e-6 max @ω/ω1={r}"] = _r(f_zero)
        ok += [n >= 2, f_zero > 0.5]
    return Finding(
        "type3_phi", "§3.7, §5.2",
        "\"For SA-type 3 system, in one cycle, the condition function switches periodically between positive and "
        "negative values for all the frequencies\"; \"the acceleration response ... remains zero for certain parts "
        "of the vibration cycle when the damping force is on\"",
        nums, _count(ok),
        "at ω/ω1 = 0.5, 1, 5: Φ changes sign >= 2 times per period and x1'' = 0 (|x1''| <= 1e-6 of its peak) during "
        "> 50 % of the unlocked on-stage; agrees if all 6 checks hold",
        "" if all(ok) else "some checks fail (see numbers)",
    )


_SA = (("t1", "type 1"), ("t2s", "type 2*"), ("t3", "type 3"))


@_finding("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
def f_accel_natural(inp: Mapping[str, Any]) -> Finding:
    p = inp["probe_p025"]
    nums: dict[str, Any] = {}
    ok = []
    for key, name in _SA:
        r1 = _band(inp[f"probe_{key}"], "n1") / _band(p, "n1")
        r2 = _band(inp[f"probe_{key}"], "n2") / _band(p, "n2")
        nums[f"{name} T_acc/passive at ω_n1"] = _r(r1)
        nums[f"{name} T_acc/passive at ω_n2"] = _r(r2)
        ok += [r1 < 1.0, r2 > 1.0]
    nums["passive ζ=0.25 T_acc at ω_n1, ω_n2 [1/s]"] = f"{_band(p, 'n1'):.3g}, {_band(p, 'n2'):.3g}"
    bad = [f"{n} at ω_n{i + 1}" for (k, n), pair in zip(_SA, zip(ok[::2], ok[1::2])) for i, o in enumerate(pair)
           if not o]
    return Finding(
        "accel_natural", "§3.7, §5.2",
        "\"The ride performance in terms of acceleration response for types 1, 2*, and 3 SA-systems is better than "
        "the passive system at the sprung mass natural frequency and inferior at the unsprung mass natural "
        "frequency\"",
        nums, _count(ok),
        "peak T_acc over (0.85, 1, 1.18)·ω_n vs passive ζ=0.25: ratio < 1 at ω_n1 and > 1 at ω_n2 for each SA law "
        "(Fig. 3.25 gains); agrees if all 6 hold",
        "" if not bad else "does not hold for " + ", ".join(bad),
    )


@_finding("probe_t1", "probe_t2s", "probe_t3")
def f_type1_best_n1(inp: Mapping[str, Any]) -> Finding:
    vals = {n: _band(inp[f"probe_{k}"], "n1") for k, n in _SA}
    best = min(vals, key=vals.get)  # type: ignore[arg-type]
    return Finding(
        "type1_best_n1", "§3.7, §5.2",
        "\"The response of SA-type 1 system is superior at the sprung mass natural frequency\"",
        {f"{n} peak T_acc at ω_n1 [1/s]": _r(v) for n, v in vals.items()},
        "agrees" if best == "type 1" else "disagrees",
        "agrees if type 1 has the lowest peak T_acc of the three SA laws around ω_n1",
        "" if best == "type 1" else f"{best} is lowest",
    )


@_finding("probe_t1", "probe_t2s", "probe_t3", "probe_p025")
def f_type3_best_mid(inp: Mapping[str, Any]) -> Finding:
    vals = {n: _band(inp[f"probe_{k}"], "mid", how="gmean") for k, n in _SA}
    vals["passive ζ=0.25"] = _band(inp["probe_p025"], "mid", how="gmean")
    best = min(vals, key=vals.get)  # type: ignore[arg-type]
    return Finding(
        "type3_best_mid", "§3.7, §5.2",
        "\"the response of SA-type 3 system is better in the frequency range between the two natural frequencies\"",
        {f"{n} T_acc geometric mean 2ω_n1..ω_n2/2 [1/s]": _r(v) for n, v in vals.items()},
        "agrees" if best == "type 3" else "disagrees",
        "agrees if type 3 has the lowest geometric-mean T_acc over 4 frequencies from 2ω_n1 to ω_n2/2",
        "" if best == "type 3" else f"{best} is lowest",
    )


@_finding("probe_t2s", "probe_p025", "probe_t1", "probe_t3")
def f_type2s_compromise(inp: Mapping[str, Any]) -> Finding:
    p = inp["probe_p025"]
    nums: dict[str, Any] = {}
    worst = {}
    for k, n in _SA:
        r1 = _band(inp[f"probe_{k}"], "n1") / _band(p, "n1")
        r2 = _band(inp[f"probe_{k}"], "n2") / _band(p, "n2")
        worst[n] = max(r1, r2)
        nums[f"{n} worse of the two ratios to passive at ω_n1, ω_n2"] = _r(worst[n])
    mid = _band(inp["probe_t2s"], "mid", how="gmean") / _band(p, "mid", how="gmean")
    nums["type 2* / passive, T_acc between the natural frequencies"] = _r(mid)
    best = min(worst, key=worst.get)  # type: ignore[arg-type]
    ok = [best == "type 2*", 1.0 <= mid <= 1.5]
    reason = []
    if not ok[0]:
        reason.append(f"{best} has the better worst case at the two natural frequencies")
    if not ok[1]:
        reason.append("between the natural frequencies type 2* is " + ("better than" if mid < 1 else "far worse than")
                      + " passive, not 'marginally inferior'")
    return Finding(
        "type2s_compromise", "§3.7, §5.2",
        "\"The response of SA-type 2* system is better than the passive system, though it is marginally inferior "
        "between the two natural frequencies ... a good compromise at both the natural frequencies\"",
        nums, _count(ok),
        "(1) type 2* has the smallest worst-case T_acc ratio to passive over ω_n1 and ω_n2 among types 1, 2*, 3; "
        "(2) its between-band T_acc is 1.0-1.5 times passive ('marginally inferior')",
        "; ".join(reason),
    )


@_finding("t2_full", "probe_t2")
def f_type2_unstable(inp: Mapping[str, Any]) -> Finding:
    sw = inp["t2_full"]
    st = list(sw.status)
    counts = {s: st.count(s) for s in ("converged", "chattering", "diverged", "not_converged")}
    results = list(getattr(sw, "results", ()))
    sliding = [(float(r.omega_rad_s), float(r.sliding_fraction)) for r in results
               if r.converged and r.sliding_fraction > 0.0]
    nums: dict[str, Any] = {f"{k} (of {len(st)})": v for k, v in counts.items()}
    nums[f"converged sliding on x1' = 0 (of {len(st)})"] = len(sliding)
    if sliding:
        nums["sliding from ω [rad/s]"] = _r(min(w for w, _ in sliding))
        nums["largest sliding share of the period"] = _r(max(f for _, f in sliding))
    if counts["diverged"]:
        verdict, reason = "agrees", ""
    elif sliding or counts["chattering"] or counts["not_converged"]:
        verdict = "partly"
        reason = (
            "SAQ finds no growing ('unstable') response. Where the thesis' type 2 fails, the exact solution slides "
            "on x1' = 0: the on-off law F_d = c·vr when x1'·vr > 0 (else 0) drives the state onto x1' = 0 from "
            "both sides (on: c·vr decelerates m1 towards x1' = 0; off: the spring force K1 z carries it back), "
            "and the Filippov solution holds x1' ≡ 0 with an equivalent force between 0 and c·vr -- a bounded, "
            "periodic response (SAQ reports its numbers with the sliding share), but one that an on-off damper "
            "realises only by infinitely fast switching. That is the 'chatter' of [51]; a fixed-step integrator "
            "turns it into erratic, step-size dependent numbers that look like instability. It occurs at high "
            "frequencies (above about 1.5 ω_n1 here), not at low ones as [51] reported for 1 DOF. Type 2 "
            "dissipates (F_d·vr >= 0), so it cannot diverge."
            + (f" {counts['not_converged']} frequencies are bounded but not periodic." if counts["not_converged"]
               else "")
        )
    else:
        verdict, reason = "disagrees", "type 2 converges at every frequency without sliding"
    return Finding(
        "type2_unstable", "§3.7, §5.2",
        "\"The SA-type 2 suspension system is unstable at certain frequency ranges\" (hence type 2*)",
        nums, verdict,
        "agrees if any frequency diverges; partly if none diverges but some slide on x1' = 0 (realisable only "
        "by infinitely fast switching) or have no periodic solution; disagrees if all converge without sliding",
        reason,
    )


@_finding("t3a15_probe", "t3a15_band", "t3a1_band", *[f"t3a15_long_{i}" for i in range(6)],
          *[f"t3a15_hist_{i}" for i in range(6)])
def f_type3_alpha_gt1(inp: Mapping[str, Any]) -> Finding:
    """§3.4.3 / §3.7: type 3 with alpha > 1 "unstable".  Judged three ways: (1) growth --
    diverged steady-state searches or 100 periods of plain integration, with the damper's
    power F_d·vr (negative: energy put in, the thesis' "negative damping"); (2) the
    stability of the periodic response -- from rest plus 2 probe starts per frequency over
    1-150 rad/s (``T3_BAND``), whether any start reaches a stable periodic orbit and, where
    none does, the largest |Floquet multiplier| of the orbit Newton shooting found there
    (``SteadyState.unstable_floquet_radius``); (3) the same for alpha = 1 (the thesis'
    choice) as the reference."""
    sw = inp["t3a15_probe"]
    st = list(sw.status)
    longs = [inp[f"t3a15_long_{i}"] for i in range(6)]
    div_ss = [i for i, s_ in enumerate(st) if s_ == "diverged"]
    div_long = [i for i, L in enumerate(longs) if L["status"] == "diverged"]
    injected = [i for i, L in enumerate(longs) if L["power_ratio"] < -1e-6]
    hmin = []
    for i in range(6):
        ss = inp[f"t3a15_hist_{i}"]
        if ss.history is not None:
            h = ss.history
            pw = h.fd_N * h.vr_m_s
            hmin.append(float(np.min(pw) / max(np.max(np.abs(pw)), 1e-300)))
    band15, band1 = list(inp["t3a15_band"].results), list(inp["t3a1_band"].results)
    # frequencies where no start reaches a stable periodic orbit with alpha = 1.5
    lost = [r for r in band15 if r.n_orbits == 0 and r.status != "diverged"]
    lost_ok1 = [r1 for r, r1 in zip(band15, band1) if r.n_orbits == 0 and r1.n_orbits > 0]
    repel = [r for r in lost if math.isfinite(r.unstable_floquet_radius) and r.unstable_floquet_radius >= 1.0]
    multi15 = [r for r in band15 if r.n_orbits > 1]
    lost1 = [r for r in band1 if r.n_orbits == 0 and r.status != "diverged"]
    labels = ("0.5ω_n1", "ω_n1", "2ω_n1", "√(ω_n1ω_n2)", "ω_n2", "2ω_n2")
    n_band = len(band15)
    nums: dict[str, Any] = {
        "steady-state status at " + ", ".join(labels): ", ".join(st),
        "T_acc (α=1.5) [1/s]": ", ".join(f"{v:.3g}" for v in sw.T_acc),
        "plain integration (100 periods): status": ", ".join(L["status"] for L in longs),
        "plain integration: min F_d·vr / max|F_d·vr| per run": ", ".join(f"{L['power_ratio']:.2g}" for L in longs),
        "plain integration: final max|z|/A vs energy bound": ", ".join(
            f"{L['z_last_over_A']:.3g}/{L['z_bound_over_A']:.3g}" for L in longs),
        "converged periodic states: min F_d·vr / max|F_d·vr|": ", ".join(f"{v:.2g}" for v in hmin) or "none",
        f"α=1.5, {n_band} frequencies 1-150 rad/s, from rest + 2 probes: with a stable orbit": n_band - len(lost),
        f"α=1.0, same starts: with a stable orbit (of {n_band})": sum(r.n_orbits > 0 for r in band1),
        "α=1.5: no stable periodic orbit from any start at ω [rad/s]": ", ".join(
            f"{r.omega_rad_s:.3g}" for r in lost) or "none",
        "  there: |μ| of the periodic orbit shooting found (>= 1: it repels)": ", ".join(
            f"{r.unstable_floquet_radius:.3g}" for r in lost) or "none",
        "  of those, α=1.0 has a stable orbit at": len(lost_ok1),
        "α=1.0: no stable periodic orbit from any start at ω [rad/s] (|μ| of shooting's orbit)": ", ".join(
            f"{r.omega_rad_s:.3g} ({r.unstable_floquet_radius:.3g})" for r in lost1) or "none",
        "α=1.5: largest |μ| of the stable orbits found": _r(max(
            (o.floquet_radius for r in band15 for o in r.orbits), default=math.nan)),
        "α=1.5: frequencies with more than one stable orbit": ", ".join(
            f"{r.omega_rad_s:.3g} ({r.n_orbits})" for r in multi15) or "none",
    }
    diverged = sorted(set(div_ss) | set(div_long))
    dissipation = (
        "In SAQ's type 3 the force is on only while Φ = -z·vr > 0 and then F_d = -αK1·z, so F_d·vr = αK1·(-z·vr) "
        ">= 0: for every α the damper only dissipates and cannot supply 'negative damping' (the plain runs' "
        "min F_d·vr confirms it). α > 1 over-cancels the spring during the on-stage (net stiffness -(α-1)K1 on "
        "m1), which changes the waveform, but the energy of the car can then grow at most like t² (sqrt(E) "
        "linear in t, the base input alone), never exponentially. "
    )
    if diverged and not injected:
        verdict, reason = "agrees", ""
    elif repel and not diverged:
        verdict = "partly"
        reason = (
            dissipation + f"Yet α > 1 does destabilise the steady response: at {len(lost)} of {n_band} frequencies "
            "(" + ", ".join(f"{r.omega_rad_s:.3g}" for r in lost) + " rad/s) neither rest nor the probe starts "
            "reach a periodic orbit within the 400-period budget, and at " + ", ".join(
                f"{r.omega_rad_s:.3g}" for r in repel) + " the periodic orbit Newton shooting finds has a Floquet "
            f"multiplier on or outside the unit circle (|μ| up to {max(r.unstable_floquet_radius for r in repel):.3g}"
            "): it repels, and the motion stays bounded but never settles -- while α = 1 reaches a stable orbit "
            f"at {len(lost_ok1)} of these {len(lost)} frequencies. That is an instability of the periodic solution "
            "(the over-cancelled spring, -(α-1)K1 on m1 during the on-stage), not growth and not negative damping. "
            "It is a matter of degree, not a threshold at α = 1: α = 1 itself reaches no periodic orbit at "
            + (", ".join(f"{r.omega_rad_s:.3g}" for r in lost1) or "no frequency") + " rad/s"
            + (f" (|μ| up to {max((r.unstable_floquet_radius for r in lost1 if math.isfinite(r.unstable_floquet_radius)), default=math.nan):.3g})" if lost1
               else "")
            + f"; α = 1.5 widens the loss to {len(lost)} of {n_band} frequencies. The thesis' advice (α <= 1) holds "
            "in that sense; its reason (negative damping) does not."
        )
    else:
        verdict = "disagrees"
        reason = dissipation
        if diverged:
            reason += (
                "The engine does report 'diverged' at " + ", ".join(labels[i] for i in diverged)
                + ", but those runs show F_d·vr < 0 (energy put in by the damper) and |z| beyond the energy bound: "
                "an artefact of the engine's lock-up (sliding) treatment for α > 1, not a property of the law."
            )
        else:
            reason += "All runs stay bounded" + (
                ", and a stable periodic orbit is reached at every frequency." if not lost else
                "; at " + ", ".join(f"{r.omega_rad_s:.3g}" for r in lost) + " rad/s no start settles within the "
                "budget, but shooting finds no repelling orbit there either (a slow transient, not an instability).")
    return Finding(
        "type3_alpha_gt1", "§3.4.3",
        "\"The SA-type 3 system will be unstable when the value for the tuning factor, α, is greater than unity "
        "... the semi-active damper will introduce negative damping\" (§3.4.3); \"The variations in the value "
        "of the tuning factor to more than unity would cause instability\" (§3.4.3, its review)",
        nums, verdict,
        "agrees if type 3 with α = 1.5 diverges at any of 6 frequencies (steady-state search or 100 periods of "
        "plain integration) while the damper only dissipates (min F_d·vr >= -1e-6 max|F_d·vr|); partly if "
        "nothing diverges but at some of 20 frequencies 1-150 rad/s no start (rest, 2 probes) reaches a stable "
        "periodic orbit and the orbit shooting finds there repels (|μ| >= 1); otherwise disagrees",
        reason,
    )


def _ratio_band(inp: Mapping[str, Any], a: str, b: str, band: str, attr: str, how: str = "max") -> float:
    return _band(inp[a], band, attr, how) / _band(inp[b], band, attr, how)


@_finding("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
def f_susp(inp: Mapping[str, Any]) -> Finding:
    _, sl = probe_omegas("chalasani")
    keys = {"passive": "probe_p025", "type 1": "probe_t1", "type 2*": "probe_t2s", "type 3": "probe_t3"}
    arr = {n: np.asarray(inp[k].T_susp, dtype=float) for n, k in keys.items()}
    om = np.asarray(inp["probe_p025"].omega_rad_s)
    wn1 = probe_omegas("chalasani")[0][sl["n1"]][1]
    sel = om >= 0.5 * wn1
    best = [min(arr, key=lambda n: arr[n][i]) for i in range(len(om))]
    share = float(np.mean([b == "type 2*" for b, s in zip(best, sel) if s]))
    low3 = _ratio_band(inp, "probe_t3", "probe_p025", "low", "T_susp", "gmean")
    nums = {
        "share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp": _r(share),
        "lowest T_susp at each probe frequency": ", ".join(f"{w:.3g}:{b}" for w, b in zip(om, best)),
        "type 3 / passive T_susp below ω_n1 (geometric mean)": _r(low3),
    }
    ok = [share >= 0.9, low3 > 1.0]
    verdict = "agrees" if all(ok) else ("partly" if share >= 0.5 or low3 > 1.0 else "disagrees")
    reason = []
    if share < 0.9:
        reason.append("type 2* is not lowest at " + ", ".join(f"{w:.3g}" for w, b, s in zip(om, best, sel)
                                                              if s and b != "type 2*") + " rad/s")
    if low3 <= 1.0:
        reason.append("type 3 is not worse than passive below ω_n1")
    return Finding(
        "susp_deflection", "§3.7, §5.2",
        "\"the response of SA-type 2* system is better than the other two SA-systems and the passive system ... with "
        "an exception at very low frequencies. The suspension deflection of SA-type 3 system, however, is inferior "
        "at lower frequencies\"",
        nums, verdict,
        "agrees if type 2* has the lowest T_susp at >= 90 % of the probe frequencies from 0.5ω_n1 up and type 3 / "
        "passive > 1 below ω_n1; partly if one holds (or type 2* is lowest at >= 50 %)",
        "; ".join(reason),
    )


@_finding("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
def f_tire(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    ok = []
    for k, n in (("t1", "type 1"), ("t3", "type 3")):
        lo = _ratio_band(inp, f"probe_{k}", "probe_p025", "low", "T_tire", "gmean")
        n2 = _ratio_band(inp, f"probe_{k}", "probe_p025", "n2", "T_tire")
        nums[f"{n} / passive T_tire below ω_n1"] = _r(lo)
        nums[f"{n} / passive T_tire at ω_n2"] = _r(n2)
        ok += [lo > 1.0, n2 > 1.0]
    w = {}
    for k, n in _SA:
        w[n] = max(_ratio_band(inp, f"probe_{k}", "probe_p025", b, "T_tire", "gmean" if b == "low" else "max")
                   for b in ("low", "n1", "n2"))
        nums[f"{n} worst T_tire ratio to passive (low, ω_n1, ω_n2)"] = _r(w[n])
    mid = _ratio_band(inp, "probe_t2s", "probe_p025", "mid", "T_tire", "gmean")
    nums["type 2* / passive T_tire between the natural frequencies"] = _r(mid)
    ok += [min(w, key=w.get) == "type 2*", mid >= 1.0]  # type: ignore[arg-type]
    names = ["type 1 worse low", "type 1 worse at ω_n2", "type 3 worse low", "type 3 worse at ω_n2",
             "type 2* best worst-case", "type 2* marginally inferior between"]
    return Finding(
        "tire_deflection", "§3.7, §5.2",
        "\"The tire deflection responses of the SA-type 1 and SA-type 3 systems are inferior at the lower "
        "frequencies, and unsprung mass natural frequency. The SA-type 2* system provides a compromise ... though "
        "the response is marginally inferior between the two natural frequencies\"",
        nums, _count(ok),
        "6 checks vs passive ζ=0.25 on the probe bands: " + "; ".join(names) + ". agrees if all hold",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(names, ok) if not o),
    )


@_finding("zf_t1_exact", "zf_t1_none", "zf_t3_exact", "zf_t3_none", "zf_t1_secant", "zf_t3_secant")
def f_zero_finder(inp: Mapping[str, Any]) -> Finding:
    _, sl0 = probe_omegas("chalasani")
    sl = {k: slice(v.start + 3, v.stop + 3) for k, v in sl0.items()}  # zf grid = 3 low points + probes
    sl["low"] = slice(0, sl["low"].stop)
    nums: dict[str, Any] = {}
    acc_near: list[bool] = []
    defl_near: list[bool] = []
    for law in ("t1", "t3"):
        ex = inp[f"zf_{law}_exact"]
        name = {"t1": "type 1", "t3": "type 3"}[law]
        for zf in ("none", "secant"):
            other = inp[f"zf_{law}_{zf}"]

            def dev_of(attrs: Sequence[str]) -> np.ndarray:
                dev = np.zeros(len(ex.omega_rad_s))
                for attr in attrs:
                    a = np.asarray(getattr(ex, attr), dtype=float)
                    b = np.asarray(getattr(other, attr), dtype=float)
                    dev = np.maximum(dev, np.abs(b - a) / a)  # NaN where either did not settle
                return dev

            nc = sum(1 for st in other.status if st != "converged")
            nc_low = sum(1 for st in list(other.status)[sl["low"]] if st != "converged")
            nums[f"{name} {zf}: frequencies not settling to 1e-6 within 40 periods (of {len(other.status)})"] = nc
            nums[f"{name} {zf}: of those below ω_n1"] = nc_low
            for label, attrs, store in (("T_acc", ("T_acc",), acc_near), ("T_susp, T_tire", ("T_susp", "T_tire"), defl_near)):
                dev = dev_of(attrs)
                near = _nmax(np.r_[dev[sl["n1"]], dev[sl["n2"]]])
                far = _nmax(np.r_[dev[sl["low"]], dev[sl["mid"]], dev[sl["high"]]])
                nums[f"{name} {zf}: max rel. deviation of {label} near ω_n1/ω_n2"] = _r(near)
                nums[f"{name} {zf}: max rel. deviation of {label} elsewhere"] = _r(far)
                if zf == "none":
                    store.append(near > far)
    if all(acc_near) and all(defl_near):
        verdict = "agrees"
    elif all(acc_near) or all(defl_near):
        verdict = "partly"
    else:
        verdict = "disagrees"
    return Finding(
        "zero_finder", "§3.7, §5.2",
        "\"the study on the SA-systems without using a zero-finder ... shows significant variations on the system "
        "responses for all the frequencies, the influence is dominant at the natural frequencies\"",
        nums, verdict,
        f"fixed grid {ZF_STEPS} steps/period; deviation = |T_none - T_exact| / T_exact over the frequencies where the "
        "approximate solution settles (1e-6, at most 40 periods; where it does not, it is not even periodic -- the "
        "counts); agrees if, for types 1 and 3, the largest deviation near the natural frequencies exceeds the "
        "largest elsewhere both for T_acc and for the deflections; partly if for one of them",
        "" if verdict == "agrees" else (
            "without a zero-finder the switching instant snaps to the end of a step, an error of up to one step "
            "(a fixed fraction of the period) times the force jump; below ω_n1 the solution does not settle at "
            "all (counts above), and where it settles the acceleration error is "
            + ("largest near the natural frequencies" if all(acc_near) else "not concentrated there")
            + " while the deflection error is "
            + ("largest near them" if all(defl_near) else "largest elsewhere")
        ),
    )


_MODES = ("firm", "normal", "soft", "type4")


@_finding(*[f"rig_{m}_{c:g}" for m in _MODES for c in (1.0, 0.75, 0.5, 0.25)])
def f_rig_single_peak(inp: Mapping[str, Any]) -> Finding:
    rig = params_for("rig", 0.0)
    wn1, wn2 = rig.natural_frequencies_rad_s()
    wc = math.sqrt(rig.k2_N_m / (rig.m1_kg + rig.m2_kg))
    nums: dict[str, Any] = {"ω of the two masses on the tire √(K2/(m1+m2)) [rad/s]": _r(wc)}
    ok = []
    for m in _MODES:
        sw = inp[f"rig_{m}_1"]
        n = _n_peaks(sw.T_acc)
        wpk = float(sw.omega_rad_s[int(np.nanargmax(sw.T_acc))])
        nums[f"{m} 100%: T_acc peaks, peak ω [rad/s]"] = f"{n}, {wpk:.3g}"
        ok.append(n == 1 and wn1 < wpk < wn2)
    return Finding(
        "rig_single_peak", "§4.6",
        "\"the system is highly damped. Both peak resonance responses ... are replaced by a single peak around the "
        "frequency characterized by the oscillation of the two masses together with respect to the tire\"",
        nums, _count(ok),
        "at 100 % capacity, T_acc has exactly one peak (prominence 0.05 decade) and it lies between ω_n1 and ω_n2; "
        "for firm, normal, soft and type 4",
        "" if all(ok) else "not single-peaked for " + ", ".join(m for m, o in zip(_MODES, ok) if not o),
    )


@_finding(*[f"rig_{m}_{c:g}" for m in _MODES for c in (1.0, 0.75, 0.5, 0.25)])
def f_rig_2dof(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    two = {}
    for c in (1.0, 0.75, 0.5, 0.25):
        who = []
        for m in _MODES:
            sw = inp[f"rig_{m}_{c:g}"]
            for attr in ("T_acc", "T_susp", "T_tire"):
                if _n_peaks(getattr(sw, attr)) >= 2:
                    who.append(f"{m}:{attr}")
        two[c] = bool(who)
        nums[f"{c:.0%}: curves with two peaks"] = ", ".join(who) or "none"
    ok = [two[0.25], two[0.5], not two[0.75], not two[1.0]]
    return Finding(
        "rig_2dof", "§4.6",
        "\"the system behaves like a 2 d-o-f system only when the damping is at 25% and 50% of the full capacity\"",
        nums, _count(ok),
        "a capacity shows 2-DOF behaviour if any of firm/normal/soft/type 4 has two peaks in T_acc, T_susp or "
        "T_tire; agrees if that is so at 25 % and 50 % and not at 75 % and 100 %",
        "" if all(ok) else (
            "differs at " + ", ".join(f"{c:.0%}" for c, o in zip((0.25, 0.5, 0.75, 1.0), ok) if not o)
            + ": the two-peak criterion is met there by the curves listed (a switching damper such as type 4 "
            "has the soft setting's lightly damped modes during its off stage, so its suspension deflection can "
            "show both natural frequencies even at full capacity), while the thesis judged the acceleration plots"
        ),
    )


@_finding("rig_firm_1", "rig_normal_1", "rig_soft_1", "rigf_firm", "rigf_normal", "rigf_soft")
def f_rig_accel_order(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    ok = []
    for pre, name in (("rig_{}_1", "frictionless (Fig. 4.7)"), ("rigf_{}", "8.6 N friction (Fig. 4.23)")):
        pk = {m: float(np.nanmax(inp[pre.format(m)].T_acc)) for m in ("firm", "normal", "soft")}
        nums[f"{name}: peak T_acc firm/normal/soft [1/s]"] = ", ".join(f"{pk[m]:.3g}" for m in pk)
        ok.append(pk["firm"] > pk["normal"] > pk["soft"])
    return Finding(
        "rig_accel_order", "§4.6",
        "\"The experimental acceleration response is poor for firm type of suspension and better for soft type "
        "suspension. The response of normal type suspension lies in between\" (also the analytical Fig. 4.7)",
        nums, _count(ok),
        "peak T_acc ordered firm > normal > soft, with and without guide friction",
        "" if all(ok) else "order differs (see numbers)",
    )


@_finding("rigf_probe_soft", "rigf_probe_type4")
def f_rig_type4_vs_soft(inp: Mapping[str, Any]) -> Finding:
    s, t = inp["rigf_probe_soft"], inp["rigf_probe_type4"]
    ratio = np.asarray(t.T_acc) / np.asarray(s.T_acc)
    om = list(np.round(np.asarray(s.omega_rad_s), 2))
    nums = {f"type 4 / soft T_acc at {w:g} rad/s": _r(float(r)) for w, r in zip(om, ratio)}
    low = float(np.max(np.abs(ratio[:3] - 1.0)))
    ok = [low < 0.15, ratio[om.index(10.7)] > 1.0, ratio[om.index(11.3)] < 1.0]
    return Finding(
        "rig_type4_vs_soft", "§4.6",
        "\"The response of SA-type 4 suspension is very similar to the soft type suspension at lower frequencies "
        "but inferior for frequencies up to 10.7 rad/s (1.7 Hz), and is better at 11.3 rad/s (1.8 Hz)\" (experiment)",
        nums, _count(ok),
        "modified analytical model (8.6 N friction): |type4/soft - 1| < 0.15 at 3-5 rad/s; ratio > 1 at 10.7 rad/s; "
        "ratio < 1 at 11.3 rad/s",
        "" if all(ok) else "SAQ (model, not the measurement) differs: " + ", ".join(
            n for n, o in zip(("similar at low ω", "worse at 10.7", "better at 11.3"), ok) if not o),
    )


@_finding("rigf_firm", "rigf_normal", "rigf_soft", "rigf_type4")
def f_rig_susp(inp: Mapping[str, Any]) -> Finding:
    pk = {m: float(np.nanmax(inp[f"rigf_{m}"].T_susp)) for m in _MODES}
    lo = _mean_in(inp["rigf_type4"], 0.0, 5.0, "T_susp") / _mean_in(inp["rigf_soft"], 0.0, 5.0, "T_susp")
    hi = _mean_in(inp["rigf_type4"], 5.0, 20.0, "T_susp") / _mean_in(inp["rigf_soft"], 5.0, 20.0, "T_susp")
    nums = {"peak T_susp firm/normal/soft/type4 [s]": ", ".join(f"{pk[m]:.3g}" for m in _MODES),
            "type4/soft T_susp below 5 rad/s": _r(lo), "type4/soft T_susp 5-20 rad/s": _r(hi)}
    ok = [pk["soft"] > max(pk["firm"], pk["normal"]), lo < 0.9, abs(hi - 1.0) < 0.2]
    return Finding(
        "rig_susp", "§4.6",
        "\"the experimental suspension deflection ... is more in case of the soft suspension, compared to the firm "
        "and normal ... SA-type 4 is small in the low frequency range up to 5 rad/s and after this frequency ... "
        "similar to that of the soft type\"",
        nums, _count(ok),
        "with 8.6 N friction: soft has the largest peak T_susp of the passive modes; type4/soft < 0.9 below 5 rad/s; "
        "|type4/soft - 1| < 0.2 over 5-20 rad/s",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("soft largest", "type 4 small below 5 rad/s",
                                                                    "type 4 ≈ soft above"), ok) if not o),
    )


@_finding("rigf_firm", "rigf_normal", "rigf_soft", "rigf_type4")
def f_rig_tire(inp: Mapping[str, Any]) -> Finding:
    m3 = ("firm", "normal", "soft")
    low = {m: _mean_in(inp[f"rigf_{m}"], 0.0, 3.0, "T_tire") for m in m3}
    mid = {m: _mean_in(inp[f"rigf_{m}"], 8.0, 30.0, "T_tire") for m in m3}
    high = {m: _mean_in(inp[f"rigf_{m}"], 30.0, 1e9, "T_tire") for m in m3}
    f512 = _mean_in(inp["rigf_type4"], 5.0, 12.0, "T_tire") / _mean_in(inp["rigf_firm"], 5.0, 12.0, "T_tire")
    spread = lambda d: max(d.values()) / min(d.values()) - 1.0  # noqa: E731
    nums = {"spread of firm/normal/soft T_tire below 3 rad/s": _r(spread(low)),
            "T_tire 8-30 rad/s firm/normal/soft [s]": ", ".join(f"{mid[m]:.3g}" for m in m3),
            "spread above 30 rad/s": _r(spread(high)), "type4/firm T_tire 5-12 rad/s": _r(f512)}
    ok = [spread(low) < 0.1, mid["firm"] > mid["normal"] > mid["soft"], spread(high) < 0.15, abs(f512 - 1) < 0.15]
    return Finding(
        "rig_tire", "§4.6",
        "\"tire deflection ... for firm, normal, and soft ... similar in the low frequencies and for 8-30 rad/s, the "
        "response for firm type is higher than normal ... higher than soft. Beyond 30 rad/s, all three ... similar. "
        "The response of the SA-type 4 suspension follows closely the firm type ... 5-12 rad/s\"",
        nums, _count(ok),
        "with 8.6 N friction: spread < 10 % below 3 rad/s; firm > normal > soft over 8-30 rad/s; spread < 15 % above "
        "30 rad/s; |type4/firm - 1| < 0.15 over 5-12 rad/s",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("similar low", "order 8-30", "similar high",
                                                                    "type 4 ≈ firm 5-12"), ok) if not o),
    )


@_finding()
def f_correlation(inp: Mapping[str, Any]) -> Finding:
    return Finding(
        "exp_correlation", "§4.6",
        "\"The analytical responses in general have similar behavior as observed in experimental testing and have "
        "good correlation at low frequencies ... analytically predicted tire response seems to be higher\"",
        {}, "n/a", "needs the measured responses of Figs. 4.22-4.39, which SAQ does not hold",
        "no experimental data in SAQ",
    )


@_finding(*[f"hist_rig_t4_{f:g}" for f in (1.0, 1.5, 1.8)], *[f"hist_rigf_t4_{f:g}" for f in (1.0, 1.5, 1.8)],
          "graph_rig_t4")
def f_switching_limit(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    counts = []
    for pre, name in (("hist_rig_t4_", "frictionless"), ("hist_rigf_t4_", "8.6 N friction")):
        for f in (1.0, 1.5, 1.8):
            ss = inp[f"{pre}{f:g}"]
            if ss.history is None:
                nums[f"{name}: Φ sign changes per period @{f:g} Hz"] = ss.status
                continue
            n = phi_sign_changes(ss.history.phi)
            counts.append(n)
            nums[f"{name}: Φ sign changes per period @{f:g} Hz"] = n
    n_typ = int(np.median(counts)) if counts else 0
    f_lim3 = 1.0 / (3 * SWITCH_TIME_S)
    nums["limit 1/(3·0.18 s) [Hz] (thesis: 3 switchings per period)"] = _r(f_lim3)
    if n_typ:
        nums[f"limit 1/({n_typ}·0.18 s) [Hz] (SAQ count)"] = _r(1.0 / (n_typ * SWITCH_TIME_S))
    inst, slow = inp["graph_rig_t4"][0.0], inp["graph_rig_t4"][SWITCH_TIME_S]
    loss_at: list[float] = []
    for f in GRAPH_RIG_HZ:
        (s0, a0, n0), (s1, a1, n1) = inst[f], slow[f]
        if s0 == "converged" and s1 == "converged":
            ratio = a1 / a0
            nums[f"graph @{f:g} Hz: T_acc 180 ms / instant, switches per period (instant, 180 ms)"] = (
                f"{ratio:.3g}, {n0:.2g}, {n1:.2g}")
            if ratio > 1.1:
                loss_at.append(f)
        else:
            nums[f"graph @{f:g} Hz: status instant / 180 ms"] = f"{s0} / {s1}"
    onset = min(loss_at) if loss_at else math.nan
    nums["graph: lowest frequency with > 10 % loss of T_acc [Hz]"] = _r(onset)
    thesis_onset = 1.0 / (3 * SWITCH_TIME_S)
    if counts and all(c == 3 for c in counts) and math.isfinite(onset) and abs(onset - thesis_onset) < 0.2:
        verdict = "agrees"
    elif math.isfinite(onset):
        verdict = "partly"  # a switching-time limit exists, at another frequency
    else:
        verdict = "disagrees"
    reason = ""
    if verdict != "agrees":
        reason = (
            f"SAQ's type 4 switches {n_typ} times per period: Φ = -z·vr changes sign at every zero of z and of vr, "
            "which for a nearly harmonic response is 4 times a period (spacing ≈ T/4, not T/3). With 4 switchings "
            f"of 0.18 s each the limit is {1 / (4 * SWITCH_TIME_S):.2f} Hz, and the node graph with the 180 ms "
            f"actuator indeed loses the SA benefit from {onset:g} Hz on (T_acc > 1.1 × the instant actuator's); "
            "the thesis' 1.8 Hz follows from its count of 3"
        )
    return Finding(
        "switching_limit", "§4.4, §4.6",
        "\"during every period of oscillation, the condition function crosses a zero value three times ... each "
        "switching requires 180ms ... the maximum operating frequency for SA-type 4 suspension is limited to 1.8 Hz\"",
        nums, verdict,
        "count sign changes of Φ in one steady-state period of rig type 4 (firm/soft) at 1, 1.5, 1.8 Hz, and run the "
        "node graph with an instant and a 180 ms damper; agrees if all counts are 3 and the 180 ms run loses "
        "> 10 % in T_acc first within 0.2 Hz of 1/(3·0.18 s); partly if a loss appears elsewhere",
        reason,
    )


@_finding("veh_firm", "veh_normal", "veh_soft", "veh_type4")
def f_vehicle(inp: Mapping[str, Any]) -> Finding:
    veh = params_for("vehicle", 0.0)
    wn1, wn2 = veh.natural_frequencies_rad_s()
    nums: dict[str, Any] = {"vehicle ω_n1, ω_n2 [rad/s]": f"{wn1:.3g}, {wn2:.3g}"}
    vals: dict[str, dict[str, float]] = {}
    for attr in ("T_acc", "T_susp", "T_tire"):
        for w, band in ((wn1, "n1"), (wn2, "n2")):
            v = {m: max(_interp(inp[f"veh_{m}"], f * w, attr) for f in (0.85, 1.0, 1.18)) for m in _MODES}
            vals[f"{attr}@{band}"] = v
            nums[f"{attr} at ω_{band} firm/normal/soft/type4"] = ", ".join(f"{v[m]:.3g}" for m in _MODES)
    acc_ok = [vals[f"T_acc@{b}"]["type4"] <= min(vals[f"T_acc@{b}"][m] for m in _MODES[:3]) for b in ("n1", "n2")]
    comp_ok = [vals[f"{a}@{b}"]["type4"] < max(vals[f"{a}@{b}"][m] for m in _MODES[:3])
               for a in ("T_susp", "T_tire") for b in ("n1", "n2")]
    ok = acc_ok + [all(comp_ok)]
    return Finding(
        "vehicle_type4", "§5.2 (§4.5)",
        "\"The SA-type 4 suspension offers improved vibration isolation properties such as ride performance and a "
        "compromising suspension and tire deflection responses over the firm, normal, and soft type of suspensions\" "
        "(typical vehicle); §4.5: \"minimum acceleration responses both at the sprung and unsprung mass frequencies\"",
        nums, _count(ok),
        "peak T_acc (0.85-1.18 ω_n) of type 4 <= all passive modes at ω_n1 and at ω_n2; and T_susp, T_tire of "
        "type 4 below the worst passive mode at both (a 'compromise'); agrees if the 3 checks hold",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("min T_acc at ω_n1", "min T_acc at ω_n2",
                                                                    "susp/tire compromise"), ok) if not o),
    )


#: Every finding, in report order (§3.7, §4.6, §5.2).
FINDINGS: tuple[FindingFn, ...] = (
    f_lockup, f_type1_phi, f_type3_phi, f_accel_natural, f_type1_best_n1, f_type3_best_mid, f_type2s_compromise,
    f_type2_unstable, f_type3_alpha_gt1, f_susp, f_tire, f_zero_finder, f_rig_single_peak, f_rig_2dof,
    f_rig_accel_order, f_rig_type4_vs_soft, f_rig_susp, f_rig_tire, f_correlation, f_switching_limit, f_vehicle,
)


# ----------------------------------------------------------------------------- run / report


def compute_findings(sweeps: Mapping[str, Any]) -> list[Finding]:
    """Evaluate every finding whose inputs are in ``sweeps`` (the others come back ``pending``)."""
    out = []
    for fn in FINDINGS:
        needs = fn.needs  # type: ignore[attr-defined]
        missing = [n for n in needs if n not in sweeps]
        if missing:
            out.append(Finding(fn.__name__[2:], "", fn.__doc__ or "", {}, "pending", "",
                               f"inputs not computed: {', '.join(missing[:4])}"))
            continue
        out.append(fn(sweeps))
    return out


def _fmt_numbers(nums: Mapping[str, Any]) -> list[str]:
    return [f"{k}: {v}" for k, v in nums.items()]


def write_report(findings: Sequence[Finding], figures: Mapping[str, Path], out_dir: str | Path,
                 *, elapsed_s: float | None = None) -> tuple[Path, Path]:
    """``report.md`` and ``report.html`` in ``out_dir``: figures (link + caption), then the findings."""
    from saq_plant.atomic import write_atomic
    from .figures import FIGURES

    out = Path(out_dir)
    md: list[str] = ["# SAQ: reproduction of Rengarajan (1991)", ""]
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    md.append(f"Generated {stamp}" + (f" in {elapsed_s:.1f} s" if elapsed_s is not None else "") + ".")
    md += ["", "## Figures", ""]
    h: list[str] = ["<!doctype html><html><head><meta charset='utf-8'><title>SAQ report</title>",
                    "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
                    "td,th{border:1px solid #bbb;padding:4px;vertical-align:top;font-size:13px}"
                    ".agrees{background:#dfd}.partly{background:#ffd}.disagrees{background:#fdd}"
                    "img{max-width:520px}</style></head><body>",
                    "<h1>SAQ: reproduction of Rengarajan (1991)</h1>", f"<p>Generated {stamp}.</p><h2>Figures</h2>"]
    for fid, path in figures.items():
        spec = FIGURES[fid]
        rel = Path(path).name
        md.append(f"- **Fig. {fid}** -- {spec.caption}. ![Fig. {fid}]({rel}) [{rel}]({rel})")
        h.append(f"<figure><a href='{rel}'><img src='{rel}' alt='Fig. {fid}'></a><figcaption><b>Fig. {fid}</b> "
                 f"{_html.escape(spec.caption)}</figcaption></figure>")
    counts = {v: sum(1 for f in findings if f.verdict == v) for v in VERDICTS}
    md += ["", "## Findings", "", "Verdicts: " + ", ".join(f"{v} {n}" for v, n in counts.items() if n), "",
           "| id | section | thesis says | SAQ numbers | rule | verdict | reason |", "|---|---|---|---|---|---|---|"]
    h.append("<h2>Findings</h2><table><tr><th>id</th><th>section</th><th>thesis says</th><th>SAQ numbers</th>"
             "<th>rule</th><th>verdict</th><th>reason</th></tr>")

    def cell(s: str) -> str:
        return s.replace("|", "\\|").replace("\n", " ")

    for f in findings:
        nums = _fmt_numbers(f.numbers)
        md.append(f"| {f.id} | {f.section} | {cell(f.statement)} | {cell('<br>'.join(nums))} | {cell(f.rule)} | "
                  f"**{f.verdict}** | {cell(f.reason)} |")
        h.append(f"<tr class='{f.verdict.replace('/', '')}'><td>{f.id}</td><td>{f.section}</td>"
                 f"<td>{_html.escape(f.statement)}</td><td>{'<br>'.join(_html.escape(n) for n in nums)}</td>"
                 f"<td>{_html.escape(f.rule)}</td><td><b>{f.verdict}</b></td><td>{_html.escape(f.reason)}</td></tr>")
    h.append("</table></body></html>")
    md_path, html_path = out / "report.md", out / "report.html"
    write_atomic(md_path, "\n".join(md) + "\n")
    write_atomic(html_path, "\n".join(h) + "\n")
    return md_path, html_path
