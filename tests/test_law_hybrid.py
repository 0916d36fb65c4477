"""Hybrid sky-hook/groundhook (``saq_controller.laws.hooks.Hybrid``, Ahmadian et al.):
F_d = B F_sky + (1 - B) F_gh, each part clipped by its own condition, on the Table 3.1
(chalasani) quarter car, A = 10 mm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import LAWS, LawChoice, make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import STATUSES, log_omegas, steady_state

P = preset("chalasani")
W1 = P.omega1_rad_s
WN = P.natural_frequencies_rad_s()
T_NAMES = ("T_acc", "T_susp", "T_tire")
OMEGAS = [1.0, 3.0, W1, 15.0, 35.0, P.omega2_rad_s, 1.001 * WN[1], 150.0]


def law(name: str, **gains):
    return make_law(name, gains, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)


def max_rel(a, b) -> float:
    return max(abs(getattr(a, k) / getattr(b, k) - 1.0) for k in T_NAMES)


def test_stages_clip_each_part_by_its_own_condition():
    h = law("hybrid", zeta=0.5, blend=0.3)
    c = h.c_Ns_m
    assert c == pytest.approx(2 * 0.5 * W1 * P.m1_kg, rel=1e-15)
    # x1' vr > 0 (sky-hook on), -x2' vr < 0 (groundhook off)
    assert h.force({"v1": 0.2, "v2": 0.1, "vr": 0.1}) == pytest.approx(0.3 * c * 0.2)
    # both on: x1' and x2' of opposite signs
    assert h.force({"v1": 0.2, "v2": -0.1, "vr": 0.3}) == pytest.approx(0.3 * c * 0.2 + 0.7 * c * 0.1)
    # both off
    assert h.force({"v1": -0.2, "v2": 0.1, "vr": 0.3}) == 0.0
    assert LAWS["hybrid"].gain("blend").high == 1.0


@pytest.mark.parametrize("w", OMEGAS)
def test_blend_one_is_type1_and_blend_zero_is_groundhook(w):
    """B = 1 equals sky-hook type 1 (Eq. 2.9) and B = 0 the groundhook, with the same zeta,
    within 1e-12 (observed <= 3.5e-14 and <= 7.2e-14), with the same status where either
    does not converge."""
    for blend, other in ((1.0, "type1"), (0.0, "groundhook")):
        a = steady_state(P, law("hybrid", blend=blend), w, 0.01)
        b = steady_state(P, law(other), w, 0.01)
        assert a.status == b.status, (blend, w, a.status, b.status)
        if a.converged:
            assert max_rel(a, b) <= 1e-12, (blend, w, max_rel(a, b))


def test_forty_frequency_sweep_converges_or_says_why():
    h = law("hybrid")
    results = [steady_state(P, h, float(w), 0.01) for w in log_omegas(1.0, 150.0, 40)]
    for r in results:
        assert r.status in STATUSES
        if not r.converged:
            assert r.reason and all(math.isnan(getattr(r, k)) for k in T_NAMES)
    assert sum(r.converged for r in results) >= 38


def test_grid_convergence_and_homogeneity():
    h = law("hybrid")
    from saq_plant.model.engine import QuarterCarSystem

    for w in (3.0, W1, 35.0, P.omega2_rad_s):
        n0 = QuarterCarSystem(P, h, w, 0.01).n_steps
        a = steady_state(P, h, w, 0.01)
        b = steady_state(P, h, w, 0.01, steps_per_period=2 * n0)
        c = steady_state(P, h, w, 0.05)
        assert a.converged and b.converged and c.converged, w
        # observed: grid 1.3e-14, 10 mm vs 50 mm 1.4e-13 (round-off)
        assert max_rel(a, b) <= 2e-13 and max_rel(a, c) <= 1e-12, (w, max_rel(a, b), max_rel(a, c))


@pytest.mark.parametrize("blend", [0.25, 0.5, 0.75])
def test_damper_only_dissipates_and_locks_within_both_sides(blend):
    """F_d vr >= 0 everywhere; in lock-up (vr = 0) the force lies between the forces on
    the two sides of vr = 0, [-(1 - B) c v, B c v] for the common velocity v."""
    h = law("hybrid", blend=blend)
    locked_somewhere = False
    for w in (0.5 * W1, W1, 20.0, 60.0):
        r = steady_state(P, h, w, 0.02, history=True)
        assert r.converged, (w, r.reason)
        hist = r.history
        power = hist.fd_N * hist.vr_m_s
        scale = float(np.max(np.abs(hist.fd_N)) * max(float(np.max(np.abs(hist.vr_m_s))), 0.02 * w)) + 1e-300
        assert float(np.min(power)) >= -1e-9 * scale, w
        L = hist.locked
        if L.any():
            locked_somewhere = True
            v = hist.x1dot_m_s[L]
            sky, ground = blend * h.c_Ns_m * v, -(1.0 - blend) * h.c_Ns_m * v
            lo, hi = np.minimum(sky, ground), np.maximum(sky, ground)
            tol = 1e-9 * float(np.max(np.abs(hist.fd_N))) + 1e-12
            assert np.all(hist.fd_N[L] >= lo - tol) and np.all(hist.fd_N[L] <= hi + tol), w
    assert locked_somewhere


@pytest.mark.timeout(600)
def test_graph_matches_the_ideal_engine(ros_context):
    """Both parts can act at once, one on each side of vr = 0: the controller sends the
    pair (F+, F-) (``Law.side_forces``, mode FORCE_PAIR) and the plant's valve delivers
    F+ while vr > 0, F- while vr < 0 and locks in between.  The graph at 1 kHz matches
    the ideal engine within 2 % at 8.16 and 30 rad/s (observed 1.6e-4 and 5.0e-3, T_acc
    at 30 rad/s: the held forces; the former 1 % bar was only 2x that)."""
    from saq_sweep.nodes.graph import run_graph

    choice = LawChoice.of("hybrid")
    run = run_graph(P, choice, [8.16, 30.0], 0.01, context=ros_context, timeout_s=500)
    law = choice.build(P)
    for g in run.results:
        ideal = steady_state(P, law, g.omega_rad_s, 0.01)
        assert ideal.converged and g.converged, (g.omega_rad_s, g.status, g.reason)
        rel = max(abs(getattr(g, k) - getattr(ideal, k)) / getattr(ideal, k) for k in ("T_acc", "T_susp", "T_tire"))
        assert rel < 0.02, (g.omega_rad_s, rel)


def test_side_forces_are_the_two_stages_at_the_sample():
    h = LawChoice.of("hybrid", {"blend": 0.3}).build(P)
    c, b = h.c_Ns_m, 0.3
    # x1' > 0 and x2' > 0: the sky part acts while vr > 0, the ground part while vr < 0
    up, down = h.side_forces({"v1": 0.2, "v2": 0.1, "vr": 0.1})
    assert up == pytest.approx(b * c * 0.2) and down == pytest.approx(-(1 - b) * c * 0.1)
    assert h.two_sided()
    assert not LawChoice.of("type1").build(P).two_sided()  # one part: one side at a time
    assert not LawChoice.of("groundhook").build(P).two_sided()
