"""ISO 2631-1 ride metrics and ISO 8608 roads against independent references.

The references are the standards' own definitions (``../shared/standards/ride-standards-facts.md``
beside the repository), written out here with numpy only -- never SAQ's code:

* ISO 2631-1:1997 Annex A: Wk = Hh Hl Ht Hs (``wk_annex_a``), its polynomial form and
  the exact analogue response of that filter, from rest, to a sine switched on at t = 0
  (``wk_sine_from_rest``: steady state Im(Wk(jw) e^{jwt}) plus the residues at Wk's poles).
* ISO 2631-1 §6.1 (a_w, Eq. 1), §6.2.1 (crest factor), §6.3.1 (running r.m.s., MTVV,
  tau = 1 s, linear integration), §6.3.2 (VDV): closed forms on hand-made signals.
  ``ride.py`` does not expose its metrics on an already weighted signal, so
  ``test_metrics_on_known_signals`` replaces ``ride.wk_weight`` by the identity (the
  metric code is then the only thing under test); ``test_metrics_with_the_weighting_in_the_loop``
  keeps the weighting and accounts for it through ``wk_sine_from_rest``.
* ISO 8608: G_d(n0) per class, n0 = 0.1 cycles/m, w = 2, G(f) = G_d(f / V) / V.

Bars (test, quantity, observed, bar); "rel" = |ours / reference - 1|:

* table: | |Wk(f)| - table/1000 |, 11 frequencies, wk_response and this file's
  ``wk_annex_a`` alike: 4.73e-4 (1 Hz); 5e-4 (the table's rounding: half a unit of 1e-3)
* formula: complex rel wk_response vs wk_annex_a, 2001 points 0.01-1000 Hz: 1.3e-16;
  1e-14 -- the polynomial form vs the factors: 1.1e-15; 1e-14 (round-off of ~40 flops)
* steady sine: max |a_w - A|Wk| sin(wt + phi + arg Wk)| / (A|Wk|) on 15-35 s of 40 s,
  dt = 1 ms, 0.5-63 Hz: 2.35e-8; 2e-7.  The FFT weighting has no discretisation error in
  the steady state (it applies the analogue Wk, no bilinear warping); what is left is a
  precursor of the record's abrupt end (Wk is cut off at Nyquist, so the discrete
  response is slightly non-causal), ~dt^3-dt^4: halving dt divides it by 8.0-15.4; bar >= 4.
* from rest: max |a_w - analogue response from rest| / |Wk|, 20 s, dt = 1 ms, 1/4/16 Hz:
  7.15e-4 (16 Hz, in the first second: the sine's kink at t = 0 is not band-limited);
  5e-3.  It goes as dt^2: halving dt divides it by 3.98; bar >= 3.
* in the loop (the same runs), ride_metrics vs the ISO formulas on the analogue response:
  a_w 4.3e-7, VDV 3.8e-7; 3e-6 -- MTVV 4.1e-6; 3e-5 -- crest factor 1.0e-4; 1e-3 (the
  peak sits in the turn-on transient).  Unweighted RMS vs A / sqrt 2: 1.4e-15; 1e-14.
* long sine, 4 Hz, 60 s, in the loop, vs the stationary a_w = |Wk| A / sqrt 2 and
  VDV = |Wk| A (3T/8)^(1/4): rel 7.1e-4 and 5.0e-4 (the turn-on transient, ~1/T); 3e-3.
* known signals (weighting = identity): sine a_w, VDV, crest factor; rectangular and
  half-sine pulses: VDV, a_w, MTVV, crest factor, MTVV at tau = 0.5 and 0.2 s: rel
  <= 2.2e-16; 1e-14 (the sampled sums are exact for these signals: round-off of 1e4-term
  sums).  Sine MTVV at 1.25 Hz, A sqrt(1/2 + 1/(5 pi)): rel 1.16e-6 = the 1 ms Riemann
  sum of the window (sin(theta/2) for theta/2, theta = 2 w dt); 5e-6.
* ISO 8608 constants and psd_d at n0, 2 n0, 10 n0: rel 0; 1e-12.
* Welch, class C, 4 seeds x 4000 m, nperseg 16384 (K = 18 Hann segments of 409.6 m,
  50 % overlap).  For a Gaussian road the per-bin relative std of the estimate is
  sqrt((1 + 2 rho (K-1)/K) / K) = 0.270 (rho = 0.167: 50 %-overlapped Hann), 0.135 for
  the 4-seed mean; a band mean over M bins has that times sqrt(1.94 / M) (adjacent Hann
  bins correlate by 4/9, the next by 1/36).  Bar 4.5 sigma per band, 8 log bands over
  0.049-2.6 cycles/m (M = 13-418: 0.235 down to 0.041); observed |band mean - 1| <= 0.0078,
  at most 0.39 sigma.  The Gaussian sigma is an upper bound here: the generator's
  amplitudes are deterministic and its observed per-bin scatter is ~0.095 per seed, about
  3x below.  Fitted slope (-w): |b + 2| = 0.0016; 4.5 sigma = 0.031.  Above 1.3 n_max:
  PSD / G_d = 6e-15 (Hann leakage and round-off); 1e-12.
* G(f) = G_d(f / V) / V recovered from ``passive_acc_psd`` / |H_acc|^2 (H written here from
  the Laplace transform of Eqs. 2.7-2.8), V = 5/20/35 m/s: rel 5.7e-12 (at 0.055 Hz:
  x1'' = A[1] X cancels ~ (k1/m1) / w^2 in ride.py's state-space form); 5e-11.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

import saq_sweep.analysis.ride as ride_mod
from saq_controller.laws import LawChoice
from saq_plant.model.params import preset
from saq_plant.model.road import N0_CYCLES_M, ROAD_CLASSES, WAVINESS, RideHistory, iso8608_profile
from saq_sweep.analysis.ride import passive_acc_psd, ride_metrics, wk_response, wk_weight

P = preset("chalasani")

# ---- ISO 2631-1 Annex A, Wk (vertical, seated), from the standard ----
F1, F2, Q1 = 0.4, 100.0, 1.0 / math.sqrt(2.0)
F3 = F4 = 12.5
Q4 = 0.63
F5, Q5, F6, Q6 = 2.37, 0.91, 3.35, 0.91
W1, W2, W3, W4, W5, W6 = (2.0 * math.pi * f for f in (F1, F2, F3, F4, F5, F6))
#: |Wk| x 1000 at the standard's frequencies (from the Annex A formulas, 3 digits).
WK_TABLE = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 16.0: 769,
            31.5: 405, 63.0: 186}


def wk_annex_a(f_hz):
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    hh = s**2 / (s**2 + W1 * s / Q1 + W1**2)
    hl = W2**2 / (s**2 + W2 * s / Q1 + W2**2)
    ht = (1 + s / W3) / (1 + s / (Q4 * W4) + s**2 / W4**2)
    hs = (1 + s / (Q5 * W5) + s**2 / W5**2) / (1 + s / (Q6 * W6) + s**2 / W6**2) * (W5 / W6) ** 2
    return hh * hl * ht * hs


#: Wk = NUM(s) / DEN(s), highest power first (degree 5 over 8: strictly proper).
NUM = np.polymul(np.polymul([1.0, 0.0, 0.0], [W2**2]), np.polymul([1 / W3, 1.0], [1 / W5**2, 1 / (Q5 * W5), 1.0])) \
    * (W5 / W6) ** 2
DEN = np.polymul(np.polymul([1.0, W1 / Q1, W1**2], [1.0, W2 / Q1, W2**2]),
                 np.polymul([1 / W4**2, 1 / (Q4 * W4), 1.0], [1 / W6**2, 1 / (Q6 * W6), 1.0]))


def wk_sine_from_rest(f_hz: float, t: np.ndarray) -> np.ndarray:
    """The analogue Wk filter's output, from rest, for the input sin(2 pi f t), t >= 0:
    L^-1[Wk(s) w / (s^2 + w^2)] = Im(Wk(jw) e^{jwt}) + sum_p Res_p e^{pt} over Wk's poles p,
    Res_p = NUM(p) / DEN'(p) * w / (p^2 + w^2) (the 8 poles are simple)."""
    w = 2 * math.pi * f_hz
    poles = np.roots(DEN)
    res = np.polyval(NUM, poles) / np.polyval(np.polyder(DEN), poles) * w / (poles**2 + w**2)
    steady = np.imag(np.polyval(NUM, 1j * w) / np.polyval(DEN, 1j * w) * np.exp(1j * w * t))
    return steady + np.real(np.exp(np.outer(t, poles)) @ res)


