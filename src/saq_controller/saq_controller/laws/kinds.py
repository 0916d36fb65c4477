"""Law kinds as objects: what kind of device a law drives, and everything that follows from it.

A law's *kind* says how its force reaches the car.  Every place that used to branch on
the kind's name asks the kind instead:

* the exact engine reads ``sliding`` (what a Filippov sliding mode on the law's
  surfaces is: the lock-up of §2.5, the limit of infinitely fast switching of §3.4.1, or
  nothing to report) and ``switches`` (a passive law's force does not switch);
* a law's damper command (``Law.command``) is ``command(law, signals)``;
* the controller node's ``/saq/damper_cmd`` message is ``message(core, sig, seq)``, built
  from the public steps of ``saq_controller.node.ControllerCore`` (``stage_message``,
  ``force_message``, ``pair_message``, ``active_message``), and its predicted switch
  timing is ``timing`` (``switch``: the instant of a switch inside the period; ``lead``:
  the force demanded at mid-period; ``none``);
* ``/saq/damper_cmd``'s mode code is ``mode_code(on)``;
* the figures' scheduling weight is ``schedule_cost``; ``saq laws`` prints ``name``.

A new kind is one subclass here or anywhere else (a test defines one:
``tests/test_law_kinds.py``), and a law declares it with ``kind = MY_KIND``.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

from saq_plant.model.kinds import SLIDING_ACCOUNTS
from saq_plant.shared.protocol import DamperMode

__all__ = ["LawKind", "PassiveKind", "OnOffKind", "ContinuousKind", "VariableKind", "ActiveKind", "LawForce",
           "PASSIVE", "ON_OFF", "CONTINUOUS", "VARIABLE", "ACTIVE", "KINDS", "TIMINGS"]

#: How a kind uses the controller's predicted switch timing (``switch_timing`` predicted).
TIMINGS = ("switch", "lead", "none")


@dataclass(frozen=True)
class LawForce:
    """The force of a law at signals, stage included (``Law.force``), as a force spec."""

    law: Any

    def evaluate(self, signals: Mapping[str, float]) -> float:
        return self.law.force(signals)


class LawKind:
    """Base class of the kinds; a subclass sets the class attributes and overrides
    ``command`` and ``message`` (the defaults are those of an orifice switched between
    settings, ``OnOffKind``).  ``law`` arguments are ``saq_controller.laws.base.Law``
    instances (not imported here: ``base`` imports this module)."""

    name: ClassVar[str] = ""
    #: The force only dissipates, F_d vr >= 0 (False: an actuator, a bound to compare against).
    dissipative: ClassVar[bool] = True
    #: The force changes with the law's stages (False: one force law throughout, passive).
    switches: ClassVar[bool] = True
    #: What the engine accounts a sliding mode on the law's surfaces as (``SLIDING_ACCOUNTS``).
    sliding: ClassVar[str] = "switching"
    #: How the controller's predicted switch timing applies (``TIMINGS``).
    timing: ClassVar[str] = "switch"
    #: Relative cost of a sweep of a law of this kind (the figures' scheduling weight).
    schedule_cost: ClassVar[float] = 3.0

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        if cls.sliding not in SLIDING_ACCOUNTS:
            raise TypeError(f"{cls.__name__}.sliding must be one of {SLIDING_ACCOUNTS} (got {cls.sliding!r})")
        if cls.timing not in TIMINGS:
            raise TypeError(f"{cls.__name__}.timing must be one of {TIMINGS} (got {cls.timing!r})")

    def __repr__(self) -> str:
        return f"<law kind {self.name}>"

    def mode_code(self, on: bool) -> int:
        """``/saq/damper_cmd``'s mode code for the law's stage ``on``."""
        return int(DamperMode.ON if on else DamperMode.OFF)

    def command(self, law: Any, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        """What a controller sends the damper: ``(command kind, value, damper)`` (the
        plant's ``saq_plant.model.stepper.COMMAND_KINDS``): here the stage's viscous
        coefficient, or its Table A.4 characteristic."""
        spec = law.force_spec(law.is_on(signals))
        if spec.damper is not None:
            return "setting", 0.0, spec.damper
        return "viscous", float(spec.linear.get("vr", 0.0)), None

    def message(self, core: Any, sig: dict[str, float], seq: float) -> list[float]:
        """The controller node's ``/saq/damper_cmd`` data for law signals ``sig``."""
        return core.stage_message(sig, seq)

    def two_sided(self, law: Any) -> bool:
        """Whether some stage of ``law`` acts on both sides of vr = 0 at once."""
        return False


class PassiveKind(LawKind):
    """A passive damper: one force law, no switching (``mode_code`` PASSIVE)."""

    name = "passive"
    switches = False
    sliding = "none"
    timing = "none"
    schedule_cost = 1.0

    def mode_code(self, on: bool) -> int:
        return int(DamperMode.PASSIVE)


class OnOffKind(LawKind):
    """An orifice switched between two settings; its Filippov sliding is the limit of
    infinitely fast switching (§3.4.1)."""

    name = "on-off"


class ContinuousKind(LawKind):
    """A servo valve producing a demanded force F*: it delivers F* where F* vr > 0 and
    holds the masses together at vr = 0 (lock-up, Eq. 2.16) -- so the command is the
    *demanded* force in every stage: sending 0 in the "off" stage would release every
    lock-up as soon as round-off flips the sign of Phi at vr = 0."""

    name = "continuous"
    sliding = "lock-up"
    timing = "lead"
    schedule_cost = 2.5

    def command(self, law: Any, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        return "force", law.reference_force_spec().evaluate(signals), None

    def message(self, core: Any, sig: dict[str, float], seq: float) -> list[float]:
        if core.two_sided:
            return core.pair_message(sig, seq)
        return core.force_message(core.law.force_spec(True), sig, seq)  # F*, unclipped: the device clips

    def two_sided(self, law: Any) -> bool:
        """True when some stage acts on both sides of vr = 0 at once (a law whose parts are
        clipped by their own conditions: the hybrid), so that one held force cannot
        carry it to the damper (``Law.side_forces``)."""
        if "vr" not in law.factors:
            return False
        k = law.factors.index("vr")
        others = [(1, -1)] * (len(law.factors) - 1)
        for rest in itertools.product(*others):
            up = law.stage_spec(tuple([*rest[:k], 1, *rest[k:]]))
            down = law.stage_spec(tuple([*rest[:k], -1, *rest[k:]]))
            if up.linear and down.linear:
                return True
        return False


class VariableKind(LawKind):
    """A continuously variable coefficient c in [c_min, c_max]: the force c vr is
    continuous in the state; the command is the clipped force itself (F vr >= 0 by
    construction, ``saq_controller.laws.clipped``)."""

    name = "variable"
    sliding = "none"
    timing = "lead"
    schedule_cost = 2.5

    def command(self, law: Any, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        return "force", law.force(signals), None

    def message(self, core: Any, sig: dict[str, float], seq: float) -> list[float]:
        return core.force_message(LawForce(core.law), sig, seq)


class ActiveKind(LawKind):
    """An actuator: any force, not dissipative -- a bound to compare against, never a
    semi-active law."""

    name = "active"
    dissipative = False
    sliding = "none"
    timing = "lead"
    schedule_cost = 2.5

    def command(self, law: Any, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        return "active", law.reference_force_spec().evaluate(signals), None

    def message(self, core: Any, sig: dict[str, float], seq: float) -> list[float]:
        return core.active_message(sig, seq)


PASSIVE, ON_OFF, CONTINUOUS, VARIABLE, ACTIVE = PassiveKind(), OnOffKind(), ContinuousKind(), VariableKind(), ActiveKind()
#: SAQ's own kinds by name.
KINDS: Mapping[str, LawKind] = MappingProxyType({k.name: k for k in (PASSIVE, ON_OFF, CONTINUOUS, VARIABLE, ACTIVE)})
