"""The findings of Chapter 3 (§3.7): lock-up, the condition functions, each law against
passive by band, type 2's instability, type 3 with alpha > 1, the zero finders."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any
import numpy as np
from saq_sweep.thesis.figures import ZF_STEPS, probe_omegas
from saq_sweep.thesis.findings.inputs import Finding
from saq_sweep.thesis.findings.measures import band_value, count_true, needs_inputs, nmax, phi_sign_changes, rounded, spike_ratio, time_fraction

#: A "sharp spike" at break-away (§3.4.1, §3.4.3): x1'' jumping by more than this share of its peak.
SPIKE_JUMP = 0.05


@needs_inputs("hist_t1_0.5", "hist_t1_1", "hist_t1_5", "hist_t3_0.5", "hist_t3_1", "hist_t3_5")
def f_lockup(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    for law in ("t1", "t3"):
        for r in ("0.5", "1", "5"):
            ss = inp[f"hist_{law}_{r}"]
            h = ss.history
            nums[f"{law} lock-up fraction @ω/ω1={r}"] = rounded(time_fraction(h.t_s, h.locked)) if h else ss.status
            if r == "0.5" and h is not None:
                nums[f"{law} x1'' jump at break-away / max|x1''| @0.5"] = rounded(spike_ratio(h))
    locks = [isinstance(v := nums[f"{l} lock-up fraction @ω/ω1=0.5"], float) and v > 0 for l in ("t1", "t3")]
    jumps = [nums.get(f"{l} x1'' jump at break-away / max|x1''| @0.5") for l in ("t1", "t3")]
    spikes = [isinstance(j, float) and j > SPIKE_JUMP for j in jumps]
    verdict = count_true(locks + spikes)
    missing = [name for name, lock in zip(("type 1", "type 3"), locks) if not lock]
    reasons = (["no lock-up found at ω/ω1 = 0.5 for " + ", ".join(missing)] if missing else [])
    if not all(spikes):
        reasons.append(
            "no spike at break-away: the lock-up ends where the holding force of Eq. 2.16 reaches the law's force, "
            "so F_d and x1'' are continuous there (the jump is round-off); the thesis explains its spike by the "
            "condition function fluctuating as vr 'tends to switch back' (§3.4.1, §3.4.3), i.e. its zero-finder's treatment "
            "of the lock-up, which a Filippov lock-up does not have")
    return Finding(
        "lockup", "§3.7, §5.2",
        "\"SA-type 1 and SA-type 3 systems undergo a lock-up mode for certain parts of the vibration cycle ... at "
        "lower frequencies\" with \"a sharp spike in the acceleration response when the system breaks away\"",
        nums, verdict,
        "agrees if TimeHistory.locked holds for a positive fraction of the period at ω/ω1 = 0.5 for both types and "
        f"x1'' jumps by more than {SPIKE_JUMP:g} of its peak at break-away for both; partly if some of these hold",
        "; ".join(reasons),
    )


@needs_inputs("hist_t1_0.5", "hist_t1_1", "hist_t1_5")
def f_type1_phi(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    fr = {}
    for r in ("0.5", "1", "5"):
        h = inp[f"hist_t1_{r}"].history
        fr[r] = time_fraction(h.t_s, h.phi > 0)
        nums[f"fraction of period with Φ>0 @ω/ω1={r}"] = rounded(fr[r])
        nums[f"Φ sign changes per period @ω/ω1={r}"] = phi_sign_changes(h.phi)
    ok = [fr["5"] > 0.5, fr["5"] >= max(fr["0.5"], fr["1"]) - 1e-9, all(v > 0.5 for v in fr.values())]
    return Finding(
        "type1_phi", "§3.7, §5.2",
        "\"for the SA-type 1 system, the value of the sky-hook condition function remains positive for most of the "
        "time in one period\" at high frequencies (\"positive for larger period of time ... for all the frequencies\")",
        nums, count_true(ok),
        "three checks: Φ>0 for > 50 % of the period at ω/ω1 = 5; that fraction is the largest of ω/ω1 = 0.5, 1, 5; "
        "> 50 % at all three. agrees if all hold, partly if some",
        "" if all(ok) else "failed checks: " + ", ".join(n for n, o in zip(("> 50 % at 5", "largest at 5",
                                                                         "> 50 % everywhere"), ok) if not o),
    )


@needs_inputs("hist_t3_0.5", "hist_t3_1", "hist_t3_5")
def f_type3_phi(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    ok = []
    for r in ("0.5", "1", "5"):
        h = inp[f"hist_t3_{r}"].history
        n = phi_sign_changes(h.phi)
        on = (h.phi > 0) & ~np.asarray(h.locked, dtype=bool)
        amax = float(np.max(np.abs(h.x1ddot_m_s2)))
        zero = on & (np.abs(h.x1ddot_m_s2) <= 1e-6 * amax)
        f_on = time_fraction(h.t_s, on)
        f_zero = time_fraction(h.t_s, zero) / f_on if f_on > 0 else 0.0
        nums[f"Φ sign changes per period @ω/ω1={r}"] = n
        nums[f"share of on-stage with |x1''|<1e-6 max @ω/ω1={r}"] = rounded(f_zero)
        ok += [n >= 2, f_zero > 0.5]
    return Finding(
        "type3_phi", "§3.7, §5.2",
        "\"For SA-type 3 system, in one cycle, the condition function switches periodically between positive and "
        "negative values for all the frequencies\"; \"the acceleration response ... remains zero for certain parts "
        "of the vibration cycle when the damping force is on\"",
        nums, count_true(ok),
        "at ω/ω1 = 0.5, 1, 5: Φ changes sign >= 2 times per period and x1'' = 0 (|x1''| <= 1e-6 of its peak) during "
        "> 50 % of the unlocked on-stage; agrees if all 6 checks hold",
        "" if all(ok) else "some checks fail (see numbers)",
    )


_SA = (("t1", "type 1"), ("t2s", "type 2*"), ("t3", "type 3"))


@needs_inputs("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
def f_accel_natural(inp: Mapping[str, Any]) -> Finding:
    p = inp["probe_p025"]
    nums: dict[str, Any] = {}
    ok = []
    for key, name in _SA:
        r1 = band_value(inp[f"probe_{key}"], "n1") / band_value(p, "n1")
        r2 = band_value(inp[f"probe_{key}"], "n2") / band_value(p, "n2")
        nums[f"{name} T_acc/passive at ω_n1"] = rounded(r1)
        nums[f"{name} T_acc/passive at ω_n2"] = rounded(r2)
        ok += [r1 < 1.0, r2 > 1.0]
    nums["passive ζ=0.25 T_acc at ω_n1, ω_n2 [1/s]"] = f"{band_value(p, 'n1'):.3g}, {band_value(p, 'n2'):.3g}"
    bad = [f"{n} at ω_n{i + 1}" for (k, n), pair in zip(_SA, zip(ok[::2], ok[1::2])) for i, o in enumerate(pair)
           if not o]
    return Finding(
        "accel_natural", "§3.7, §5.2",
        "\"The ride performance in terms of acceleration response for types 1, 2*, and 3 SA-systems is better than "
        "the passive system at the sprung mass natural frequency and inferior at the unsprung mass natural "
        "frequency\"",
        nums, count_true(ok),
        "peak T_acc over (0.85, 1, 1.18)·ω_n vs passive ζ=0.25: ratio < 1 at ω_n1 and > 1 at ω_n2 for each SA law "
        "(Fig. 3.25 gains); agrees if all 6 hold",
        "" if not bad else "does not hold for " + ", ".join(bad),
    )


@needs_inputs("probe_t1", "probe_t2s", "probe_t3")
def f_type1_best_n1(inp: Mapping[str, Any]) -> Finding:
    vals = {n: band_value(inp[f"probe_{k}"], "n1") for k, n in _SA}
    best = min(vals, key=vals.get)  # type: ignore[arg-type]
    return Finding(
        "type1_best_n1", "§3.7, §5.2",
        "\"The response of SA-type 1 system is superior at the sprung mass natural frequency\"",
        {f"{n} peak T_acc at ω_n1 [1/s]": rounded(v) for n, v in vals.items()},
        "agrees" if best == "type 1" else "disagrees",
        "agrees if type 1 has the lowest peak T_acc of the three SA laws around ω_n1",
        "" if best == "type 1" else f"{best} is lowest",
    )


@needs_inputs("probe_t1", "probe_t2s", "probe_t3", "probe_p025")
def f_type3_best_mid(inp: Mapping[str, Any]) -> Finding:
    vals = {n: band_value(inp[f"probe_{k}"], "mid", how="gmean") for k, n in _SA}
    vals["passive ζ=0.25"] = band_value(inp["probe_p025"], "mid", how="gmean")
    best = min(vals, key=vals.get)  # type: ignore[arg-type]
    return Finding(
        "type3_best_mid", "§3.7, §5.2",
        "\"the response of SA-type 3 system is better in the frequency range between the two natural frequencies\"",
        {f"{n} T_acc geometric mean 2ω_n1..ω_n2/2 [1/s]": rounded(v) for n, v in vals.items()},
        "agrees" if best == "type 3" else "disagrees",
        "agrees if type 3 has the lowest geometric-mean T_acc over 4 frequencies from 2ω_n1 to ω_n2/2",
        "" if best == "type 3" else f"{best} is lowest",
    )


@needs_inputs("probe_t2s", "probe_p025", "probe_t1", "probe_t3")
def f_type2s_compromise(inp: Mapping[str, Any]) -> Finding:
    p = inp["probe_p025"]
    nums: dict[str, Any] = {}
    worst = {}
    for k, n in _SA:
        r1 = band_value(inp[f"probe_{k}"], "n1") / band_value(p, "n1")
        r2 = band_value(inp[f"probe_{k}"], "n2") / band_value(p, "n2")
        worst[n] = max(r1, r2)
        nums[f"{n} worse of the two ratios to passive at ω_n1, ω_n2"] = rounded(worst[n])
    mid = band_value(inp["probe_t2s"], "mid", how="gmean") / band_value(p, "mid", how="gmean")
    nums["type 2* / passive, T_acc between the natural frequencies"] = rounded(mid)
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
        nums, count_true(ok),
        "(1) type 2* has the smallest worst-case T_acc ratio to passive over ω_n1 and ω_n2 among types 1, 2*, 3; "
        "(2) its between-band T_acc is 1.0-1.5 times passive ('marginally inferior')",
        "; ".join(reason),
    )


@needs_inputs("t2_full", "probe_t2")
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
        nums["sliding from ω [rad/s]"] = rounded(min(w for w, _ in sliding))
        nums["largest sliding share of the period"] = rounded(max(f for _, f in sliding))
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


@needs_inputs("t3a15_probe", "t3a15_band", "t3a1_band", *[f"t3a15_long_{i}" for i in range(6)],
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
        "α=1.5: largest |μ| of the stable orbits found": rounded(max(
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
    return band_value(inp[a], band, attr, how) / band_value(inp[b], band, attr, how)


@needs_inputs("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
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
        "share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp": rounded(share),
        "lowest T_susp at each probe frequency": ", ".join(f"{w:.3g}:{b}" for w, b in zip(om, best)),
        "type 3 / passive T_susp below ω_n1 (geometric mean)": rounded(low3),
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


@needs_inputs("probe_p025", "probe_t1", "probe_t2s", "probe_t3")
def f_tire(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    ok = []
    for k, n in (("t1", "type 1"), ("t3", "type 3")):
        lo = _ratio_band(inp, f"probe_{k}", "probe_p025", "low", "T_tire", "gmean")
        n2 = _ratio_band(inp, f"probe_{k}", "probe_p025", "n2", "T_tire")
        nums[f"{n} / passive T_tire below ω_n1"] = rounded(lo)
        nums[f"{n} / passive T_tire at ω_n2"] = rounded(n2)
        ok += [lo > 1.0, n2 > 1.0]
    w = {}
    for k, n in _SA:
        w[n] = max(_ratio_band(inp, f"probe_{k}", "probe_p025", b, "T_tire", "gmean" if b == "low" else "max")
                   for b in ("low", "n1", "n2"))
        nums[f"{n} worst T_tire ratio to passive (low, ω_n1, ω_n2)"] = rounded(w[n])
    mid = _ratio_band(inp, "probe_t2s", "probe_p025", "mid", "T_tire", "gmean")
    nums["type 2* / passive T_tire between the natural frequencies"] = rounded(mid)
    ok += [min(w, key=w.get) == "type 2*", mid >= 1.0]  # type: ignore[arg-type]
    names = ["type 1 worse low", "type 1 worse at ω_n2", "type 3 worse low", "type 3 worse at ω_n2",
             "type 2* best worst-case", "type 2* marginally inferior between"]
    return Finding(
        "tire_deflection", "§3.7, §5.2",
        "\"The tire deflection responses of the SA-type 1 and SA-type 3 systems are inferior at the lower "
        "frequencies, and unsprung mass natural frequency. The SA-type 2* system provides a compromise ... though "
        "the response is marginally inferior between the two natural frequencies\"",
        nums, count_true(ok),
        "6 checks vs passive ζ=0.25 on the probe bands: " + "; ".join(names) + ". agrees if all hold",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(names, ok) if not o),
    )


@needs_inputs("zf_t1_exact", "zf_t1_none", "zf_t3_exact", "zf_t3_none", "zf_t1_secant", "zf_t3_secant")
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
                near = nmax(np.r_[dev[sl["n1"]], dev[sl["n2"]]])
                far = nmax(np.r_[dev[sl["low"]], dev[sl["mid"]], dev[sl["high"]]])
                nums[f"{name} {zf}: max rel. deviation of {label} near ω_n1/ω_n2"] = rounded(near)
                nums[f"{name} {zf}: max rel. deviation of {label} elsewhere"] = rounded(far)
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