def history(acc: np.ndarray, dt: float) -> RideHistory:
    """A ride whose only non-zero channel is x1'' (the comfort metrics read only t and x1'')."""
    z = np.zeros(len(acc))
    return RideHistory(20.0, dt * np.arange(len(acc)), z, z, z, z, z, np.asarray(acc, dtype=float), z, 0)


def iso_metrics(aw: np.ndarray, dt: float, tau_s: float = 1.0) -> dict[str, float]:
    """ISO 2631-1 Eqs.: a_w (§6.1), VDV (§6.3.2), MTVV (§6.3.1), crest factor (§6.2.1)."""
    rms = math.sqrt(float(np.mean(aw**2)))
    win = int(round(tau_s / dt))
    running = np.sqrt(np.convolve(aw**2, np.ones(win), "valid") / win)
    return {"rms_acc_wk_m_s2": rms, "vdv_m_s1_75": float(np.sum(aw**4) * dt) ** 0.25,
            "mtvv_m_s2": float(running.max()), "crest_factor": float(np.max(np.abs(aw))) / rms}


def rel(a: float, b: float) -> float:
    return abs(a / b - 1.0)


# ---------------------------------------------------------------- ISO 2631-1 Annex A
def test_wk_magnitude_matches_the_annex_a_table():
    """ISO 2631-1 Annex A: |Wk| at 0.5-63 Hz, table rounded to 3 digits: bar half a unit."""
    for f, milli in WK_TABLE.items():
        assert abs(abs(complex(wk_response(f))) - milli / 1000) <= 5e-4, f
        assert abs(abs(complex(wk_annex_a(f))) - milli / 1000) <= 5e-4, f  # this file's transcription


