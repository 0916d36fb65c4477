"""The findings of Chapter 4 (§4.6) and §5.2: the rig's settings and type 4, the
switching-time limit of §4.4, and the vehicle."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any
import numpy as np
from saq_sweep.thesis.figures import params_for
from saq_sweep.thesis.findings.inputs import Finding, GRAPH_RIG_HZ, SWITCH_TIME_S
from saq_sweep.thesis.findings.measures import count_true, interp_at, mean_in_band, n_peaks, needs_inputs, phi_sign_changes, rounded



_MODES = ("firm", "normal", "soft", "type4")


@needs_inputs(*[f"rig_{m}_{c:g}" for m in _MODES for c in (1.0, 0.75, 0.5, 0.25)])
def f_rig_single_peak(inp: Mapping[str, Any]) -> Finding:
    rig = params_for("rig", 0.0)
    wn1, wn2 = rig.natural_frequencies_rad_s()
    wc = math.sqrt(rig.k2_N_m / (rig.m1_kg + rig.m2_kg))
    nums: dict[str, Any] = {"ω of the two masses on the tire √(K2/(m1+m2)) [rad/s]": rounded(wc),
                            "rig ω_n1, ω_n2 [rad/s]": f"{wn1:.4g}, {wn2:.4g}"}
    ok = []
    for m in _MODES:
        sw = inp[f"rig_{m}_1"]
        n = n_peaks(sw.T_acc)
        wpk = float(sw.omega_rad_s[int(np.nanargmax(sw.T_acc))])
        nums[f"{m} 100%: T_acc peaks, peak ω [rad/s]"] = f"{n}, {wpk:.3g}"
        ok.append(n == 1 and wn1 < wpk < wn2)
    return Finding(
        "rig_single_peak", "§4.6",
        "\"the system is highly damped. Both peak resonance responses ... are replaced by a single peak around the "
        "frequency characterized by the oscillation of the two masses together with respect to the tire\"",
        nums, count_true(ok),
        "at 100 % capacity, T_acc has exactly one peak (prominence 0.05 decade) and it lies between ω_n1 and ω_n2; "
        "for firm, normal, soft and type 4",
        "" if all(ok) else "not single-peaked for " + ", ".join(m for m, o in zip(_MODES, ok) if not o),
    )


@needs_inputs(*[f"rig_{m}_{c:g}" for m in _MODES for c in (1.0, 0.75, 0.5, 0.25)])
def f_rig_2dof(inp: Mapping[str, Any]) -> Finding:
    nums: dict[str, Any] = {}
    two = {}
    for c in (1.0, 0.75, 0.5, 0.25):
        who = []
        for m in _MODES:
            sw = inp[f"rig_{m}_{c:g}"]
            for attr in ("T_acc", "T_susp", "T_tire"):
                if n_peaks(getattr(sw, attr)) >= 2:
                    who.append(f"{m}:{attr}")
        two[c] = bool(who)
        nums[f"{c:.0%}: curves with two peaks"] = ", ".join(who) or "none"
    ok = [two[0.25], two[0.5], not two[0.75], not two[1.0]]
    return Finding(
        "rig_2dof", "§4.6",
        "\"the system behaves like a 2 d-o-f system only when the damping is at 25% and 50% of the full capacity\"",
        nums, count_true(ok),
        "a capacity shows 2-DOF behaviour if any of firm/normal/soft/type 4 has two peaks in T_acc, T_susp or "
        "T_tire; agrees if that is so at 25 % and 50 % and not at 75 % and 100 %",
        "" if all(ok) else (
            "differs at " + ", ".join(f"{c:.0%}" for c, o in zip((0.25, 0.5, 0.75, 1.0), ok) if not o)
            + ": the two-peak criterion is met there by the curves listed (a switching damper such as type 4 "
            "has the soft setting's lightly damped modes during its off stage, so its suspension deflection can "
            "show both natural frequencies even at full capacity), while the thesis judged the acceleration plots"
        ),
    )


@needs_inputs("rig_firm_1", "rig_normal_1", "rig_soft_1", "rigf_firm", "rigf_normal", "rigf_soft")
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
        nums, count_true(ok),
        "peak T_acc ordered firm > normal > soft, with and without guide friction",
        "" if all(ok) else "order differs (see numbers)",
    )


@needs_inputs("rigf_probe_soft", "rigf_probe_type4")
def f_rig_type4_vs_soft(inp: Mapping[str, Any]) -> Finding:
    s, t = inp["rigf_probe_soft"], inp["rigf_probe_type4"]
    ratio = np.asarray(t.T_acc) / np.asarray(s.T_acc)
    om = list(np.round(np.asarray(s.omega_rad_s), 2))
    nums = {f"type 4 / soft T_acc at {w:g} rad/s": rounded(float(r)) for w, r in zip(om, ratio)}
    low = float(np.max(np.abs(ratio[:3] - 1.0)))
    ok = [low < 0.15, ratio[om.index(10.7)] > 1.0, ratio[om.index(11.3)] < 1.0]
    return Finding(
        "rig_type4_vs_soft", "§4.6",
        "\"The response of SA-type 4 suspension is very similar to the soft type suspension at lower frequencies "
        "but inferior for frequencies up to 10.7 rad/s (1.7 Hz), and is better at 11.3 rad/s (1.8 Hz)\" (experiment)",
        nums, count_true(ok),
        "modified analytical model (8.6 N friction): |type4/soft - 1| < 0.15 at 3-5 rad/s; ratio > 1 at 10.7 rad/s; "
        "ratio < 1 at 11.3 rad/s",
        "" if all(ok) else "SAQ (model, not the measurement) differs: " + ", ".join(
            n for n, o in zip(("similar at low ω", "worse at 10.7", "better at 11.3"), ok) if not o),
    )


@needs_inputs("rigf_firm", "rigf_normal", "rigf_soft", "rigf_type4")
def f_rig_susp(inp: Mapping[str, Any]) -> Finding:
    pk = {m: float(np.nanmax(inp[f"rigf_{m}"].T_susp)) for m in _MODES}
    lo = mean_in_band(inp["rigf_type4"], 0.0, 5.0, "T_susp") / mean_in_band(inp["rigf_soft"], 0.0, 5.0, "T_susp")
    hi = mean_in_band(inp["rigf_type4"], 5.0, 20.0, "T_susp") / mean_in_band(inp["rigf_soft"], 5.0, 20.0, "T_susp")
    nums = {"peak T_susp firm/normal/soft/type4 [s]": ", ".join(f"{pk[m]:.3g}" for m in _MODES),
            "type4/soft T_susp below 5 rad/s": rounded(lo), "type4/soft T_susp 5-20 rad/s": rounded(hi)}
    ok = [pk["soft"] > max(pk["firm"], pk["normal"]), lo < 0.9, abs(hi - 1.0) < 0.2]
    return Finding(
        "rig_susp", "§4.6",
        "\"the experimental suspension deflection ... is more in case of the soft suspension, compared to the firm "
        "and normal ... SA-type 4 is small in the low frequency range up to 5 rad/s and after this frequency ... "
        "similar to that of the soft type\"",
        nums, count_true(ok),
        "with 8.6 N friction: soft has the largest peak T_susp of the passive modes; type4/soft < 0.9 below 5 rad/s; "
        "|type4/soft - 1| < 0.2 over 5-20 rad/s",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("soft largest", "type 4 small below 5 rad/s",
                                                                    "type 4 ≈ soft above"), ok) if not o),
    )


@needs_inputs("rigf_firm", "rigf_normal", "rigf_soft", "rigf_type4")
def f_rig_tire(inp: Mapping[str, Any]) -> Finding:
    m3 = ("firm", "normal", "soft")
    low = {m: mean_in_band(inp[f"rigf_{m}"], 0.0, 3.0, "T_tire") for m in m3}
    mid = {m: mean_in_band(inp[f"rigf_{m}"], 8.0, 30.0, "T_tire") for m in m3}
    high = {m: mean_in_band(inp[f"rigf_{m}"], 30.0, 1e9, "T_tire") for m in m3}
    f512 = mean_in_band(inp["rigf_type4"], 5.0, 12.0, "T_tire") / mean_in_band(inp["rigf_firm"], 5.0, 12.0, "T_tire")
    spread = lambda d: max(d.values()) / min(d.values()) - 1.0  # noqa: E731
    nums = {"spread of firm/normal/soft T_tire below 3 rad/s": rounded(spread(low)),
            "T_tire 8-30 rad/s firm/normal/soft [s]": ", ".join(f"{mid[m]:.3g}" for m in m3),
            "spread above 30 rad/s": rounded(spread(high)), "type4/firm T_tire 5-12 rad/s": rounded(f512)}
    ok = [spread(low) < 0.1, mid["firm"] > mid["normal"] > mid["soft"], spread(high) < 0.15, abs(f512 - 1) < 0.15]
    return Finding(
        "rig_tire", "§4.6",
        "\"tire deflection ... for firm, normal, and soft ... similar in the low frequencies and for 8-30 rad/s, the "
        "response for firm type is higher than normal ... higher than soft. Beyond 30 rad/s, all three ... similar. "
        "The response of the SA-type 4 suspension follows closely the firm type ... 5-12 rad/s\"",
        nums, count_true(ok),
        "with 8.6 N friction: spread < 10 % below 3 rad/s; firm > normal > soft over 8-30 rad/s; spread < 15 % above "
        "30 rad/s; |type4/firm - 1| < 0.15 over 5-12 rad/s",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("similar low", "order 8-30", "similar high",
                                                                    "type 4 ≈ firm 5-12"), ok) if not o),
    )


@needs_inputs()
def f_correlation(inp: Mapping[str, Any]) -> Finding:
    return Finding(
        "exp_correlation", "§4.6",
        "\"The analytical responses in general have similar behavior as observed in experimental testing and have "
        "good correlation at low frequencies ... analytically predicted tire response seems to be higher\"",
        {}, "n/a", "needs the measured responses of Figs. 4.22-4.39, which SAQ does not hold",
        "no experimental data in SAQ",
    )


@needs_inputs(*[f"hist_rig_t4_{f:g}" for f in (1.0, 1.5, 1.8)], *[f"hist_rigf_t4_{f:g}" for f in (1.0, 1.5, 1.8)],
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
    nums["limit 1/(3·0.18 s) [Hz] (thesis: 3 switchings per period)"] = rounded(f_lim3)
    if n_typ:
        nums[f"limit 1/({n_typ}·0.18 s) [Hz] (SAQ count)"] = rounded(1.0 / (n_typ * SWITCH_TIME_S))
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
    nums["graph: lowest frequency with > 10 % loss of T_acc [Hz]"] = rounded(onset)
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


@needs_inputs("veh_firm", "veh_normal", "veh_soft", "veh_type4")
def f_vehicle(inp: Mapping[str, Any]) -> Finding:
    veh = params_for("vehicle", 0.0)
    wn1, wn2 = veh.natural_frequencies_rad_s()
    nums: dict[str, Any] = {"vehicle ω_n1, ω_n2 [rad/s]": f"{wn1:.3g}, {wn2:.3g}"}
    vals: dict[str, dict[str, float]] = {}
    for attr in ("T_acc", "T_susp", "T_tire"):
        for w, band in ((wn1, "n1"), (wn2, "n2")):
            v = {m: max(interp_at(inp[f"veh_{m}"], f * w, attr) for f in (0.85, 1.0, 1.18)) for m in _MODES}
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
        nums, count_true(ok),
        "peak T_acc (0.85-1.18 ω_n) of type 4 <= all passive modes at ω_n1 and at ω_n2; and T_susp, T_tire of "
        "type 4 below the worst passive mode at both (a 'compromise'); agrees if the 3 checks hold",
        "" if all(ok) else "failed: " + ", ".join(n for n, o in zip(("min T_acc at ω_n1", "min T_acc at ω_n2",
                                                                    "susp/tire compromise"), ok) if not o),
    )
