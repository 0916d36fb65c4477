"""``saq compare`` and ``saq_sweep.analysis.compare``: every law on one car, the band
table, the literature's claims (Savaresi et al. 2005; Savaresi & Spelta 2007; Valášek
et al. 1997)."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from saq_controller.laws import LAWS, LawChoice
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


def test_saq_compare_writes_its_files_and_refuses_bad_input(tmp_path):
    out = tmp_path / "cmp"
    proc = saq("compare", "--omega", "1:150:16", "--jobs", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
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