def test_wk_response_is_the_annex_a_formula():
    """ISO 2631-1 Annex A, Hh Hl Ht Hs: complex values (magnitude and phase) 0.01-1000 Hz."""
    f = np.geomspace(0.01, 1000.0, 2001)
    ref = wk_annex_a(f)
    assert np.max(np.abs(wk_response(f) / ref - 1)) <= 1e-14
    s = 2j * np.pi * f
    assert np.max(np.abs(np.polyval(NUM, s) / np.polyval(DEN, s) / ref - 1)) <= 1e-14  # the form used below


# ---------------------------------------------------------------- the time-domain weighting
@pytest.mark.parametrize("f_hz", [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 63.0])
def test_wk_weight_steady_sine_is_wk_of_f(f_hz):
    """ISO 2631-1 §6.4 / Annex A: a long sine comes out as A|Wk(f)| sin(wt + phi + arg Wk(f))
    (sample by sample on 15-35 s of 40 s: the 0.4 Hz high-pass has settled to < 1e-10)."""
    amp, phase = 2.0, 0.3
    ref = wk_annex_a(f_hz)
    errors = []
    for dt in (1e-3, 5e-4):
        t = dt * np.arange(int(round(40.0 / dt)))
        aw = wk_weight(amp * np.sin(2 * np.pi * f_hz * t + phase), dt)
        steady = amp * abs(ref) * np.sin(2 * np.pi * f_hz * t + phase + np.angle(ref))
        inner = slice(int(round(15.0 / dt)), int(round(35.0 / dt)))
        errors.append(np.max(np.abs(aw - steady)[inner]) / (amp * abs(ref)))
    assert errors[0] <= 2e-7, errors
    assert errors[0] >= 4 * errors[1], errors  # a discretisation effect: it shrinks with dt


@pytest.mark.parametrize("f_hz", [1.0, 4.0, 16.0])
def test_metrics_with_the_weighting_in_the_loop(f_hz):
    """ISO 2631-1 §6.1-6.3 through ``ride_metrics`` with Wk in the loop.  A sine from rest
    is weighted as the analogue filter from rest (turn-on transient included: it raises
    the crest factor above sqrt 2 and MTVV above the steady a_w), and the metrics equal
    the ISO formulas on that analogue response."""
    amp, T = 1.5, 20.0
    errors = []
    for dt in (1e-3, 5e-4):
        t = dt * np.arange(int(round(T / dt)))
        acc = amp * np.sin(2 * np.pi * f_hz * t)
        ref = amp * wk_sine_from_rest(f_hz, t)
        errors.append(np.max(np.abs(wk_weight(acc, dt) - ref)) / (amp * abs(wk_annex_a(f_hz))))
        if dt == 1e-3:
            m = ride_metrics(history(acc, dt), P)
            expected = iso_metrics(ref, dt)
            assert rel(m.rms_acc_m_s2, amp / math.sqrt(2)) <= 1e-14  # unweighted, integer periods
            assert rel(m.rms_acc_wk_m_s2, expected["rms_acc_wk_m_s2"]) <= 3e-6
            assert rel(m.vdv_m_s1_75, expected["vdv_m_s1_75"]) <= 3e-6
            assert rel(m.mtvv_m_s2, expected["mtvv_m_s2"]) <= 3e-5
            assert rel(m.crest_factor, expected["crest_factor"]) <= 1e-3
    assert errors[0] <= 5e-3, errors
    assert errors[0] >= 3 * errors[1], errors  # ~dt^2: the kink at t = 0 is not band-limited


