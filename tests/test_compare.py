"""``saq compare`` and ``saq_sweep.analysis.compare``: every law on one car, the band
table, the literature's claims (Savaresi et al. 2005; Savaresi & Spelta 2007; Valášek
et al. 1997)."""

from __future__ import annotations

import csv
import math
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from saq_controller.laws import LAWS
from saq_plant.model.params import preset
from saq_plant.model.steady import log_omegas, steady_state
from saq_sweep.analysis.compare import (BANDS, COMPARE_CASES, CompareCase, Comparison, band_rows, check_claims,
                                       compare_laws)

P = preset("chalasani")


def saq(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_cases_cover_every_law_beyond_the_thesis_on_one_damper_range():
    laws = {c.law for c in COMPARE_CASES}
    assert {"passive", "active-lqr", "type1", "groundhook", "hybrid", "add", "shadd", "pdd", "clipped-lqr"} <= laws
    assert laws <= set(LAWS)
    for c in COMPARE_CASES:  # the two-state laws share [zeta_min, zeta] = [0.05, 0.707]
        if c.family == "two-state":
            built = c.build(P)
            soft = built.force_spec(False).linear.get("vr", 0.0)
            firm = getattr(built, "c_max_Ns_m", None) or built.force_spec(True).linear.get("vr")
            assert soft == pytest.approx(P.c_from_zeta(0.05), rel=1e-12), c.key
            assert firm == pytest.approx(P.c_from_zeta(0.707), rel=1e-12), c.key


def _synthetic(values: dict[str, dict[str, float]], omegas: np.ndarray) -> Comparison:
    """A comparison whose every case is constant per band (to test the condensing)."""
    w1, w2 = P.natural_frequencies_rad_s()
    cases = tuple(CompareCase(k, k, "passive" if k == "passive" else "type1",
                              role="reference" if k == "passive" else "semi-active") for k in values)
    T = {k: {n: np.full(len(omegas), v[n]) for n in ("T_acc", "T_susp", "T_tire")} for k, v in values.items()}
    status = {k: ("converged",) * len(omegas) for k in values}
    return Comparison("chalasani", 0.01, omegas, (w1, w2), cases, T, status)


def test_band_rows_condense_and_claims_decide_on_them():
    omegas = np.array([float(w) for w in log_omegas(1.0, 150.0, 60)])
    comp = _synthetic({"passive": {"T_acc": 10.0, "T_susp": 1.0, "T_tire": 1.0},
                       "sh2": {"T_acc": 4.0, "T_susp": 0.5, "T_tire": 2.0},
                       "add": {"T_acc": 5.0, "T_susp": 0.5, "T_tire": 3.0},
                       "type4": {"T_acc": 6.0, "T_susp": 0.5, "T_tire": 0.5},
                       "groundhook": {"T_acc": 9.0, "T_susp": 2.0, "T_tire": 0.25}}, omegas)
    rows = {r.key: r for r in band_rows(comp)}
    assert rows["add"].values["between"] == pytest.approx(5.0) and rows["add"].ratio_to_passive["body"] == 0.5
    claims = check_claims(list(rows.values()))
    by = {c.claim.split()[0]: c for c in claims}
    assert by["ADD"].holds is False  # sh2 (4.0) beats ADD (5.0) between the resonances here
    assert by["groundhook"].holds is True  # 0.25 is the lowest T_tire
    # a band where under half the frequencies converged has no value, and its claim no verdict
    mask = (omegas > comp.natural_frequencies_rad_s[1] / 1.4)
    comp.T["groundhook"]["T_tire"][mask] = math.nan
    rows2 = {r.key: r for r in band_rows(comp)}
    assert rows2["groundhook"].values["wheel_hop"] is None and rows2["groundhook"].coverage["wheel_hop"] < 0.5
    assert next(c for c in check_claims(list(rows2.values())) if c.claim.startswith("groundhook")).holds is None


def test_compare_laws_equals_each_laws_own_steady_state():
    omegas = [3.0, 30.0]
    comp = compare_laws(P, omegas, 0.01, cases=[c for c in COMPARE_CASES if c.key in ("passive", "add", "sh2")])
    for c in comp.cases:
        law = c.build(P)
        for i, w in enumerate(omegas):
            r = steady_state(P, law, w, 0.01)
            assert comp.status[c.key][i] == r.status
            if r.converged:
                assert comp.T[c.key]["T_acc"][i] == r.T_acc


#: The tests on ``compare_run`` share one xdist worker (scripts/test.sh: --dist loadgroup),
#: so that the command runs once.
SAQ_COMPARE_RUN = pytest.mark.xdist_group("saq_compare_run")


@pytest.fixture(scope="module")
def compare_run(tmp_path_factory):
    """One ``saq compare`` on 16 frequencies of 1-150 rad/s (serial): its folder."""
    out = tmp_path_factory.mktemp("compare") / "cmp"
    proc = saq("compare", "--omega", "1:150:16", "--jobs", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out


@SAQ_COMPARE_RUN
def test_saq_compare_writes_its_files_and_refuses_bad_input(compare_run, tmp_path):
    out = compare_run
    with (out / "compare.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 16 * len(COMPARE_CASES)
    assert {r["case"] for r in rows} == {c.key for c in COMPARE_CASES}
    assert {r["law"] for r in rows} >= {"passive", "active-lqr", "add", "pdd", "type2star"}
    for r in rows:
        assert (r["T_acc"] == "") == (r["status"] != "converged")
    text = (out / "compare.md").read_text()
    for band in BANDS.values():
        assert band[0] in text
    assert "The literature's claims" in text
    record = yaml.safe_load((out / "run.yaml").read_text())
    assert len(record["claims"]) == 4 and all(c["holds"] in (True, False, None) for c in record["claims"])
    assert (out / "compare.png").stat().st_size > 10_000
    again = saq("compare", "--omega", "1:150:4", "--out", str(out))
    assert again.returncode == 2 and again.stderr.count("\n") == 1 and "--out" in again.stderr
    bad = saq("compare", "--omega", "1:150:4", "--jobs", "-1", "--out", str(tmp_path / "b"))
    assert bad.returncode == 2 and "--jobs" in bad.stderr and not (tmp_path / "b").exists()
    fric = saq("compare", "--omega", "1:150:4", "--friction", "8.6", "--out", str(tmp_path / "f"))
    assert fric.returncode == 2 and "--friction" in fric.stderr and not (tmp_path / "f").exists()


def _bands_from_csv(path, w1: float, w2: float) -> dict[str, dict[str, float | None]]:
    """The band values of docs/cli.md (``saq compare``), recomputed here from compare.csv:
    body [w1/1.4, 1.4 w1] max T_acc, between [2 w1, w2/2] mean T_acc, wheel hop
    [w2/1.4, 1.4 w2] max T_tire, travel (whole band) max T_susp; over the converged
    frequencies, None where under half of the band's frequencies converged."""
    bands = {"body": ((w1 / 1.4, 1.4 * w1), "T_acc", max), "between": ((2 * w1, w2 / 2), "T_acc", None),
             "wheel_hop": ((w2 / 1.4, 1.4 * w2), "T_tire", max), "travel": ((0.0, math.inf), "T_susp", max)}
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    out: dict[str, dict[str, float | None]] = {}
    for case in dict.fromkeys(r["case"] for r in rows):
        out[case] = {}
        for band, ((lo, hi), column, how) in bands.items():
            inside = [r for r in rows if r["case"] == case and lo <= float(r["omega_rad_s"]) <= hi]
            vals = [float(r[column]) for r in inside if r["status"] == "converged"]
            enough = inside and vals and 2 * len(vals) >= len(inside)
            out[case][band] = (max(vals) if how else sum(vals) / len(vals)) if enough else None
    return out


@SAQ_COMPARE_RUN
def test_saq_compare_verdicts_agree_and_follow_from_its_numbers(compare_run):
    """The four claims of docs/cli.md (``saq compare``) on ``chalasani``, each *agrees*:
    ADD the best comfort of the two-state laws between the resonances (Savaresi et al.
    2005), two-state sky-hook beats ADD at the body resonance and SH-ADD keeps the better
    of both (Savaresi & Spelta 2007), groundhook the best road holding of the semi-active
    laws at wheel hop (Valasek et al. 1997).  Each verdict is recomputed here from the
    numbers it rests on (compare.csv, band rules of docs/cli.md), not taken from SAQ.
    Observed on 16 frequencies: between add 3.43 / sh2 6.74 / type4 9.76; body sh2 11.3 /
    shadd 11.3 / add 23.4; wheel hop groundhook15 0.0193, next hybrid 0.0253."""
    out = compare_run
    record = yaml.safe_load((out / "run.yaml").read_text())
    w1, w2 = record["natural_frequencies_rad_s"]
    assert (w1, w2) == pytest.approx(P.natural_frequencies_rad_s(), rel=1e-12)
    v = _bands_from_csv(out / "compare.csv", w1, w2)
    reported = {r["law"]: r for r in record["bands"]}  # run.yaml's band values: the same numbers
    for case, bands in v.items():
        for band, value in bands.items():
            assert reported[case][band] == (None if value is None else pytest.approx(value, rel=1e-12)), (case, band)
    roles = {c["key"]: c["role"] for c in record["cases"]}

    def lowest(band: str, keys) -> str:
        have = {k: v[k][band] for k in keys}
        assert None not in have.values(), (band, have)  # every claim here is decidable on this grid
        return min(have, key=have.__getitem__)

    hop = [k for k in v if roles[k] == "semi-active" and v[k]["wheel_hop"] is not None]
    assert any(k.startswith("groundhook") for k in hop)
    expected = [
        lowest("between", ("sh2", "type4", "add")) == "add",
        lowest("body", ("sh2", "add")) == "sh2",
        lowest("wheel_hop", hop).startswith("groundhook"),
        v["shadd"]["body"] < v["add"]["body"] and v["shadd"]["between"] < v["sh2"]["between"],
    ]
    claims = record["claims"]
    assert [c["holds"] for c in claims] == expected, [(c["claim"], c["holds"]) for c in claims]
    assert expected == [True] * 4, [c["claim"] for c, e in zip(claims, expected) if not e]
    # the reported details quote the numbers the verdicts rest on
    def quotes(detail: str, key: str, value: float) -> bool:
        return re.search(rf"(?<![\w-]){re.escape(key)} {re.escape(f'{value:.3g}')}(?![\d.])", detail) is not None

    assert all(quotes(claims[0]["detail"], k, v[k]["between"]) for k in ("add", "sh2", "type4"))
    assert all(quotes(claims[1]["detail"], k, v[k]["body"]) for k in ("sh2", "add"))
    assert all(quotes(claims[2]["detail"], k, v[k]["wheel_hop"]) for k in hop)
    assert (f"SH-ADD {v['shadd']['body']:.3g} vs ADD {v['add']['body']:.3g}" in claims[3]["detail"]
            and f"SH-ADD {v['shadd']['between']:.3g} vs two-state sky-hook {v['sh2']['between']:.3g}"
            in claims[3]["detail"])
    text = (out / "compare.md").read_text()
    assert all(f"- **agrees**: {c['claim']}" in text for c in claims)
