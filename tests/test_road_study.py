"""``saq road-study`` / ``saq_sweep.analysis.road_study``: laws on ISO 8608 roads."""

from __future__ import annotations

import subprocess
import sys

import pytest

from saq_controller.laws import LawChoice
from saq_plant.model.params import preset
from saq_plant.model.road import DEFAULT_N_BAND, iso8608_profile, ride
from saq_sweep.analysis.compare import COMPARE_CASES
from saq_sweep.analysis.ride import passive_closed_form, ride_metrics
from saq_sweep.analysis.road_study import THESIS_CASES, rankings, road_study, road_study_markdown, sweep_road_rms

P = preset("chalasani")


def test_sweep_prediction_is_the_closed_form_for_the_linear_car():
    """Superposition of harmonic steady states over the road's band (white base velocity)
    is exact for passive: within 1e-4 of sqrt(integral Wk^2 |H|^2 G df) (observed 1.6e-5)."""
    law = LawChoice.of("passive").build(P)
    predicted = sweep_road_rms(P, law, "C", 20.0, DEFAULT_N_BAND)
    cf = passive_closed_form(P, law.c_Ns_m, iso8608_profile("C", 1000.0, 1), 20.0)
    assert predicted == pytest.approx(cf.rms_acc_wk_m_s2, rel=1e-4)


@pytest.mark.parametrize("name", ["type4", "add", "type1"])
def test_a_class_up_doubles_every_rms_exactly(name):
    """Positive homogeneity: class D is class C's profile times 2 (same seed), so every
    response, switching included, doubles."""
    law = LawChoice.of(name).build(P)
    c = ride_metrics(ride(P, law, iso8608_profile("C", 200.0, 5), 20.0), P)
    d = ride_metrics(ride(P, law, iso8608_profile("D", 200.0, 5), 20.0), P)
    for key in ("rms_acc_wk_m_s2", "rms_susp_m", "max_susp_m", "rms_tire_force_N"):
        assert getattr(d, key) == pytest.approx(2.0 * getattr(c, key), rel=1e-9), key


def test_road_study_table_and_rankings():
    # passive and type 4 have sweep predictions at 20 m/s; from rest (issue 14) type 1
    # has none: 3 of the 200 band frequencies do not settle within 400 periods
    thesis = [c for c in THESIS_CASES if c.key in ("passive", "type1", "type4")]
    cases = [c for c in COMPARE_CASES if c.key in ("passive", "add", "type4")]
    study = road_study(P, ["C"], [20.0], 10.0, 1, cases=cases, with_sweep=thesis)
    assert {r.case for r in study.runs} == {"passive", "add", "type4", "type1"}
    assert all(r.metrics is not None for r in study.runs)
    road, sweep = rankings(study, 20.0)
    assert set(road) == {"passive", "type4"} == set(sweep)  # ranked where a prediction exists
    text = road_study_markdown(study)
    assert "20 m/s" in text and ("the same" in text or "they differ" in text)


def test_saq_road_study_refuses_bad_input_in_one_line(tmp_path):
    for args, needle in ((["--classes", "C,Q"], "--classes"), (["--classes", "A,B"], "--classes"),
                         (["--speeds", "10,-2"], "--speeds")):
        out = tmp_path / "o"
        proc = subprocess.run([sys.executable, "-m", "saq_sweep.cli", "road-study", *args, "--out", str(out)],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and needle in proc.stderr, proc.stderr
        assert not out.exists()
