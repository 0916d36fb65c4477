"""The exact engine against an independent reference for guide friction and the
Table A.4 dampers (``tests/reference_friction.py``: event-driven ``solve_ivp`` from rest,
Coulomb stick-slip on each mass, Eqs. 5.1-5.4; bilinear characteristics of Table A.4;
passive and type 4 of Table 2.1), on the rig preset at A = 6.35 mm (§4.2).

Per case: the largest relative difference over T_acc, T_susp, T_tire (each test prints
it; ``pytest -s``).  Observed at the time of writing, and the bar asserted (5-10x the
worst seen, far below the engine's 1e-6 acceptance tolerance):

===============================  ==========================  ==========  =====
group                            rad/s                       worst seen  bar
===============================  ==========================  ==========  =====
passive linear (normalisation)   8.03                        1.2e-13     1e-12
passive soft                     1.5 2.5 8.03 15 40          1.8e-12     1e-11
passive normal                   1.5 2.5 8.03 15 40          3.2e-12     2e-11
passive firm                     1.5 2.5 8.03 15 40          3.7e-12     2e-11
type 4 firm/soft                 1.5 2.5 8.03 15 40          2.7e-12     2e-11
passive soft + friction          1.5 2.0 2.5 4.0 8.03 40     1.2e-12     1e-11
type 4 firm/soft + friction      1.5 2.0 2.5 4.0 8.03 40     1.4e-12     1e-11
passive firm@0.5 + friction      1.5 15                      2.5e-13     2e-12
type 4 firm/soft@0.5 + friction  2.5 25                      2.5e-12     2e-11
===============================  ==========================  ==========  =====

The reference stops when successive period-boundary states agree within 1e-12 of A and
A w; with 1e-10 the passive differences were 1e-10 .. 3e-10 (its own stopping rule, not
the engine).

This reference found an engine defect, fixed with it (``saq_plant.model.engine.channels``):
under type 4 with a Table A.4 damper the law's factor vr = x1' - x2' and the damper's
break at vr = 0 were two guards on one surface, and the engine did not always switch
both when vr crossed 0: for the rest of that grid step it used the other stroke's
coefficient (40 rad/s: F_d = 2500 vr, the firm compression slope, while vr > 0).  Before
the fix type 4 differed by 3.1e-9 (15 rad/s) and 4.1e-7 (40 rad/s), with friction by
6.8e-8 (4 rad/s) and 3.3e-6 (8.03 rad/s, beyond the 1e-6 acceptance), changing with the
grid; at half capacity with friction, 25 rad/s, the pair looped through zero-length
events at rest and the engine reported "chattering".  Now the break is read from the
factor's sign (one surface), and every case agrees to round-off.

Run time: about 60 s of CPU on one core (100 s wall on a shared 2-core machine).
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import pytest

from reference_friction import FrictionReference, Result, linear, table_a4
from saq_controller.laws import make_law
from saq_plant.model.dampers import damper_model
from saq_plant.model.params import RIG_GUIDE_FRICTION_N, QuarterCarParams, preset
from saq_plant.model.steady import steady_state

A_RIG = 6.35e-3  # 12.7 mm peak-to-peak (§4.2)
LOW = (1.5, 2.0, 2.5, 4.0, 8.03, 40.0)  # with friction: three below the 3 rad/s break of §4.4
SPAN = (1.5, 2.5, 8.03, 15.0, 40.0)

#: group -> (law, on setting ("linear": the registry's default c), off setting, friction, capacity, bar, rad/s)
GROUPS: dict[str, tuple[str, str, str | None, bool, float, float, tuple[float, ...]]] = {
    "passive-linear": ("passive", "linear", None, False, 1.0, 1e-12, (8.03,)),
    "passive-soft": ("passive", "soft", None, False, 1.0, 1e-11, SPAN),
    "passive-normal": ("passive", "normal", None, False, 1.0, 2e-11, SPAN),
    "passive-firm": ("passive", "firm", None, False, 1.0, 2e-11, SPAN),
    "type4": ("type4", "firm", "soft", False, 1.0, 2e-11, SPAN),
    "passive-soft+friction": ("passive", "soft", None, True, 1.0, 1e-11, LOW),
    "type4+friction": ("type4", "firm", "soft", True, 1.0, 1e-11, LOW),
    "passive-firm@0.5+friction": ("passive", "firm", None, True, 0.5, 2e-12, (1.5, 15.0)),
    "type4@0.5+friction": ("type4", "firm", "soft", True, 0.5, 2e-11, (2.5, 25.0)),
}

def _params(group: str) -> QuarterCarParams:
    p = preset("rig")
    return p.with_friction(RIG_GUIDE_FRICTION_N) if GROUPS[group][3] else p


def _law(group: str) -> Any:
    name, on, off, _, cap, _, _ = GROUPS[group]
    p = _params(group)
    if on == "linear":
        return make_law(name, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    dampers = ({"damper": damper_model(on, cap)} if name == "passive"
               else {"damper_on": damper_model(on, cap), "damper_off": damper_model(off, cap)})
    return make_law(name, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg, dampers=dampers)


@cache
def reference(group: str, omega: float) -> Result:
    name, on, off, _, cap, _, _ = GROUPS[group]
    p = _params(group)
    ch_on = linear(_law(group).gains()["c_Ns_m"]) if on == "linear" else table_a4(on, cap)
    ch_off = table_a4(off, cap) if off else None
    return FrictionReference(name, ch_on, ch_off, p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m, p.friction_N,
                             omega, A_RIG).steady()


CASES = [pytest.param(g, w, id=f"{g}-{w:g}") for g, spec in GROUPS.items() for w in spec[6]]


@pytest.mark.parametrize("group,omega", CASES)
def test_engine_matches_the_friction_reference(group: str, omega: float) -> None:
    ref = reference(group, omega)
    assert ref.settled, (group, omega, ref.reason)
    engine = steady_state(_params(group), _law(group), omega, A_RIG)
    assert engine.converged, (group, omega, engine.status, engine.reason)
    rel = {k: abs(getattr(engine, k) / getattr(ref, k) - 1.0) for k in ("T_acc", "T_susp", "T_tire")}
    worst = max(rel.values())
    print(f"{group} {omega:g} rad/s: max rel diff {worst:.2e} {rel} (reference: {ref.periods} periods)")
    assert worst <= GROUPS[group][5], (group, omega, rel)


@pytest.mark.parametrize("group", ["passive-soft+friction", "type4+friction"])
def test_reference_sticks_at_low_frequency(group: str) -> None:
    """At 1.5 rad/s both masses stick part of the steady period, at times both at once
    (the reference's stick-slip modes really run), and not at 40 rad/s."""
    low = reference(group, 1.5)
    assert low.settled, low.reason
    assert min(low.stuck_segments) >= 1 and min(low.stuck_s) > 0.05 * 2.0 * math.pi / 1.5, low
    assert low.both_stuck_s > 0.0, low
    high = reference(group, 40.0)
    assert high.stuck_s == (0.0, 0.0), high


def test_table_a4_as_typed_is_saq_reading() -> None:
    """The reference's Table A.4 (typed from the thesis) is the table SAQ reads, setting by
    setting, with capacity scaling every force (not the break velocities)."""
    for setting in ("soft", "normal", "firm"):
        for cap in (1.0, 0.5):
            ours, saq = table_a4(setting, cap), damper_model(setting, cap)
            for f in ("ext_c1", "ext_c2", "ext_vb", "comp_c1", "comp_c2", "comp_vb"):
                assert getattr(ours, f) == pytest.approx(getattr(saq, f), rel=1e-15), (setting, cap, f)
            for v in (-0.5, -0.21, -0.1, 0.0, 0.1, 0.17, 0.5):
                assert ours.force(v) == pytest.approx(saq.force(v), rel=1e-14, abs=1e-12), (setting, cap, v)
