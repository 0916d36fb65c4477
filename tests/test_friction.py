"""Guide dry friction of the rig (Eqs. 5.1-5.4): Coulomb stick/slip on each mass.

SAQ puts F_f/2 on each mass against its absolute velocity (Eqs. 5.3-5.4) and treats
x_i' = 0 as a sliding surface: a mass sticks while the friction force needed to hold it
stays within +-F_f/2 (the breakaway condition, cf. Eq. 5.2) -- no viscous band is needed.
"""

from __future__ import annotations

import numpy as np
import pytest

from saq_controller.laws import make_law
from saq_plant.model.dampers import damper_model
from saq_plant.model.params import RIG_GUIDE_FRICTION_N, preset
from saq_plant.model.steady import steady_state

A_RIG = 6.35e-3  # 12.7 mm peak-to-peak (§4.2)


def _rig_history(law_name: str, dampers: dict, omega: float):
    p = preset("rig").with_friction(RIG_GUIDE_FRICTION_N)
    law = make_law(law_name, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg, dampers=dampers)
    r = steady_state(p, law, omega, A_RIG, history=True)
    assert r.status == "converged", r.reason
    return p, r


@pytest.mark.parametrize(
    "law_name, dampers",
    [
        ("passive", {"damper": damper_model("soft")}),
        ("type4", {"damper_on": damper_model("firm"), "damper_off": damper_model("soft")}),
    ],
)
def test_stick_slip_bounds_and_dissipation(law_name: str, dampers: dict) -> None:
    p, r = _rig_history(law_name, dampers, 2.0)  # below the 3 rad/s break of §4.4
    h = r.history
    half = 0.5 * p.friction_N
    # Friction never exceeds its level, and opposes motion (dissipates) when slipping.
    assert np.max(np.abs(h.friction1_N)) <= half * (1 + 1e-9)
    assert np.max(np.abs(h.friction2_N)) <= half * (1 + 1e-9)
    slipping1 = ~h.stuck1
    assert np.all(h.friction1_N[slipping1] * h.x1dot_m_s[slipping1] >= -1e-12)
    # At this low frequency the masses do stick part of the period, at zero velocity.
    assert h.stuck1.any() or h.stuck2.any()
    if h.stuck1.any():
        assert np.max(np.abs(h.x1dot_m_s[h.stuck1])) < 1e-9
    if h.stuck2.any():
        assert np.max(np.abs(h.x2dot_m_s[h.stuck2])) < 1e-9


def test_friction_matters_at_low_frequency_only() -> None:
    """§4.4: friction dominates the measured response below ~3 rad/s, not above."""
    p0 = preset("rig")
    pf = p0.with_friction(RIG_GUIDE_FRICTION_N)
    soft = {"damper": damper_model("soft")}
    law = make_law("passive", omega1_rad_s=p0.omega1_rad_s, m1_kg=p0.m1_kg, dampers=soft)
    rel = {}
    for w in (1.5, 30.0):
        with_f = steady_state(pf, law, w, A_RIG)
        without = steady_state(p0, law, w, A_RIG)
        assert with_f.converged and without.converged
        rel[w] = abs(with_f.T_susp / without.T_susp - 1.0)
    assert rel[1.5] > 5 * rel[30.0]