def test_long_weighted_sine_approaches_the_stationary_answers():
    """ISO 2631-1 §6.1, §6.3.2: over an integer number of periods a_w = |Wk| A / sqrt 2 and
    VDV^4 = |Wk|^4 A^4 T <sin^4> = 3/8 T |Wk|^4 A^4; the turn-on transient adds ~1/T."""
    f, amp, T, dt = 4.0, 1.5, 60.0, 1e-3
    t = dt * np.arange(int(round(T / dt)))
    m = ride_metrics(history(amp * np.sin(2 * np.pi * f * t), dt), P)
    wk = abs(complex(wk_annex_a(f)))
    assert rel(m.rms_acc_wk_m_s2, wk * amp / math.sqrt(2)) <= 3e-3
    assert rel(m.vdv_m_s1_75, wk * amp * (3 * T / 8) ** 0.25) <= 3e-3


# ---------------------------------------------------------------- the metrics alone
def test_metrics_on_known_signals(monkeypatch):
    """ISO 2631-1 §6.1 (a_w), §6.2.1 (crest factor), §6.3.1 (MTVV, tau = 1 s), §6.3.2 (VDV)
    on signals with closed-form answers; the weighting replaced by the identity."""
    monkeypatch.setattr(ride_mod, "wk_weight", lambda a, dt: np.asarray(a, dtype=float))
    dt = 1e-3
    # sine, 1.25 Hz, 20 periods: RMS A/sqrt2, VDV A (3T/8)^(1/4), crest sqrt 2 (a sample on
    # the peak); the 1 s running mean of sin^2 peaks at 1/2 + |sin(2 pi f tau)| / (4 pi f tau)
    amp, f, T = 1.5, 1.25, 16.0
    t = dt * np.arange(int(round(T / dt)))
    m = ride_metrics(history(amp * np.sin(2 * np.pi * f * t), dt), P)
    assert rel(m.rms_acc_wk_m_s2, amp / math.sqrt(2)) <= 1e-14
    assert rel(m.vdv_m_s1_75, amp * (3 * T / 8) ** 0.25) <= 1e-14
    assert rel(m.crest_factor, math.sqrt(2)) <= 1e-14
    assert rel(m.mtvv_m_s2, amp * math.sqrt(0.5 + 1 / (5 * math.pi))) <= 5e-6
    # single shocks in 10 s of quiet: rectangular (h, d) and a half-sine dip (-h, d)
    T, h = 10.0, 3.0
    n = int(round(T / dt))
    for d, shape, vdv4, ms_in_pulse in ((0.3, "rect", h**4 * 0.3, h**2 * 0.3),
                                        (0.4, "half-sine", 3 / 8 * h**4 * 0.4, h**2 * 0.4 / 2)):
        acc = np.zeros(n)
        k = int(round(d / dt))
        i0 = int(round(2.0 / dt))
        acc[i0:i0 + k] = h if shape == "rect" else -h * np.sin(np.pi * np.arange(k) / k)
        m = ride_metrics(history(acc, dt), P)
        rms = math.sqrt(ms_in_pulse / T)
        assert rel(m.vdv_m_s1_75, vdv4**0.25) <= 1e-14, shape
        assert rel(m.rms_acc_wk_m_s2, rms) <= 1e-14, shape
        assert rel(m.rms_acc_m_s2, rms) <= 1e-14, shape  # unweighted: the same signal here
        assert rel(m.mtvv_m_s2, math.sqrt(ms_in_pulse / 1.0)) <= 1e-14, shape  # the 1 s window holds it
        assert rel(m.crest_factor, h / rms) <= 1e-14, shape
        if shape == "rect":
            m2 = ride_metrics(history(acc, dt), P, mtvv_window_s=0.5)
            assert rel(m2.mtvv_m_s2, h * math.sqrt(d / 0.5)) <= 1e-14
            m3 = ride_metrics(history(acc, dt), P, mtvv_window_s=0.2)  # window inside the pulse
            assert rel(m3.mtvv_m_s2, h) <= 1e-14


