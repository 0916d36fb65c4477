"""The findings table of ``saq figures`` (§3.7, §4.6, §5.2, §4.4): each verdict follows from its own numbers.

Not a snapshot of the verdicts: for every finding this file restates its rule (the
``rule`` prose of ``saq_sweep.thesis.findings``) as a function of the *published* numbers
(``Finding.numbers``, what the report shows), written here from the prose and the numbers'
names without SAQ's helpers, and checks that it gives the verdict the report prints.  A
physics change that moves a number across its threshold must move the verdict with it;
a verdict that does not follow from the numbers beside it fails.  The perturbation test
shows each restated rule can fail; the one pinned verdicts are those the docs state.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from saq_sweep.thesis.findings import compute_findings

#: With test_findings.py on one xdist worker: the shared ``finding_inputs`` is computed once.
pytestmark = pytest.mark.xdist_group("findings")

SA = ("type 1", "type 2*", "type 3")
ANY = frozenset({"agrees", "partly", "disagrees"})


@pytest.fixture(scope="module")
def findings(finding_inputs):
    return {f.id: f for f in compute_findings(finding_inputs)}


# ----------------------------------------------------------------------------- reading the numbers


def _key(n: dict, prefix: str) -> str:  # the name of the one number that starts with prefix
    hits = [k for k in n if k.startswith(prefix)]
    assert len(hits) == 1, (prefix, list(n))
    return hits[0]


def _one(n: dict, prefix: str):  # the value of that number
    return n[_key(n, prefix)]


def _floats(s) -> list[float]:  # "1.2, nan, 3" -> [1.2, nan, 3.0]
    return [float(x) for x in str(s).split(",")]


def _tally(checks) -> str:  # all checks hold: agrees; some: partly; none: disagrees
    checks = [bool(c) for c in checks]
    return "agrees" if all(checks) else ("partly" if any(checks) else "disagrees")


def _is_num(v) -> bool:  # a number, not a status string ("no history")
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# ----------------------------------------------------------------------------- the rules, restated
# Each: numbers -> verdict (or the set of verdicts the numbers allow, where the rule needs more).


def r_lockup(n):  # locked a positive fraction of the period at ω/ω1 = 0.5, and x1'' jumping by > 5 % of its
    # peak at break-away (the statement's "sharp spike"), for type 1 and type 3
    locks = [_is_num(v := n[f"{t} lock-up fraction @ω/ω1=0.5"]) and v > 0 for t in ("t1", "t3")]
    spikes = [_is_num(j := n.get(f"{t} x1'' jump at break-away / max|x1''| @0.5")) and j > 0.05 for t in ("t1", "t3")]
    return _tally(locks + spikes)


def r_type1_phi(n):  # Φ>0 for > 50 % at ω/ω1 = 5; that share the largest of 0.5, 1, 5; > 50 % at all three
    fr = {r: n[f"fraction of period with Φ>0 @ω/ω1={r}"] for r in ("0.5", "1", "5")}
    return _tally([fr["5"] > 0.5, fr["5"] >= max(fr.values()), min(fr.values()) > 0.5])


def r_type3_phi(n):  # at each of ω/ω1 = 0.5, 1, 5: >= 2 sign changes of Φ; x1'' = 0 for > 50 % of the on-stage
    return _tally([c for r in ("0.5", "1", "5") for c in (
        n[f"Φ sign changes per period @ω/ω1={r}"] >= 2, n[f"share of on-stage with |x1''|<1e-6 max @ω/ω1={r}"] > 0.5)])


def r_accel_natural(n):  # each SA law: T_acc/passive < 1 at ω_n1 and > 1 at ω_n2
    return _tally([c for law in SA for c in (
        n[f"{law} T_acc/passive at ω_n1"] < 1.0, n[f"{law} T_acc/passive at ω_n2"] > 1.0)])


def r_type1_best_n1(n):  # type 1 has the lowest peak T_acc at ω_n1 of the three SA laws
    v = {law: n[f"{law} peak T_acc at ω_n1 [1/s]"] for law in SA}
    return "agrees" if v["type 1"] <= min(v.values()) else "disagrees"


def r_type3_best_mid(n):  # type 3 has the lowest geometric-mean T_acc between the natural frequencies (of all listed)
    v = {k: x for k, x in n.items() if "T_acc geometric mean 2ω_n1..ω_n2/2" in k}
    assert len(v) == 4, v  # the three SA laws and passive ζ=0.25
    return "agrees" if n["type 3 T_acc geometric mean 2ω_n1..ω_n2/2 [1/s]"] <= min(v.values()) else "disagrees"


def r_type2s_compromise(n):  # (1) type 2* has the smallest worst-case ratio over ω_n1, ω_n2; (2) between: 1.0-1.5 × passive
    worst = {law: n[f"{law} worse of the two ratios to passive at ω_n1, ω_n2"] for law in SA}
    mid = n["type 2* / passive, T_acc between the natural frequencies"]
    return _tally([worst["type 2*"] <= min(worst.values()), 1.0 <= mid <= 1.5])


def r_type2_unstable(n):  # agrees: any diverged; partly: none, but sliding / chattering / not periodic; else disagrees
    if _one(n, "diverged (of ") > 0:
        return "agrees"
    odd = (_one(n, "converged sliding on x1' = 0 (of "), _one(n, "chattering (of "), _one(n, "not_converged (of "))
    return "partly" if any(odd) else "disagrees"


def r_type3_alpha_gt1(n):
    # agrees: a diverged steady-state search or plain run while the damper only dissipates (min F_d·vr >= -1e-6 max);
    # partly: nothing diverged, but some band frequency has no stable orbit and shooting's orbit there has |μ| >= 1
    diverged = "diverged" in _one(n, "steady-state status at ").split(", ") + \
        n["plain integration (100 periods): status"].split(", ")
    injected = any(p < -1e-6 for p in _floats(n["plain integration: min F_d·vr / max|F_d·vr| per run"]))
    mu = n["  there: |μ| of the periodic orbit shooting found (>= 1: it repels)"]
    repel = mu != "none" and any(m >= 1.0 for m in _floats(mu))  # nan (no orbit found) does not repel
    if diverged and not injected:
        return "agrees"
    return "partly" if repel and not diverged else "disagrees"


def r_susp(n):  # agrees: type 2* lowest at >= 90 % from 0.5ω_n1 up and type 3/passive > 1 below ω_n1;
    # partly: one of them, or type 2* lowest at >= 50 %
    share = n["share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp"]
    low3 = n["type 3 / passive T_susp below ω_n1 (geometric mean)"]
    if share >= 0.9 and low3 > 1.0:
        return "agrees"
    return "partly" if share >= 0.5 or low3 > 1.0 else "disagrees"


def r_tire(n):  # types 1, 3 worse than passive low and at ω_n2; type 2* best worst-case; type 2* >= passive between
    worst = {law: n[f"{law} worst T_tire ratio to passive (low, ω_n1, ω_n2)"] for law in SA}
    return _tally([c for law in ("type 1", "type 3") for c in (
        n[f"{law} / passive T_tire below ω_n1"] > 1.0, n[f"{law} / passive T_tire at ω_n2"] > 1.0)]
        + [worst["type 2*"] <= min(worst.values()), n["type 2* / passive T_tire between the natural frequencies"] >= 1.0])


def r_zero_finder(n):  # without a zero finder, for types 1 and 3, the largest deviation near ω_n1/ω_n2 exceeds the
    # largest elsewhere: for T_acc and for the deflections -> agrees; for one of the two -> partly
    # (a nan "near": the approximate solution settles at none of those frequencies -- not "larger")
    def near(what):
        return all(n[f"{law} none: max rel. deviation of {what} near ω_n1/ω_n2"]
                   > n[f"{law} none: max rel. deviation of {what} elsewhere"] for law in ("type 1", "type 3"))
    acc, defl = near("T_acc"), near("T_susp, T_tire")
    return "agrees" if acc and defl else ("partly" if acc or defl else "disagrees")


def r_rig_single_peak(n):  # at 100 %: exactly one T_acc peak, lying between ω_n1 and ω_n2, for all four modes
    wn1, wn2 = _floats(n["rig ω_n1, ω_n2 [rad/s]"])
    peaks = [_floats(v) for k, v in n.items() if k.endswith("100%: T_acc peaks, peak ω [rad/s]")]
    assert len(peaks) == 4, n
    return _tally(count == 1 and wn1 < w < wn2 for count, w in peaks)


def r_rig_2dof(n):  # a capacity is 2-DOF if any curve has two peaks; agrees if at 25 %, 50 % and not 75 %, 100 %
    two = {c: n[f"{c}: curves with two peaks"] != "none" for c in ("25%", "50%", "75%", "100%")}
    return _tally([two["25%"], two["50%"], not two["75%"], not two["100%"]])


def r_rig_accel_order(n):  # peak T_acc firm > normal > soft, frictionless and with friction
    orders = [_floats(v) for k, v in n.items() if k.endswith("peak T_acc firm/normal/soft [1/s]")]
    assert len(orders) == 2, n
    return _tally(f > m > s for f, m, s in orders)


def r_rig_type4_vs_soft(n):  # type4/soft within 15 % at 3-5 rad/s; > 1 at 10.7 rad/s; < 1 at 11.3 rad/s
    r = {w: n[f"type 4 / soft T_acc at {w} rad/s"] for w in ("3", "4", "5", "10.7", "11.3")}
    return _tally([max(abs(r[w] - 1.0) for w in ("3", "4", "5")) < 0.15, r["10.7"] > 1.0, r["11.3"] < 1.0])


def r_rig_susp(n):  # soft largest peak T_susp of the passive modes; type4/soft < 0.9 below 5; within 20 % at 5-20
    firm, normal, soft, _ = _floats(n["peak T_susp firm/normal/soft/type4 [s]"])
    return _tally([soft > max(firm, normal), n["type4/soft T_susp below 5 rad/s"] < 0.9,
                   abs(n["type4/soft T_susp 5-20 rad/s"] - 1.0) < 0.2])


def r_rig_tire(n):  # spread < 10 % below 3; firm > normal > soft over 8-30; spread < 15 % above 30; type4≈firm 5-12
    firm, normal, soft = _floats(n["T_tire 8-30 rad/s firm/normal/soft [s]"])
    return _tally([n["spread of firm/normal/soft T_tire below 3 rad/s"] < 0.1, firm > normal > soft,
                   n["spread above 30 rad/s"] < 0.15, abs(n["type4/firm T_tire 5-12 rad/s"] - 1.0) < 0.15])


def r_correlation(n):  # needs measured responses SAQ does not hold: n/a, with no numbers
    return "n/a" if not n else "numbers without a rule"


def r_switching_limit(n):  # agrees: every Φ count is 3 and the 180 ms graph run first loses > 10 % within 0.2 Hz
    # of 1/(3·0.18 s); partly: such a loss appears elsewhere; disagrees: none
    counts = [v for k, v in n.items() if "Φ sign changes per period" in k and _is_num(v)]  # a status: no history
    onset = n["graph: lowest frequency with > 10 % loss of T_acc [Hz]"]
    thesis = n["limit 1/(3·0.18 s) [Hz] (thesis: 3 switchings per period)"]
    if counts and all(c == 3 for c in counts) and math.isfinite(onset) and abs(onset - thesis) < 0.2:
        return "agrees"
    return "partly" if math.isfinite(onset) else "disagrees"


def r_vehicle(n):  # type 4 T_acc <= every passive mode at ω_n1 and at ω_n2; T_susp, T_tire below the worst at both
    v = {(a, b): _floats(n[f"{a} at ω_{b} firm/normal/soft/type4"]) for a in ("T_acc", "T_susp", "T_tire")
         for b in ("n1", "n2")}
    acc = [v["T_acc", b][3] <= min(v["T_acc", b][:3]) for b in ("n1", "n2")]
    comp = all(v[a, b][3] < max(v[a, b][:3]) for a in ("T_susp", "T_tire") for b in ("n1", "n2"))
    return _tally(acc + [comp])


RULES = {
    "lockup": r_lockup, "type1_phi": r_type1_phi, "type3_phi": r_type3_phi, "accel_natural": r_accel_natural,
    "type1_best_n1": r_type1_best_n1, "type3_best_mid": r_type3_best_mid, "type2s_compromise": r_type2s_compromise,
    "type2_unstable": r_type2_unstable, "type3_alpha_gt1": r_type3_alpha_gt1, "susp_deflection": r_susp,
    "tire_deflection": r_tire, "zero_finder": r_zero_finder, "rig_single_peak": r_rig_single_peak,
    "rig_2dof": r_rig_2dof, "rig_accel_order": r_rig_accel_order, "rig_type4_vs_soft": r_rig_type4_vs_soft,
    "rig_susp": r_rig_susp, "rig_tire": r_rig_tire, "exp_correlation": r_correlation,
    "switching_limit": r_switching_limit, "vehicle_type4": r_vehicle,
}


def _allowed(rule, numbers) -> frozenset:
    got = rule(numbers)
    return frozenset({got}) if isinstance(got, str) else got


# ----------------------------------------------------------------------------- tests


@pytest.mark.timeout(1200)
def test_every_verdict_follows_from_its_published_numbers(findings) -> None:
    assert set(findings) == set(RULES), "a finding without a restated rule here (or a rule without a finding)"
    wrong = {k: (f.verdict, sorted(_allowed(RULES[k], f.numbers))) for k, f in findings.items()
             if f.verdict not in _allowed(RULES[k], f.numbers)}
    assert not wrong, f"verdict vs what its numbers give: {wrong}"


def test_derived_numbers_agree_with_the_numbers_they_summarise(findings) -> None:
    # susp_deflection: the share is that of type 2* in the per-frequency list from 0.5ω_n1 up (the probes sit at
    # 0.3 and 0.5 ω_n1, Table 3.1 ω_n1 = 7.78 rad/s, so 0.4 ω_n1 separates them)
    n = findings["susp_deflection"].numbers
    best = [(float(w), who) for w, who in (e.split(":") for e in n["lowest T_susp at each probe frequency"].split(", "))]
    up = [who for w, who in best if w > 0.4 * 7.78]
    share = n["share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp"]
    assert share == pytest.approx(up.count("type 2*") / len(up), abs=1e-3)
    # switching_limit: the onset is the lowest graph frequency whose 180 ms / instant T_acc ratio exceeds 1.1
    n = findings["switching_limit"].numbers
    loss = [float(k.split("@")[1].split(" Hz")[0]) for k, v in n.items()
            if k.startswith("graph @") and "T_acc 180 ms / instant" in k and _floats(v)[0] > 1.1]
    onset = n["graph: lowest frequency with > 10 % loss of T_acc [Hz]"]
    assert (min(loss) == onset) if loss else math.isnan(onset)


_RIG_W = ("3", "4", "5", "10.7", "11.3")
_T3_RUNS, _T3_POWER = "plain integration (100 periods): status", "plain integration: min F_d·vr / max|F_d·vr| per run"
#: (finding, published numbers to overwrite -- by the start of their name --, the verdict the restated rule must
#: then give).  Two cases of different verdicts a finding, so each rule is seen to flip whichever way SAQ's numbers lie.
PERTURB = [
    ("lockup", {"t1 lock-up fraction @ω/ω1=0.5": 0.2, "t3 lock-up fraction @ω/ω1=0.5": 0.1,
                "t1 x1'' jump at break-away": 0.3, "t3 x1'' jump at break-away": 0.06}, "agrees"),
    ("lockup", {"t1 lock-up fraction @ω/ω1=0.5": 0.2, "t3 lock-up fraction @ω/ω1=0.5": 0.0}, "partly"),
    ("lockup", {"t1 lock-up fraction @ω/ω1=0.5": 0.0, "t3 lock-up fraction @ω/ω1=0.5": 0.0}, "disagrees"),
    ("accel_natural", {f"{s} T_acc/passive at ω_n{i}": x for s in SA for i, x in ((1, 0.9), (2, 1.1))}, "agrees"),
    ("accel_natural", {f"{s} T_acc/passive at ω_n{i}": x for s in SA for i, x in ((1, 0.9), (2, 0.99))}, "partly"),
    ("type1_best_n1", {"type 1 peak T_acc at ω_n1 [1/s]": 10.0, "type 2* peak T_acc at ω_n1 [1/s]": 9.9}, "disagrees"),
    ("type1_best_n1", {"type 1 peak T_acc at ω_n1 [1/s]": 9.8, "type 2* peak T_acc at ω_n1 [1/s]": 9.9,
                       "type 3 peak T_acc at ω_n1 [1/s]": 9.9}, "agrees"),
    ("type2_unstable", {"diverged (of ": 1}, "agrees"),
    ("type2_unstable", {"diverged (of ": 0, "chattering (of ": 0, "not_converged (of ": 0,
                        "converged sliding on x1' = 0 (of ": 0}, "disagrees"),
    ("type3_alpha_gt1", {_T3_RUNS: "ok, diverged, ok, ok, ok, ok", _T3_POWER: "0, 0, 0, 0, 0, -1e-7"}, "agrees"),
    ("type3_alpha_gt1", {_T3_RUNS: "ok, diverged, ok, ok, ok, ok", _T3_POWER: "0, -0.3, 0, 0, 0, 0"}, "disagrees"),
    ("type3_alpha_gt1", {_T3_RUNS: "ok, ok, ok, ok, ok, ok",
                         "  there: |μ| of the periodic orbit shooting found (>= 1: it repels)": "nan, 0.999"}, "disagrees"),
    ("susp_deflection", {"share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp": 0.9,
                         "type 3 / passive T_susp below ω_n1 (geometric mean)": 1.01}, "agrees"),
    ("susp_deflection", {"share of probe frequencies ω >= 0.5ω_n1 where type 2* has the lowest T_susp": 0.49,
                         "type 3 / passive T_susp below ω_n1 (geometric mean)": 1.0}, "disagrees"),
    ("rig_type4_vs_soft", {f"type 4 / soft T_acc at {w} rad/s": x for w, x in zip(_RIG_W, (1.1, 0.9, 1, 1.05, 0.95))},
     "agrees"),
    ("rig_type4_vs_soft", {f"type 4 / soft T_acc at {w} rad/s": x for w, x in zip(_RIG_W, (1.16, 1, 1, 1, 1))},
     "disagrees"),
    ("switching_limit", {**{f"{w}: Φ sign changes per period @{h} Hz": 3 for w in ("frictionless", "8.6 N friction")
                            for h in ("1", "1.5", "1.8")}, "graph: lowest frequency with > 10 % loss of T_acc [Hz]": 1.8},
     "agrees"),
    ("switching_limit", {"graph: lowest frequency with > 10 % loss of T_acc [Hz]": math.nan}, "disagrees"),
    ("rig_single_peak", {"soft 100%: T_acc peaks": "2, 12.3"}, "partly"),
    ("rig_single_peak", {"firm 100%: T_acc peaks": "1, 150"}, "partly"),  # one peak, but above ω_n2
]


@pytest.mark.parametrize("fid, change, expected", PERTURB, ids=[f"{c[0]}-{i}" for i, c in enumerate(PERTURB)])
def test_restated_rule_follows_its_numbers_across_a_threshold(findings, fid, change, expected) -> None:
    numbers = dict(findings[fid].numbers)
    numbers.update({_key(numbers, start): x for start, x in change.items()})  # published numbers only
    assert _allowed(RULES[fid], numbers) == (frozenset({expected}) if isinstance(expected, str) else expected)


#: Verdicts the docs state in prose (the only ones pinned here).
DOC_VERDICTS = {
    # docs/validation.md, "Lock-up and its sharp spike": "the spike it sees at break-away does not occur ...
    # Judged *partly*"
    "lockup": "partly",
    # docs/validation.md:22-26: the zero-finder study -- "the thesis' steady `none` curves cannot be reproduced:
    # a *disagreement*, with that reason"
    "zero_finder": "disagrees",
    # docs/validation.md:27-31: "Unstable" laws (type 2; type 3 with α > 1) ... "judged *partly*"
    # (docs/engines-and-accuracy.md:45-50: "`saq figures` judges that claim `partly`")
    "type2_unstable": "partly",
    "type3_alpha_gt1": "partly",
}


def test_verdicts_the_docs_state(findings, repo_root: Path) -> None:
    doc = (repo_root / "docs" / "validation.md").read_text(encoding="utf-8")
    assert "a *disagreement*, with that reason" in doc and "judged *partly*" in doc  # else update DOC_VERDICTS
    assert "the spike it sees at break-away does not occur" in doc and "Judged *partly*." in doc
    assert {k: findings[k].verdict for k in DOC_VERDICTS} == DOC_VERDICTS


def test_disagreements_are_explained_and_backed_by_numbers(findings) -> None:
    for f in findings.values():
        if f.verdict != "n/a":
            assert f.numbers, f.id
        if f.verdict in ("partly", "disagrees", "n/a"):
            assert len(f.reason) > 20, f.id
