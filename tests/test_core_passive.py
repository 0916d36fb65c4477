"""Acceptance tests of the core engine on PASSIVE suspensions (thesis Chapter 3, §3.3).

A linear passive quarter car (Fig. 3.1, Eqs. 2.7-2.8 with F_d = c (x1' - x2')) has a
closed-form frequency response, so the event-accurate engine + steady-state solver
must reproduce it to round-off.  The reference is computed here INDEPENDENTLY of the
engine: a complex 2x2 receptance solve

    [K + i w C - w^2 M] X = [0, K2]^T X3,   X3 = 1,

with M = diag(m1, m2), C = c [[1, -1], [-1, 1]], K = [[K1, -K1], [-K1, K1 + K2]], and
the transmissibilities of §3.2 / Fig. 3.2 (ratios to the input velocity A w):

    T_acc = w^2 |X1| / w,   T_susp = |X1 - X2| / w,   T_tire = |X2 - 1| / w.

Errors are tolerance-scaled (scipy style): ``|a - b| <= rtol * |b|``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import make_law
from saq_plant.model.dampers import NISSAN_300ZX, damper_model
from saq_plant.model.engine import QuarterCarSystem
from saq_plant.model.params import PRESETS, preset
from saq_plant.model.steady import steady_state

P = preset("chalasani")
OMEGAS = np.geomspace(0.5, 300.0, 25)


def closed_form_T(p, c_Ns_m: float, omega: float) -> tuple[float, float, float]:
    """(T_acc, T_susp, T_tire) of the linear passive quarter car, unit base amplitude."""
    m1, m2, k1, k2 = p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m
    M = np.diag([m1, m2]).astype(complex)
    C = c_Ns_m * np.array([[1.0, -1.0], [-1.0, 1.0]], dtype=complex)
    K = np.array([[k1, -k1], [-k1, k1 + k2]], dtype=complex)
    X = np.linalg.solve(K + 1j * omega * C - omega**2 * M, np.array([0.0, k2], dtype=complex))
    return (
        omega**2 * abs(X[0]) / omega,
        abs(X[0] - X[1]) / omega,
        abs(X[1] - 1.0) / omega,
    )


def _passive(zeta: float):
    return make_law("passive", {"zeta": zeta}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)


@pytest.mark.parametrize("zeta", [0.05, 0.25, 1.0])
def test_passive_matches_closed_form_frequency_response(zeta):
    """Fig. 3.2a-c (low / medium / high damping): SAQ == receptance solve within 5e-11
    rel, i.e. to round-off (observed worst 1.7e-12, 1.1e-12, 6.9e-12 for the three zeta).

    25 log-spaced frequencies 0.5-300 rad/s on the Table 3.1 (chalasani) preset; the
    amplitude is 10 mm (the answer must not depend on it for a linear system).
    """
    law = _passive(zeta)
    c = 2.0 * zeta * P.omega1_rad_s * P.m1_kg
    assert law.c_Ns_m == pytest.approx(c, rel=1e-15)
    worst = 0.0
    for w in OMEGAS:
        r = steady_state(P, law, float(w), 0.01)
        assert r.status == "converged", (zeta, w, r.status, r.reason)
        ref = closed_form_T(P, c, float(w))
        got = (r.T_acc, r.T_susp, r.T_tire)
        for name, g, e in zip(("T_acc", "T_susp", "T_tire"), got, ref):
            err = abs(g - e) / abs(e)
            worst = max(worst, err)
            assert err <= 5e-11, f"zeta={zeta} w={w:.4g} {name}: SAQ {g!r} vs closed form {e!r} (rel {err:.2e})"
    print(f"\npassive zeta={zeta}: worst relative error vs closed form {worst:.2e}")


def test_closed_form_reference_sanity():
    """The independent reference itself: as w -> 0 the body follows the road (|X1| -> 1,
    so T_acc = w |X1| -> w), the deflections vanish relative to the input, and the
    undamped response blows up at the coupled natural frequencies."""
    w = 1e-3
    t_acc, t_susp, t_tire = closed_form_T(P, P.c_from_zeta(0.25), w)
    assert t_acc / w == pytest.approx(1.0, rel=1e-5)
    assert t_susp * w < 1e-5 and t_tire * w < 1e-5
    w_lo, w_hi = P.natural_frequencies_rad_s()
    for w in (w_lo, w_hi):
        assert closed_form_T(P, 0.0, w * (1 + 1e-9))[0] > 1e6


# ------------------------------------------------------------------ bilinear damper


@pytest.mark.parametrize("setting", ["firm", "normal", "soft"])
def test_bilinear_passive_dissipates_and_is_grid_independent(setting):
    """Table A.4 bilinear passive damper (Nissan 300ZX): the engine is piecewise EXACT.

    Between break velocities the system is linear, and break crossings are located as
    events, so halving the grid step changes T by < 1e-13 (relative; observed <= 1.2e-14,
    round-off).  The damper power
    F_d (x1' - x2') is >= 0 at every history sample (a passive damper only dissipates),
    and the 50 mm amplitude drives |vr| past both break velocities (both slopes used).
    """
    law = make_law("passive", dampers={"damper": damper_model(setting)},
                   omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    d = NISSAN_300ZX[setting]
    A = 0.05
    crossed_both = False
    for w in (3.0, P.omega1_rad_s, 30.0, 100.0):
        n0 = QuarterCarSystem(P, law, w, A).n_steps
        a = steady_state(P, law, w, A, history=True)
        b = steady_state(P, law, w, A, steps_per_period=2 * n0)
        assert a.status == b.status == "converged", (setting, w, a.status, b.status)
        assert QuarterCarSystem(P, law, w, A, steps_per_period=2 * n0).n_steps == 2 * n0
        for name in ("T_acc", "T_susp", "T_tire"):
            ta, tb = getattr(a, name), getattr(b, name)
            assert abs(ta - tb) <= 1e-13 * abs(tb), f"{setting} w={w:.4g} {name}: {ta!r} (n={n0}) vs {tb!r} (n={2 * n0})"
        h = a.history
        power = h.fd_N * h.vr_m_s
        scale = float(np.max(np.abs(h.fd_N)) * np.max(np.abs(h.vr_m_s)))
        assert power.min() >= -1e-9 * scale, (setting, w, power.min(), scale)
        # Force law reproduced at the samples: F_d == F(vr) of Table A.4.
        expected = np.array([d.force(v) for v in h.vr_m_s])
        assert np.max(np.abs(h.fd_N - expected)) <= 1e-9 * max(1.0, float(np.max(np.abs(expected))))
        # Energy dissipated over the period is strictly positive.
        assert np.trapezoid(power, h.t_s) > 0.0
        if h.vr_m_s.max() > d.ext_vb and h.vr_m_s.min() < -d.comp_vb:
            crossed_both = True
    assert crossed_both, "no case exercised both break velocities; the test lost its point"


# ------------------------------------------------------------------ presets


def test_preset_chalasani_matches_table_3_1():
    """Table 3.1 (after Chalasani [6,7]): 240 kg, 36 kg, 16 000 N/m, 160 000 N/m.

    Derived: w1 = sqrt(K1/m1) = 8.165 rad/s, w2 = sqrt(K2/m2) = 66.67 rad/s; coupled
    undamped natural frequencies 7.780 and 69.96 rad/s (det(K - w^2 M) = 0).
    """
    p = PRESETS["chalasani"]
    assert (p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m) == (240.0, 36.0, 16000.0, 160000.0)
    assert p.omega1_rad_s == pytest.approx(math.sqrt(16000 / 240), rel=1e-15)
    assert p.omega1_rad_s == pytest.approx(8.16497, abs=5e-5)
    assert p.omega2_rad_s == pytest.approx(66.6667, abs=5e-5)
    lo, hi = p.natural_frequencies_rad_s()
    # Independent eigen-solve of M^-1 K.
    M = np.diag([p.m1_kg, p.m2_kg])
    K = np.array([[p.k1_N_m, -p.k1_N_m], [-p.k1_N_m, p.k1_N_m + p.k2_N_m]])
    ev = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real))
    assert (lo, hi) == pytest.approx(tuple(ev), rel=1e-12)
    assert lo == pytest.approx(7.7801, abs=5e-4) and hi == pytest.approx(69.964, abs=5e-3)


def test_preset_rig_matches_table_4_1():
    """Table 4.1 (experimental set-up): 106 kg, 13.5 kg, 6842 N/m, 28 643 N/m,
    f1 (w1) = 1.28 Hz (8.03 rad/s), f2 (w2) = 8.16 Hz (51.27 rad/s).

    DISAGREEMENT with the table: sqrt(K2/m2) = 46.06 rad/s (7.33 Hz), NOT 51.27.  The
    table's f2 is sqrt((K1 + K2)/m2) = 51.27 rad/s = 8.16 Hz, the wheel-hop frequency
    with the sprung mass held fixed.  SAQ's ``omega2_rad_s`` is sqrt(K2/m2) as defined
    under Eq. 2.8; the coupled wheel-hop frequency (51.39 rad/s) is a third value.
    """
    p = PRESETS["rig"]
    assert (p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m) == (106.0, 13.5, 6842.0, 28643.0)
    assert p.omega1_rad_s == pytest.approx(8.03, abs=0.005)
    assert p.omega1_rad_s / (2 * math.pi) == pytest.approx(1.28, abs=0.005)
    assert p.omega2_rad_s == pytest.approx(math.sqrt(28643 / 13.5), rel=1e-15)
    assert p.omega2_rad_s == pytest.approx(46.06, abs=0.005)  # what is TRUE for Eq. 2.8's w2
    table_w2 = math.sqrt((p.k1_N_m + p.k2_N_m) / p.m2_kg)
    assert table_w2 == pytest.approx(51.27, abs=0.005)  # Table 4.1's printed value
    assert table_w2 / (2 * math.pi) == pytest.approx(8.16, abs=0.005)
    assert abs(p.omega2_rad_s - 51.27) > 5.0  # the table's w2 is not sqrt(K2/m2)
    lo, hi = p.natural_frequencies_rad_s()
    assert lo < p.omega1_rad_s < table_w2 < hi


def test_preset_vehicle_matches_section_4_5():
    """§4.5 typical road vehicle: M1 = 264 kg, M2 = 44 kg, K1 = 24 500 N/m, K2 = 175 000 N/m."""
    p = PRESETS["vehicle"]
    assert (p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m) == (264.0, 44.0, 24500.0, 175000.0)
    assert p.omega1_rad_s == pytest.approx(9.6334, abs=5e-4)
    assert p.omega2_rad_s == pytest.approx(63.067, abs=5e-3)
    assert p.friction_N == 0.0