# ---------------------------------------------------------------- ISO 8608
def test_iso8608_class_constants():
    """ISO 8608 road classes: geometric-mean G_d(n0) (1e-6 m^3), n0 = 0.1 cycles/m, w = 2."""
    table = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536, "H": 262144}
    assert set(ROAD_CLASSES) == set(table)
    for c, micro in table.items():
        assert ROAD_CLASSES[c] == pytest.approx(micro * 1e-6, rel=1e-12), c
        prof = iso8608_profile(c, 50.0, 0)
        g = prof.psd_d(np.array([0.1, 0.2, 1.0]))  # at n0, and w = 2 at 2 n0 and 10 n0
        np.testing.assert_allclose(g, micro * 1e-6 * np.array([1.0, 0.25, 0.01]), rtol=1e-12)
    assert N0_CYCLES_M == 0.1 and WAVINESS == 2.0


def test_iso8608_class_c_profile_welch_psd():
    """ISO 8608: a generated class-C profile's displacement PSD is 256e-6 (n / 0.1)^-2 m^3
    inside its band (Welch, 4 seeds, 8 log bands at 4.5 sigma; fitted slope -w = -2)."""
    length, nper, seeds = 4000.0, 16384, (0, 1, 2, 3)
    est = []
    for seed in seeds:
        prof = iso8608_profile("C", length, seed)
        n, g = welch(prof.z_m[:-1], fs=1.0 / prof.dx_m, nperseg=nper)
        est.append(g)
    k_seg = (len(prof.z_m) - 1 - nper) // (nper // 2) + 1
    assert k_seg == 18
    sigma_bin = math.sqrt((1 + 2 * 0.167 * (k_seg - 1) / k_seg) / k_seg / len(seeds))
    lo, hi = prof.n_band_cycles_m
    inside = (n >= max(20 / (nper * prof.dx_m), 3 * lo)) & (n <= 0.92 * hi)  # >= 20 bins, off the edges
    ratio = np.mean(est, axis=0)[inside] / (256e-6 * (n[inside] / 0.1) ** -2.0)
    edges = np.geomspace(n[inside][0], n[inside][-1] * 1.0001, 9)
    for a, b in zip(edges[:-1], edges[1:]):
        band = (n[inside] >= a) & (n[inside] < b)
        m = int(band.sum())
        sigma = sigma_bin * math.sqrt(1.94 / m)
        assert abs(ratio[band].mean() - 1) <= 4.5 * sigma, (a, b, ratio[band].mean(), sigma)
    x = np.log(n[inside] / 0.1)
    slope = np.polyfit(x, np.log(ratio) - 2 * x, 1)[0]
    sigma_slope = sigma_bin * math.sqrt(1.94 / np.sum((x - x.mean()) ** 2))
    assert abs(slope + 2.0) <= 4.5 * sigma_slope, (slope, sigma_slope)
    above = n > 1.3 * hi  # outside the band: nothing generated (leakage only)
    assert np.max(np.mean(est, axis=0)[above] / (256e-6 * (n[above] / 0.1) ** -2.0)) < 1e-12


def test_temporal_psd_is_the_displacement_psd_over_speed():
    """ISO 8608: at speed V, f = n V and G(f) = G_d(n) / V, as ``passive_acc_psd`` uses it
    (its x1'' PSD over |H_acc|^2 from the Laplace transform of Eqs. 2.7-2.8, written here)."""
    c = LawChoice.of("passive").build(P).c_Ns_m
    m1, m2, k1, k2 = P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m
    prof = iso8608_profile("C", 100.0, 0)
    for v in (5.0, 20.0, 35.0):
        f, psd = passive_acc_psd(P, c, prof, v)
        s = 2j * np.pi * f
        x1_x3 = k2 * (c * s + k1) / ((m1 * s**2 + c * s + k1) * (m2 * s**2 + c * s + k1 + k2) - (c * s + k1) ** 2)
        g = psd / np.abs(s**2 * x1_x3) ** 2
        np.testing.assert_allclose(g, 256e-6 * (f / v / 0.1) ** -2.0 / v, rtol=5e-11)
        assert f[0] == pytest.approx(0.011 * v) and f[-1] == pytest.approx(2.83 * v)
