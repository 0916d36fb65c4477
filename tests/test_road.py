"""Roads (``saq_plant.model.road``) and ride metrics (``saq_sweep.analysis.ride``):
ISO 8608 profiles, ISO 2631-1 Wk, the exact ride, ``saq road``."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from saq_controller.laws import LawChoice
from saq_plant.model.params import preset
from saq_plant.model.road import (ROAD_CLASSES, RoadError, RoadSpec, event_profile, iso8608_profile, parse_road,
                                  ride)
from saq_sweep.analysis.ride import METRICS_HEADER, passive_closed_form, ride_metrics, wk_response

from road_reference import ride_reference

P = preset("chalasani")


def saq(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_wk_magnitude_matches_the_standards_table():
    """ISO 2631-1 Annex A: |Wk| x 1000 at the tabulated frequencies (rounded)."""
    table = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 16.0: 769,
             31.5: 405, 63.0: 186}
    for f, expected in table.items():
        assert abs(1000.0 * abs(complex(wk_response(f))) - expected) <= 0.5, f


def test_iso8608_classes_and_profile_statistics():
    """G_d(n0): A = 16e-6 m^3, x4 per class.  The random-phase profile's mean square over
    its length is sum G_d(n_k) dn for every seed, and its periodogram is G_d at each
    harmonic (the amplitudes are deterministic)."""
    assert ROAD_CLASSES["A"] == pytest.approx(16e-6) and ROAD_CLASSES["C"] == pytest.approx(256e-6)
    assert all(ROAD_CLASSES[b] == pytest.approx(4 * ROAD_CLASSES[a]) for a, b in zip("ABCDEFG", "BCDEFGH"))
    length = 400.0
    expected = None
    for seed in (0, 1, 2):
        prof = iso8608_profile("C", length, seed)
        n_k = np.arange(math.ceil(0.011 * length), math.floor(2.83 * length) + 1) / length
        ms_theory = float(np.sum(prof.psd_d(n_k)) / length)
        z = prof.z_m[:-1]  # one period of the harmonics
        assert np.mean(z**2) == pytest.approx(ms_theory, rel=1e-9)
        spec = np.fft.rfft(z) / len(z)
        one_sided = 2.0 * np.abs(spec[np.rint(n_k * length).astype(int)]) ** 2 * length  # m^3
        np.testing.assert_allclose(one_sided, prof.psd_d(n_k), rtol=1e-6)
        expected = ms_theory if expected is None else expected
        assert ms_theory == expected  # seed-independent


def test_same_seed_same_profile_and_metrics_other_seeds_as_the_generator_says():
    """Same seed: identical bytes.  Other seeds: the passive (linear) RMS values agree
    within 1 % (deterministic amplitudes: only the start from rest differs), while the
    peak suspension travel, a maximum, scatters by more."""
    law = LawChoice.of("passive").build(P)
    a = iso8608_profile("C", 500.0, 7)
    b = iso8608_profile("C", 500.0, 7)
    assert a.z_m.tobytes() == b.z_m.tobytes()
    ma = ride_metrics(ride(P, law, a, 20.0), P)
    assert ma == ride_metrics(ride(P, law, b, 20.0), P)
    rms, peaks = [], []
    for seed in range(6):
        m = ride_metrics(ride(P, law, iso8608_profile("C", 500.0, seed), 20.0), P)
        rms.append(m.rms_acc_m_s2)
        peaks.append(m.max_susp_m)
    rms_spread = (max(rms) - min(rms)) / np.mean(rms)
    peak_spread = (max(peaks) - min(peaks)) / np.mean(peaks)
    assert rms_spread < 0.01, rms
    assert peak_spread > 3 * rms_spread, (rms, peaks)


def test_passive_matches_the_closed_form_on_a_class_c_road():
    """2 km at 20 m/s: RMS x1'', Wk-weighted RMS, RMS suspension and tire deflection
    within 0.2 % of sqrt(integral |H|^2 G df) (issue bar 2 %; observed <= 4.3e-4)."""
    law = LawChoice.of("passive").build(P)
    prof = iso8608_profile("C", 2000.0, 1)
    m = ride_metrics(ride(P, law, prof, 20.0), P)
    cf = passive_closed_form(P, law.c_Ns_m, prof, 20.0)
    assert m.rms_acc_m_s2 == pytest.approx(cf.rms_acc_m_s2, rel=2e-3)
    assert m.rms_acc_wk_m_s2 == pytest.approx(cf.rms_acc_wk_m_s2, rel=2e-3)
    assert m.rms_susp_m == pytest.approx(cf.rms_susp_m, rel=2e-3)
    assert m.rms_tire_force_N / P.k2_N_m == pytest.approx(cf.rms_tire_m, rel=2e-3)


@pytest.mark.parametrize("law_name", ["passive", "type4"])
def test_ride_is_exact_against_an_independent_integration(law_name):
    """A half-sine bump (5 cm, 1 m) at 10 m/s: every sample of the ride within 1e-7 of the
    peak values of solve_ivp (rtol 1e-10) on the linearly interpolated profile."""
    law = LawChoice.of(law_name).build(P)
    prof = event_profile(RoadSpec("bump", height_m=0.05, length_m=1.0), 20.0)
    h = ride(P, law, prof, 10.0)
    kw = {"c": law.c_Ns_m} if law_name == "passive" else {"c_on": law.c_on_Ns_m, "c_off": law.c_off_Ns_m}
    ref, acc = ride_reference(P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m, h.t_s, prof.z_m, **kw)
    assert len(ref) == len(h.t_s)
    for ours, theirs in ((h.x1_m, ref[:, 0]), (h.x2_m, ref[:, 2]), (h.x1dot_m_s, ref[:, 1])):
        assert np.max(np.abs(ours - theirs)) <= 1e-7 * np.max(np.abs(theirs))
    assert np.max(np.abs(h.x1ddot_m_s2 - acc)) <= 1e-6 * np.max(np.abs(acc))
    if law_name == "type4":
        assert h.n_events > 4  # it switched


@pytest.mark.parametrize("name", ["type1", "type4", "add", "clipped-lqr", "groundhook"])
def test_semi_active_laws_only_dissipate_on_a_road(name):
    law = LawChoice.of(name).build(P)
    h = ride(P, law, iso8608_profile("D", 200.0, 3), 25.0)
    power = h.fd_N * h.vr_m_s
    assert np.min(power) >= -1e-9 * np.max(np.abs(h.fd_N)) * np.max(np.abs(h.vr_m_s))


def test_road_parsing_names_the_problem():
    assert parse_road("iso8608:c") == RoadSpec("iso8608", road_class="C")
    assert parse_road("bump:0.05:1").length_m == 1.0
    for bad, needle in (("iso8608:Z", "class A-H"), ("bump:0.05", "bump:H_M:L_M"), ("bump:-1:2", "> 0"),
                        ("wave:1", "unknown road"), ("step:0", "non-zero")):
        with pytest.raises(RoadError, match=needle):
            parse_road(bad)
    with pytest.raises(RoadError, match="longer than the road"):
        event_profile(RoadSpec("bump", height_m=0.05, length_m=50.0), 20.0)


def test_saq_road_writes_metrics_history_plots_and_run_yaml(tmp_path):
    out = tmp_path / "r"
    proc = saq("road", "--law", "passive", "--road", "iso8608:B", "--speed", "15", "--duration", "8", "--seed", "4",
               "--also", "type4,add", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = (out / "metrics.csv").read_text().splitlines()
    assert lines[0] == METRICS_HEADER and len(lines) == 4
    assert [ln.split(",")[0] for ln in lines[1:]] == ["passive", "type4", "add"]
    assert all(ln.endswith(",ok") for ln in lines[1:])
    record = yaml.safe_load((out / "run.yaml").read_text())
    assert record["road"]["n_min"] == 0.011 and record["road"]["n_max"] == 2.83 and record["road"]["seed"] == 4
    assert record["road"]["length_m"] == pytest.approx(120.0)
    hist = np.loadtxt(out / "time_history.csv", delimiter=",", skiprows=1)
    assert hist.shape[1] == 11 and hist[-1, 0] == pytest.approx(8.0)
    for png in ("time_history.png", "psd_acc.png", "metrics.png"):
        assert (out / png).stat().st_size > 10_000


@pytest.mark.parametrize("args, needle", [
    (["--road", "iso8608:Q", "--speed", "20", "--length", "100"], "--road"),
    (["--road", "iso8608:C", "--speed", "-5", "--length", "100"], "--speed"),
    (["--road", "iso8608:C", "--speed", "20", "--length", "0"], "--length"),
    (["--road", "bump:0.05:80", "--speed", "20", "--length", "50"], "longer than the road"),
    (["--road", "iso8608:C", "--speed", "20", "--length", "100", "--also", "nolaw"], "--also"),
])
def test_saq_road_bad_input_is_one_line(tmp_path, args, needle):
    out = tmp_path / "bad"
    proc = saq("road", "--law", "passive", *args, "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr, proc.stderr
    assert not out.exists()


def test_swings_through_zero_flags_an_interior_dip_only():
    from saq_plant.model.engine import swings_through_zero

    # g(s) = (s - 0.5)^2 - 0.01 on [0, 1]: positive at both ends, negative inside
    g = np.array([[0.24], [0.24]])
    dg = np.array([[-1.0], [1.0]])
    assert swings_through_zero(g, dg)[0]
    # (s - 0.5)^2 + 0.2: an interior minimum that stays well clear of zero
    assert not swings_through_zero(np.array([[0.45], [0.45]]), np.array([[-1.0], [1.0]]))[0]
    # monotone
    assert not swings_through_zero(np.array([[0.3], [0.1]]), np.array([[-0.2], [-0.2]]))[0]


def test_ride_catches_a_swing_of_vr_through_zero_inside_one_sample():
    """Type 4 on class C at 20 m/s: at t = 25.576 s the relative velocity dips below zero
    for 0.8 of a 1.25 ms sample interval and comes back (two switchings inside one
    sample, both ends on the same side).  The step the ride takes there equals a
    brute-force RK4 (20 000 sub-steps) of the literal rule within 1e-9 of the state."""
    from saq_plant.model.road import RoadProfile

    law = LawChoice.of("type4").build(P)
    full = iso8608_profile("C", 2000.0, 1)  # the benchmark's road (its harmonics depend on the length)
    dt = full.dx_m / 20.0
    k = int(round(25.57625 / dt))
    prof = RoadProfile(full.spec, full.dx_m, full.z_m[:k + 2].copy(), full.seed, full.n_band_cycles_m)
    h = ride(P, law, prof, 20.0)
    vr = h.x1dot_m_s - h.x2dot_m_s
    assert vr[k] > 0 and vr[k + 1] > 0 and abs(vr[k]) < 1e-4  # a grazing interval
    m1, m2, k1, k2 = P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m
    z0, z1 = prof.z_m[k], prof.z_m[k + 1]

    def f(t: float, y: np.ndarray) -> np.ndarray:
        x1, v1, x2, v2 = y
        c = law.c_on_Ns_m if -(x1 - x2) * (v1 - v2) > 0 else law.c_off_Ns_m
        force = c * (v1 - v2)
        x3 = z0 + (z1 - z0) * t / dt
        return np.array([v1, (-k1 * (x1 - x2) - force) / m1, v2, (k1 * (x1 - x2) - k2 * (x2 - x3) + force) / m2])

    y = np.array([h.x1_m[k], h.x1dot_m_s[k], h.x2_m[k], h.x2dot_m_s[k]])
    n, t = 20000, 0.0
    hh = dt / n
    for _ in range(n):
        a = f(t, y)
        b = f(t + hh / 2, y + hh / 2 * a)
        c = f(t + hh / 2, y + hh / 2 * b)
        d = f(t + hh, y + hh * c)
        y = y + hh / 6 * (a + 2 * b + 2 * c + d)
        t += hh
    ours = np.array([h.x1_m[k + 1], h.x1dot_m_s[k + 1], h.x2_m[k + 1], h.x2dot_m_s[k + 1]])
    scale = np.array([1e-2, 1.0, 1e-2, 1.0])
    assert np.max(np.abs(ours - y) / scale) < 1e-9, (ours - y)
