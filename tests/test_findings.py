"""Thesis findings SAQ reproduces (or explains), from small sweeps (see saq_sweep.thesis.findings)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_sweep.thesis import findings as F
from saq_sweep.thesis.figures import Curve, HistoryKey, SweepKey, grid, params_for, probe_omegas

#: One xdist worker runs both findings files: they share the session fixture
#: ``finding_inputs``, the suite's slowest setup (``--dist loadgroup``, scripts/test.sh).
pytestmark = [pytest.mark.filterwarnings("ignore::RuntimeWarning"), pytest.mark.xdist_group("findings")]

@pytest.fixture
def run(finding_inputs):
    """``run(F.f_x)``: the finding computed from the session's inputs (conftest.py)."""
    return lambda fn: fn({n: finding_inputs[n] for n in fn.needs})


def test_lockup_types_1_and_3_at_low_frequency(run) -> None:
    f = run(F.f_lockup)
    assert f.numbers["t1 lock-up fraction @ω/ω1=0.5"] > 0
    assert f.numbers["t3 lock-up fraction @ω/ω1=0.5"] > 0
    assert f.numbers["t1 lock-up fraction @ω/ω1=5"] == 0  # "at higher frequencies ... does not lock-up"
    # No "sharp spike" at break-away: the Filippov lock-up ends where the holding force
    # (Eq. 2.16) meets the law's force, so x1'' is continuous there (observed ~1e-15).
    for law in ("t1", "t3"):
        assert f.numbers[f"{law} x1'' jump at break-away / max|x1''| @0.5"] < 1e-9
    assert f.verdict == "partly" and "no spike at break-away" in f.reason


def test_type1_condition_positive_most_of_period_at_high_frequency(run) -> None:
    f = run(F.f_type1_phi)
    assert f.verdict == "agrees"
    assert f.numbers["fraction of period with Φ>0 @ω/ω1=5"] > 0.8


def test_type3_switches_every_period_and_zero_acceleration_when_on(run) -> None:
    f = run(F.f_type3_phi)
    assert f.verdict == "agrees"


def test_type1_best_at_sprung_mass_frequency(run) -> None:
    assert run(F.f_type1_best_n1).verdict == "agrees"


def test_type1_and_type2star_better_than_passive_at_wn1_worse_at_wn2(finding_inputs) -> None:
    inp = {n: finding_inputs[n] for n in ("probe_p025", "probe_t1", "probe_t2s")}
    for k in ("probe_t1", "probe_t2s"):
        assert F.band_value(inp[k], "n1") < F.band_value(inp["probe_p025"], "n1")
        assert F.band_value(inp[k], "n2") > F.band_value(inp["probe_p025"], "n2")


def test_type3_best_between_natural_frequencies(run) -> None:
    assert run(F.f_type3_best_mid).verdict == "agrees"


def test_tire_deflection_types_1_and_3_inferior_low_and_at_wheel_hop(run) -> None:
    f = run(F.f_tire)
    for name in ("type 1", "type 3"):
        assert f.numbers[f"{name} / passive T_tire below ω_n1"] > 1.0
        assert f.numbers[f"{name} / passive T_tire at ω_n2"] > 1.0


def test_type2_slides_instead_of_diverging() -> None:
    """Explained disagreement: type 2 slides on x1' = 0 (its Filippov solution, reported
    with the sliding share), it never grows."""
    p = params_for("chalasani", 0.0)
    law = Curve("type2", (("zeta", 0.707),)).make(p)
    sw = SweepKey("chalasani", Curve("type2", (("zeta", 0.707),)), (2.0, 30.0, 100.0), 0.01).compute()
    assert sw.status[0] == "converged" and sw.results[0].sliding_fraction == 0.0
    assert any(r.converged and r.sliding_fraction > 0.0 for r in sw.results[1:])
    assert "diverged" not in sw.status
    assert law.factors == ("v1", "vr")


