"""The ideal engine against an independent reference (``tests/reference_ivp.py``:
``solve_ivp`` from rest with event restarts and the §2.5 lock-up, sharing no code with
``saq_plant.model``), for the thesis laws of Table 2.1 and §3.4.2 at their Fig. 3.25
gains, and groundhook and hybrid at their defaults, on the chalasani preset (Table 3.1),
A = 10 mm.

Observed at the time of writing (max relative difference over T_acc, T_susp, T_tire):
2e-12 .. 1.6e-8 (the largest for passive at 100 rad/s: the reference's own stopping
rule, successive period-boundary states within 1e-9 of A and A w, on a slowly decaying
transient).  Asserted: 1e-6, the
engine's acceptance tolerance.  Frequencies are where the reference settles within a
few hundred periods: type 3's undamped "off" stage makes its transient from rest decay
slowly elsewhere (e.g. 15 rad/s: more than 3 000 periods to agree within 1e-9).
"""

from __future__ import annotations

import pytest

from reference_ivp import Reference, si_gains
from saq_controller.laws import make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import log_omegas, steady_state
from saq_sweep.analysis.ride import passive_transmissibility

P = preset("chalasani")
A = 0.01
CASES = [
    ("passive", 8.16), ("passive", 100.0),  # the reference's linear case (its closed form: below)
    ("type1", 4.08), ("type1", 8.16), ("type1", 30.0),  # 4.08 rad/s = w1/2: lock-up (§2.5)
    ("type2", 3.0), ("type2", 6.0),  # below the chattering band (sliding on x1' = 0)
    ("type2star", 8.16), ("type2star", 30.0),
    ("type3", 2.0), ("type3", 8.16), ("type3", 20.0),
    ("type4", 8.16), ("type4", 30.0),
    ("groundhook", 15.0), ("groundhook", 30.0),  # beyond the thesis (Valášek et al. 1997), lock-up at 15
    ("hybrid", 4.08), ("hybrid", 8.16), ("hybrid", 30.0),  # B = 0.5: two-sided lock-up range
]


@pytest.mark.parametrize("name,omega", CASES, ids=[f"{n}-{w:g}" for n, w in CASES])
def test_engine_matches_an_independent_event_driven_integration(name, omega):
    law = make_law(name, {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    engine = steady_state(P, law, omega, A)
    assert engine.converged, engine.reason
    ref = Reference(name, si_gains(law), P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m, omega, A).steady(max_periods=600)
    assert ref.settled, (name, omega, ref.reason)
    for attr in ("T_acc", "T_susp", "T_tire"):
        got, want = getattr(engine, attr), getattr(ref, attr)
        assert abs(got / want - 1.0) <= 1e-6, (name, omega, attr, got, want)


def test_passive_closed_form_is_the_engine_steady_state():
    """``passive_transmissibility`` (|H(jw)| / w, the baseline of ``benchmarks/bench_sweep.py``)
    against the engine from rest on the benchmark's 1-150 rad/s grid: within 1e-6, the
    engine's acceptance tolerance (observed at the time of writing: 2e-13 on 10 frequencies)."""
    law = make_law("passive", {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    omegas = log_omegas(1.0, 150.0, 10)
    closed = passive_transmissibility(P, law.gains()["c_Ns_m"], omegas)
    for w, want in zip(omegas, closed):
        r = steady_state(P, law, float(w), A)
        assert r.converged, r.reason
        for got, exp in zip((r.T_acc, r.T_susp, r.T_tire), want):
            assert abs(got / exp - 1.0) <= 1e-6, (w, got, exp)
