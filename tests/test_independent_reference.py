"""The ideal engine against an independent reference, for every law of the registry.

The reference (``tests/reference_ivp.py`` with ``tests/reference_valves.py``) integrates
the quarter car from rest with scipy's ``solve_ivp`` (DOP853, rtol 1e-12), restarting at
every switching surface and kink, and shares no code with ``saq_plant.model`` or the law
classes: the thesis laws of Table 2.1 and §3.4.2 with the §2.5 lock-up, Filippov sliding
on x1' = 0 for the on-off types 2 and 2* (Eq. 2.10), the acceleration-driven laws as
their papers' two-state rules in the limit of an instantaneous valve (ADD: Savaresi et
al. 2005; SH-ADD: Savaresi & Spelta 2007), PDD's coefficient (Morselli & Zanasi 2008),
and the LQR laws with their own Riccati solve.  Every law at its registry defaults on the
chalasani preset (Table 3.1), A = 10 mm, at >= 5 frequencies from 2 rad/s to past wheel
hop where the reference settles from rest in a few hundred periods.

Each law's bar is 5-10x the worst relative difference observed over its points and over
T_acc, T_susp and T_tire (``BARS``; observed values in
``benchmarks/TOLERANCES.md``, "Independent references", which
``tests/test_reference_coverage.py`` keeps in step with this file).  What limits the
agreement is the reference's own stopping rule (successive period-boundary states within
1e-9 of A and A w): on slow transients, the distance left to the orbit (passive at
100 rad/s, 1.6e-8; type 3 at 1-3 rad/s, ~1e-8).  Groundhook is compared between 15 and
35 rad/s only: it leaves the body mode nearly undamped, so from rest the reference needs
thousands of periods below 12 rad/s, and at 8.16, 50 and 100 rad/s neither engine finds
a stable period-1 orbit (bounded, not periodic).  Likewise type 2 at 30 rad/s (an
unstable orbit, |mu| = 1.25) is left out; type 2's sliding is compared at 12-60 rad/s.
"""

from __future__ import annotations

import pytest

from reference_ivp import Reference, si_gains
from saq_controller.laws import LAWS, make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import log_omegas, steady_state
from saq_sweep.analysis.ride import passive_transmissibility

P = preset("chalasani")
A = 0.01
#: The engine's steady-state tolerance here: well below every bar, so that the comparison
#: is of the integrations, not of where the period test stopped.  At its default (1e-6) a
#: plain orbit is accepted within 1e-6 when Newton's polish fails -- type 2 at 40 rad/s
#: (contraction 0.85 a period) failed it on one host's OpenBLAS kernels (Haswell path on a
#: Zen 5 CPU) and passed it on another's (SkylakeX): 1.3e-6 off against a 2e-8 bar.
ENGINE_TOL = 1e-10

#: law -> the frequencies (rad/s) compared; 4.08 rad/s = w1/2 (lock-up, §2.5), 8.16 = w1.
POINTS: dict[str, tuple[float, ...]] = {
    "passive": (2.0, 8.16, 30.0, 60.0, 100.0),
    "type1": (2.0, 4.08, 8.16, 16.0, 30.0),
    "type2": (3.0, 6.0, 12.0, 15.0, 20.0, 40.0, 60.0),  # >= 12 rad/s: Filippov sliding on x1' = 0
    "type2star": (2.0, 4.08, 8.16, 30.0, 60.0),
    "type3": (1.0, 2.0, 3.0, 8.16, 20.0),
    "type4": (2.0, 4.08, 8.16, 30.0, 60.0),
    "groundhook": (15.0, 20.0, 25.0, 30.0, 35.0),  # lock-up at 15; the body mode barely damped: see above
    "hybrid": (2.0, 4.08, 8.16, 30.0, 60.0),  # B = 0.5: two-sided lock-up range
    "add": (2.0, 4.08, 6.0, 8.16, 12.0),
    "shadd": (2.0, 4.08, 8.16, 12.0, 40.0),
    "pdd": (2.0, 4.08, 6.0, 8.16, 12.0),
    "clipped-lqr": (2.0, 8.16, 12.0, 20.0, 60.0),
    "active-lqr": (2.0, 8.16, 16.0, 40.0, 60.0),
}

#: law -> the bar on max |engine / reference - 1| over its points and the three T's.
BARS: dict[str, float] = {
    "passive": 1e-7, "type1": 2e-8, "type2": 2e-8, "type2star": 1e-8, "type3": 1e-7, "type4": 2e-9,
    "groundhook": 2e-8, "hybrid": 2e-8, "add": 1e-9, "shadd": 1e-9, "pdd": 1e-9, "clipped-lqr": 2e-9,
    "active-lqr": 5e-9,
}

#: Where the reference must find the state sliding on x1' = 0 in the final period (and where not).
SLIDING = {("type2", w): w >= 12.0 for w in POINTS["type2"]}

CASES = [(name, w) for name, ws in POINTS.items() for w in ws]


def reference_for(name: str, omega: float) -> Reference:
    law = make_law(name, {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg, car=P)
    return Reference(name, si_gains(law), P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m, omega, A)


@pytest.mark.parametrize("name,omega", CASES, ids=[f"{n}-{w:g}" for n, w in CASES])
def test_engine_matches_an_independent_event_driven_integration(name, omega):
    law = make_law(name, {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg, car=P)
    engine = steady_state(P, law, omega, A, tol=ENGINE_TOL)
    assert engine.converged, engine.reason
    ref = reference_for(name, omega).steady(max_periods=600)
    assert ref.settled, (name, omega, ref.reason)
    if (name, omega) in SLIDING:
        assert ("sliding" in ref.kinds) == SLIDING[name, omega], (name, omega, ref.kinds)
    rel = {k: abs(getattr(engine, k) / getattr(ref, k) - 1.0) for k in ("T_acc", "T_susp", "T_tire")}
    print(f"{name} {omega:g} rad/s: max rel diff {max(rel.values()):.2e} (reference: {ref.periods} periods)")
    assert max(rel.values()) <= BARS[name], (name, omega, rel, BARS[name])


def test_every_registry_law_has_five_reference_points():
    """No law enters the registry without a reference entry and a bar of its own."""
    assert set(POINTS) == set(LAWS) == set(BARS)
    assert all(len(set(ws)) >= 5 for ws in POINTS.values())
    assert all(0.0 < bar <= 1e-6 for bar in BARS.values())


def test_passive_closed_form_is_the_engine_steady_state():
    """``passive_transmissibility`` (|H(jw)| / w, the baseline of ``benchmarks/bench_sweep.py``)
    against the engine from rest on the benchmark's 1-150 rad/s grid (observed at the
    time of writing: 2e-13 on 10 frequencies; bar 3e-12)."""
    law = make_law("passive", {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    omegas = log_omegas(1.0, 150.0, 10)
    closed = passive_transmissibility(P, law.gains()["c_Ns_m"], omegas)
    for w, want in zip(omegas, closed):
        r = steady_state(P, law, float(w), A)
        assert r.converged, r.reason
        for got, exp in zip((r.T_acc, r.T_susp, r.T_tire), want):
            assert abs(got / exp - 1.0) <= 3e-12, (w, got, exp)
