"""Groundhook (``saq_controller.laws.hooks.GroundHook``): F_d = -c x2' where -x2' vr > 0.

The mirror of the sky-hook type 1 (Eq. 2.9) on the unsprung mass (Valášek et al. 1997),
on the Table 3.1 (chalasani) quarter car.  It is the proof that a law is one class: the
ideal engine, the controller node and the CLI take it from the registry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import LAWS, LawChoice, make_law
from saq_plant.model.engine import QuarterCarSystem
from saq_plant.model.params import preset
from saq_plant.model.steady import STATUSES, log_omegas, steady_state

P = preset("chalasani")
W1 = P.omega1_rad_s
WN = P.natural_frequencies_rad_s()
T_NAMES = ("T_acc", "T_susp", "T_tire")
#: Where the groundhook response from rest settles within 400 periods (below, what
#: happens elsewhere; 1, 3 and 8.16 rad/s, used before issue 14, do not).
OMEGAS = [1.14, 3.18, 5.31, 15.0, 30.0, 35.0, 47.0]


def groundhook(**gains):
    return make_law("groundhook", gains, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)


def max_rel(a, b) -> float:
    return max(abs(getattr(a, k) / getattr(b, k) - 1.0) for k in T_NAMES)


def test_registered_with_its_gain():
    cls = LAWS["groundhook"]
    assert cls.kind.name == "continuous" and cls.factors == ("v2", "vr") and cls.phi_sign == -1.0
    lw = groundhook(zeta=0.5)
    assert lw.c_Ns_m == pytest.approx(2 * 0.5 * W1 * P.m1_kg, rel=1e-15)
    # Phi = -x2' vr: on where the groundhook force -c x2' dissipates
    sig = {"v2": 0.3, "vr": -0.2}
    assert lw.is_on(sig) and lw.force(sig) == pytest.approx(-lw.c_Ns_m * 0.3)
    assert lw.force(sig) * sig["vr"] > 0
    assert not lw.is_on({"v2": 0.3, "vr": 0.2}) and lw.force({"v2": 0.3, "vr": 0.2}) == 0.0


def test_forty_frequency_sweep_converges_or_says_why():
    """Every point of a 40-frequency 1-150 rad/s sweep converged, or not_converged with
    its reason and no numbers -- never diverged (the damper only dissipates).

    Pure groundhook leaves the body mode without damping except through the wheel
    force.  From rest (issue 14; zeta = 0.707) the response settles within 400 periods
    at 22 of 40 points at the time of writing: all of 11.5-47 rad/s and 10 of the 17
    below 7.8 rad/s (the others still drifting: the body mode decays slowly); near the
    body resonance (7.8-10.1 rad/s) and from 53 rad/s up the shooting orbit is
    Floquet-unstable or neutral and the motion settles on a bounded, beating
    (quasi-periodic) envelope -- e.g. at 69 rad/s the suspension deflection peaks
    wander between 13 and 35 mm per period after 1 200 periods.  All are reported
    ``not_converged``.  (From the passive start, before issue 14: 29 of 40.)"""
    lw = groundhook()
    results = [steady_state(P, lw, float(w), 0.01) for w in log_omegas(1.0, 150.0, 40)]
    for r in results:
        assert r.status in STATUSES
        if r.converged:
            assert all(math.isfinite(getattr(r, k)) and getattr(r, k) > 0 for k in T_NAMES)
        else:
            assert r.status == "not_converged" and "bounded" in r.reason, (r.omega_rad_s, r.status, r.reason)
            assert all(math.isnan(getattr(r, k)) for k in T_NAMES)
    converged = [r.omega_rad_s for r in results if r.converged]
    assert len(converged) >= 20
    assert all(r.converged for r in results if 11.0 < r.omega_rad_s < 48.0)


def test_grid_convergence_exact_zero_finder():
    """Doubling the steps per period changes no T by more than 2e-10 (observed <= 2.1e-11)."""
    lw = groundhook()
    for w in OMEGAS:
        n0 = QuarterCarSystem(P, lw, w, 0.01).n_steps
        a = steady_state(P, lw, w, 0.01)
        b = steady_state(P, lw, w, 0.01, steps_per_period=2 * n0)
        assert a.status == b.status == "converged", (w, a.reason, b.reason)
        assert max_rel(a, b) <= 2e-10, (w, max_rel(a, b))


def test_positive_homogeneity_in_amplitude():
    """Linear in the state: T at A = 1 mm and 50 mm agree within 5e-10 (observed <= 6.4e-11)."""
    lw = groundhook()
    for w in OMEGAS:
        a = steady_state(P, lw, w, 0.001)
        b = steady_state(P, lw, w, 0.05)
        assert a.status == b.status == "converged", w
        assert max_rel(a, b) <= 5e-10, (w, max_rel(a, b))


def test_newton_result_is_the_from_rest_steady_state():
    """The Newton-shooting orbit equals plain period-by-period integration from rest
    where that settles within 3 000 periods (at 3 and 8.16 rad/s it does not: the body
    mode, undamped by a pure groundhook, decays too slowly)."""
    lw = groundhook()
    for w in (15.0, 30.0, 35.0):
        a = steady_state(P, lw, w, 0.01)
        b = steady_state(P, lw, w, 0.01, newton=False, max_periods=3000)
        assert a.converged and b.converged, (w, b.reason)
        assert max_rel(a, b) <= 1e-5, (w, max_rel(a, b))


@pytest.mark.parametrize("zeta", [0.707, 1.0, 2.0])
def test_damper_only_dissipates_and_lock_up_is_consistent(zeta):
    """F_d vr >= 0 at every history sample; while the damper locks (vr = 0, §2.5) it
    delivers the holding force, never more than the demanded -c x2' and of its sign,
    and breaks away where the holding force reaches an end of that range: the demand
    (Eq. 2.16 with F_d** = -c x2') or zero."""
    lw = groundhook(zeta=zeta)
    locked_somewhere = False
    n_conv = 0
    for w in (0.5 * W1, 15.0, 20.0, 40.0):
        r = steady_state(P, lw, w, 0.02, history=True)
        if not r.converged:
            assert "bounded" in r.reason or "differ" in r.reason, (w, r.reason)
            continue
        n_conv += 1
        h = r.history
        power = h.fd_N * h.vr_m_s
        scale = float(np.max(np.abs(h.fd_N)) * max(float(np.max(np.abs(h.vr_m_s))), 0.02 * w)) + 1e-300
        assert float(np.min(power)) >= -1e-9 * scale, (w, float(np.min(power)))
        L = h.locked
        if not L.any():
            continue
        locked_somewhere = True
        assert np.max(np.abs(h.vr_m_s[L])) <= 1e-9
        demand = -lw.c_Ns_m * h.x2dot_m_s
        fscale = float(np.max(np.abs(demand)))
        assert np.all(h.fd_N[L] * demand[L] >= -1e-9 * fscale**2)
        assert np.all(np.abs(h.fd_N[L]) <= np.abs(demand[L]) * (1 + 1e-9) + 1e-9 * fscale)
        for i in [i for i in range(len(L) - 1) if L[i] and not L[i + 1]]:
            # breakaway: the holding force leaves [0, -c x2'] at one of its ends
            edge = min(abs(h.fd_N[i] - demand[i]), abs(h.fd_N[i]))
            assert edge <= 1e-6 * fscale, (w, h.t_s[i], h.fd_N[i], demand[i])
    assert n_conv >= 3 and locked_somewhere


def test_friction_is_refused_on_its_surface():
    with pytest.raises(ValueError, match=r"friction_N: .*x2' = 0"):
        QuarterCarSystem(P.with_friction(8.6), groundhook(), 10.0, 0.01)


@pytest.mark.timeout(600)
def test_graph_controller_computes_it_from_measured_signals(ros_context):
    """The controller node takes x2' = x1' - vr (the plant's x1' and the LVT) and the
    graph at 1 kHz matches the ideal engine within 1 % at 15 and 30 rad/s (observed
    1.7e-3 and 3.0e-3, T_acc: the held force)."""
    from saq_sweep.nodes.graph import run_graph

    choice = LawChoice.of("groundhook")
    run = run_graph(P, choice, [15.0, 30.0], 0.01, context=ros_context, timeout_s=500)
    lw = groundhook()
    for g in run.results:
        ideal = steady_state(P, lw, g.omega_rad_s, 0.01)
        assert ideal.converged and g.converged, (g.omega_rad_s, g.status, g.reason)
        assert max_rel(g, ideal) < 0.01, (g.omega_rad_s, max_rel(g, ideal))


def test_no_steady_state_at_the_body_resonance_from_rest():
    """At w1 = 8.16 rad/s the groundhook leaves the body mode undamped but for the wheel:
    the orbit shooting finds is neutral (|mu| = 1), the motion from rest never settles,
    and no number is reported (the graph, run by hand for 6 000 periods, agrees)."""
    r = steady_state(P, groundhook(), 8.16, 0.01, max_periods=1500)
    assert r.status == "not_converged" and math.isnan(r.T_acc), (r.status, r.T_acc)
    assert "not periodic" in r.reason or "still differ" in r.reason, r.reason
