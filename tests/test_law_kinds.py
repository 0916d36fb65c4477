"""Kinds as classes: a law of a new kind, defined in this file alone, runs through both engines.

The kind below is not one of SAQ's: an orifice switched between two settings by a
controller that cannot predict the switch inside the control period (a slow valve
driver: it acts on the sample, a plain zero-order hold), whatever the node's
``switch_timing`` says.  The exact engine sees type 2's stage forces (Eq. 2.10), so the
ideal engine must give type 2's numbers; the node graph samples the switch, so it must
agree with the ideal engine to within the sampling error of a 1 kHz controller.  The
kind's ``message`` is its own (it counts its calls, so the test knows the controller
node asked the kind).  Nothing in the nodes, the engines or the figures is edited for
it: that is the point (``saq_controller.laws.kinds``).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from saq_controller.laws import LAWS, LawChoice, LawError, LawKind, register_law, unregister_law
from saq_controller.laws.kinds import KINDS
from saq_controller.laws.thesis import OnOffType2
from saq_plant.model.params import preset
from saq_plant.model.steady import steady_state, sweep


class SampledOnOff(LawKind):
    """An on-off orifice whose driver switches on the sample only."""

    name = "on-off-sampled"
    sliding = "switching"  # type 2's rule: its sliding is the fast-switching limit
    timing = "none"  # no switch predicted inside the period
    schedule_cost = 3.0

    def __init__(self) -> None:
        self.messages = 0

    def message(self, core, sig, seq):
        self.messages += 1
        out = core.stage_message(sig, seq)
        assert len(out) == 4  # mode, coefficient, force, seq: no predicted switch
        return out


SAMPLED_ON_OFF = SampledOnOff()


@dataclasses.dataclass(frozen=True)
class ToySampledType2(OnOffType2):
    name = "toy-type2-sampled"
    title = "type 2's rule on a valve switched on the sample (a test's kind)"
    reference = "Eq. 2.10; tests/test_law_kinds.py"
    kind = SAMPLED_ON_OFF


@pytest.fixture
def toy_law():
    register_law(ToySampledType2)
    try:
        yield ToySampledType2.name
    finally:
        unregister_law(ToySampledType2.name)
    assert ToySampledType2.name not in LAWS


def test_a_kind_checks_its_declarations():
    with pytest.raises(TypeError, match="sliding"):
        type("Bad", (LawKind,), {"sliding": "wobbly"})
    with pytest.raises(TypeError, match="timing"):
        type("Bad", (LawKind,), {"timing": "early"})
    assert set(KINDS) == {"passive", "on-off", "continuous", "variable", "active"}
    assert all(isinstance(cls.kind, LawKind) and cls.kind is KINDS[cls.kind.name] for cls in LAWS.values())


def test_register_refuses_taken_names_and_keeps_saq_laws(toy_law):
    with pytest.raises(LawError, match="taken"):
        register_law(ToySampledType2)
    with pytest.raises(LawError, match="stays registered"):
        unregister_law("type2")
    with pytest.raises(LawError, match="not a subclass"):
        register_law(dict)  # type: ignore[arg-type]


def test_the_registry_describes_the_new_kind(toy_law):
    from saq_controller.laws import describe_laws, format_laws

    entry = next(d for d in describe_laws() if d["name"] == toy_law)
    assert entry["kind"] == "on-off-sampled" and entry["dissipative"] is True
    assert f"kind {SAMPLED_ON_OFF.name};" in format_laws()
    law = LawChoice.of(toy_law, {"zeta": 0.5}).build(preset("chalasani"))
    sig = {"v1": 0.2, "vr": 0.1, "v2": 0.1, "z": 0.0, "zt": 0.0, "acc": 0.0}
    assert law.command(sig) == ("viscous", law.c_Ns_m, None)
    assert law.command(dict(sig, v1=-0.2)) == ("viscous", 0.0, None)  # "off": no force


OMEGAS = (5.0, 8.16, 12.0, 20.0, 45.0)
#: Sampled switching at 1 kHz against the exact switch: observed 5.5e-3 (T_acc, T_susp or
#: T_tire at 5 and 8.16 rad/s); type 2 with predicted timing stays under 5e-4.
SAMPLED_BAR = 2.5e-2
PREDICTED_BAR = 5e-4


def test_ideal_engine_gives_type2s_numbers(toy_law):
    """The exact engine sees type 2's stage forces and accounts the sliding the same way
    (the kind says ``switching``): identical steady states, T to 1e-12."""
    p = preset("chalasani")
    toy = sweep(p, LawChoice.of(toy_law).build(p), OMEGAS, 0.01)
    ref = sweep(p, LawChoice.of("type2").build(p), OMEGAS, 0.01)
    for a, b in zip(toy.results, ref.results):
        assert a.status == b.status
        if b.converged:
            for x, y in ((a.T_acc, b.T_acc), (a.T_susp, b.T_susp), (a.T_tire, b.T_tire)):
                assert x == pytest.approx(y, rel=1e-12)
            assert a.sliding_fraction == pytest.approx(b.sliding_fraction, abs=1e-12)
    assert any(r.converged for r in ref.results)


def test_graph_runs_the_new_kind_and_agrees_with_the_ideal_engine(toy_law, ros_context):
    """The controller node builds the law from the registry and asks the kind for every
    message; the switch lands on the next sample, so the graph differs from the ideal
    engine by the sampling error of a 1 kHz controller (bar below; type 2 with
    *predicted* timing agrees to 5e-4, ``test_graph_engine.py``)."""
    from saq_sweep.nodes.graph import run_graph

    p = preset("chalasani")
    choice = LawChoice.of(toy_law)
    omegas = (5.0, 8.16)
    before = SAMPLED_ON_OFF.messages
    run = run_graph(p, choice, list(omegas), 0.01, context=ros_context, timeout_s=400)
    assert len(run.results) == len(omegas)
    assert SAMPLED_ON_OFF.messages - before > 1000  # one message per control period
    worst = 0.0
    for g in run.results:
        ideal = steady_state(p, choice.build(p), g.omega_rad_s, 0.01)
        assert ideal.converged and g.status == "converged", (g.omega_rad_s, ideal.status, g.status)
        for gv, iv in ((g.T_acc, ideal.T_acc), (g.T_susp, ideal.T_susp), (g.T_tire, ideal.T_tire)):
            worst = max(worst, abs(gv / iv - 1.0))
    print(f"\nsampled on-off kind: worst |graph/ideal - 1| = {worst:.3g}")
    assert math.isfinite(worst) and worst < SAMPLED_BAR
    # ... and more than predicted timing's error: the node used the kind's timing, not its own
    assert worst > PREDICTED_BAR