def test_type3_alpha_above_one_only_dissipates_and_stays_bounded() -> None:
    """Explained disagreement: no negative damping -- F_d·vr >= 0 and a bounded, converged response."""
    wn1, wn2 = params_for("chalasani", 0.0).natural_frequencies_rad_s()
    c = Curve("type3", (("alpha", 1.5),), opts=(("max_periods", 60),))
    w = math.sqrt(wn1 * wn2)
    long = F.LongRunKey("chalasani", c, w, 0.01, periods=40).compute()
    assert long["status"] == "ok"
    assert long["power_ratio"] >= -1e-6
    assert long["z_last_over_A"] < long["z_bound_over_A"]
    ss = HistoryKey("chalasani", c, w, 0.01).compute()
    assert ss.status == "converged"
    assert math.isfinite(ss.T_acc)
    pw = ss.history.fd_N * ss.history.vr_m_s
    assert pw.min() >= -1e-6 * np.abs(pw).max()


def test_type3_alpha_above_one_loses_its_stable_periodic_orbit_below_wn1() -> None:
    """Issue 14: at 6.3 rad/s (0.8 ω_n1) type 3 with α = 1.5 reaches no periodic orbit from
    rest or from 2 probe starts -- the orbit shooting finds there repels (|μ| > 1) -- and
    stays bounded; with α = 1 the same starts reach one stable orbit."""
    w = grid(F.T3_BAND)[7]
    assert 6.0 < w < 6.6
    a15 = SweepKey("chalasani", F.T3_15_BAND, (w,), 0.01).compute().results[0]
    a10 = SweepKey("chalasani", F.T3_1_BAND, (w,), 0.01).compute().results[0]
    assert a15.status == "not_converged" and a15.n_orbits == 0
    assert a15.unstable_floquet_radius > 1.05
    assert "unstable" in a15.reason
    assert a10.converged and a10.n_orbits == 1 and a10.floquet_radius < 1.0
    assert math.isnan(a10.unstable_floquet_radius)


def test_rig_highly_damped_single_peak_and_firm_worst() -> None:
    """§4.6: single peak between the natural frequencies; firm > normal > soft in acceleration."""
    rig = params_for("rig", 0.0)
    wn1, wn2 = rig.natural_frequencies_rad_s()
    om = tuple(np.geomspace(2.0, 62.8, 14))
    peaks = {}
    for mode in ("firm", "normal", "soft"):
        sw = SweepKey("rig", Curve("passive", damper=mode), om, 0.00635).compute()
        assert F.n_peaks(sw.T_acc) == 1
        wpk = sw.omega_rad_s[int(np.nanargmax(sw.T_acc))]
        assert wn1 < wpk < wn2
        peaks[mode] = float(np.nanmax(sw.T_acc))
    assert peaks["firm"] > peaks["normal"] > peaks["soft"]


def test_type4_rig_switches_four_times_per_period() -> None:
    """Explained partial agreement with §4.4: SAQ counts 4 sign changes of Φ per period, not 3."""
    c = Curve("type4", damper="firm/soft")
    ss = HistoryKey("rig", c, 2 * math.pi * 1.5, 0.00635).compute()
    assert ss.status == "converged"
    assert F.phi_sign_changes(ss.history.phi) == 4


def test_probe_grid_bands() -> None:
    om, sl = probe_omegas("chalasani")
    wn1, wn2 = params_for("chalasani", 0.0).natural_frequencies_rad_s()
    assert om[sl["n1"]][1] == pytest.approx(wn1)
    assert om[sl["n2"]][1] == pytest.approx(wn2)
    assert list(om) == sorted(om)


def test_compute_findings_marks_missing_inputs_pending() -> None:
    out = F.compute_findings({})
    assert out and all(f.verdict in ("pending", "n/a") for f in out)
    assert {f.verdict for f in out} <= set(F.VERDICTS)


def test_every_marked_finding_is_listed_once():
    """``FINDINGS`` is the one list the report evaluates: every function marked with the
    inputs it needs is in it, once."""
    import inspect

    from saq_sweep.thesis import findings as fmod

    marked = {n for n, fn in inspect.getmembers(fmod, inspect.isfunction) if hasattr(fn, "needs")}
    listed = [fn.__name__ for fn in fmod.FINDINGS]
    assert sorted(listed) == sorted(marked) and len(set(listed)) == len(listed)
