"""The law protocol: what every semi-active law declares, and how gains become SI.

A law is one frozen dataclass subclass of :class:`Law` whose *class* attributes say

* ``name``, ``title``, ``reference`` -- the registry key, a one-line title and the
  equation or paper it comes from ("Eq. 2.9", "Savaresi et al. 2005");
* ``kind`` -- a :class:`~saq_controller.laws.kinds.LawKind`: what kind of device the
  law drives (``PASSIVE``, ``CONTINUOUS``: a servo valve producing a demanded force, so
  lock-up at vr = 0 -- Eq. 2.16 -- is physical; ``ON_OFF``: an orifice switched between
  two settings; ``VARIABLE``: a continuously variable coefficient; ``ACTIVE``: an
  actuator, a bound to compare against), and so how its force reaches the car
  (``saq_controller.laws.kinds``);
* ``factors`` / ``phi_sign`` -- the condition function Phi = phi_sign * prod(factors)
  of Table 2.1, each factor a signal of ``saq_plant.model.signals.SIGNALS`` or, where
  ``factor_terms`` says so, a linear combination of them (e.g. F* - c_max vr);
* ``signals`` -- every signal the law reads (its factors and its forces);
* ``gain_schema`` -- its gains (:class:`Gain`: name, unit, default, range, help, and
  how the dimensionless value becomes the SI field of the dataclass);
* ``table_a4`` -- which dataclass fields a Table A.4 damper characteristic can fill
  (``None``: the setting the user chose; a name: that fixed setting);

and whose instance fields hold the SI gains.  ``force_spec(on)`` gives the damper force
in the "on" (Phi > 0) and "off" (Phi < 0) stage as a linear combination of signals
plus, optionally, a damper characteristic of vr.  The CLI flags, the controller's ROS
parameters, ``run.yaml``, the figures' unit of Phi and ``saq laws`` are generated from these
declarations (``saq_controller.laws.registry``).

Sign convention (Eq. 2.7): F_d > 0 pulls the sprung mass down and the unsprung mass up;
a semi-active law only dissipates, F_d * vr >= 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

from saq_controller.laws.kinds import ON_OFF, LawKind
from saq_plant.model.signals import SIGNALS, condition_on
from saq_plant.shared.errors import SaqError

__all__ = ["LawError", "DamperCharacteristic", "ForceSpec", "Gain", "Law", "GAIN_SCALES"]


class LawError(SaqError):
    """Bad law name or gain; the message starts with the parameter's name."""


class DamperCharacteristic(Protocol):
    """A force-velocity law F(vr); see ``saq_plant.model.dampers``."""

    def breakpoints_m_s(self) -> tuple[float, ...]: ...

    def piece(self, region: int) -> tuple[float, float]: ...

    def force(self, v_m_s: float) -> float: ...


@dataclass(frozen=True)
class ForceSpec:
    """F_d = sum(coeff[s] * signal[s]) + damper(vr) (damper optional)."""

    linear: Mapping[str, float] = field(default_factory=dict)
    damper: DamperCharacteristic | None = None

    def evaluate(self, signals: Mapping[str, float]) -> float:
        force = sum(c * signals[s] for s, c in self.linear.items())
        if self.damper is not None:
            force += self.damper.force(signals["vr"])
        return force


#: How a dimensionless gain becomes its SI field, and that field's unit:
#: ``damping`` c = 2 zeta w1 m1 (Eqs. 2.9-2.12); ``stiffness`` alpha K1 = alpha w1^2 m1
#: (Eq. 2.11); ``as_is`` the value itself (already in its own unit).
GAIN_SCALES: Mapping[str, str] = {"damping": "N·s/m", "stiffness": "N/m", "as_is": ""}


@dataclass(frozen=True)
class Gain:
    """One gain of a law, as the user gives it (dimensionless as in the thesis)."""

    name: str  # CLI --name (dashes), ROS parameter and run.yaml key (underscores)
    symbol: str
    default: float
    low: float
    high: float
    help: str
    field: str  # the law dataclass's SI field it sets
    scale: str = "damping"
    unit: str = "1"  # unit of the value the user gives ("1": dimensionless)
    #: Another gain of the same law this one may not be below (a firm setting not softer
    #: than the soft one); checked by ``Law.check_order``.
    at_least: str = ""

    def __post_init__(self) -> None:
        if self.scale not in GAIN_SCALES:
            raise ValueError(f"scale must be one of {', '.join(GAIN_SCALES)} (got {self.scale!r})")
        if not (self.low <= self.default <= self.high):
            raise ValueError(f"{self.name}: default {self.default} outside [{self.low}, {self.high}]")

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    @property
    def si_unit(self) -> str:
        return GAIN_SCALES[self.scale] or self.unit

    def check(self, value: Any) -> float:
        """``value`` as a float inside [low, high], else ``LawError`` naming the gain."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise LawError(f"{self.name}: must be a finite number (got {value!r})")
        if value < self.low:
            raise LawError(f"{self.name}: must be >= {self.low:g} (got {value!r})")
        if value > self.high:
            raise LawError(f"{self.name}: must be <= {self.high:g} (got {value!r})")
        return float(value)

    def to_si(self, value: float, *, omega1_rad_s: float, m1_kg: float) -> float:
        if self.scale == "damping":
            return 2.0 * value * omega1_rad_s * m1_kg
        if self.scale == "stiffness":
            return value * (omega1_rad_s**2 * m1_kg)
        return value


class Law:
    """Base class of every law; see the module docstring for what a subclass declares."""

    name: ClassVar[str] = ""
    title: ClassVar[str] = ""
    reference: ClassVar[str] = ""
    kind: ClassVar[LawKind] = ON_OFF
    factors: ClassVar[tuple[str, ...]] = ()
    phi_sign: ClassVar[float] = 1.0
    signals: ClassVar[tuple[str, ...]] = ("vr",)
    gain_schema: ClassVar[tuple[Gain, ...]] = ()
    table_a4: ClassVar[Mapping[str, str | None]] = {}
    #: The controller node can run it: its force reaches the plant as one held command
    #: that the damper delivers where it dissipates (a force, or a coefficient/setting).
    graph_ready: ClassVar[bool] = True

    #: The law's rule reads x1'' (Eq. 2.7), which Coulomb guide friction (Eq. 5.3) makes
    #: discontinuous: the engine and the CLI refuse friction with it.
    needs_frictionless: ClassVar[bool] = False

    def force_spec(self, on: bool) -> ForceSpec:  # pragma: no cover - abstract
        raise NotImplementedError

    def factor_terms(self, name: str) -> Mapping[str, float]:
        """Factor ``name`` of Phi as a linear combination of signals: by default the
        signal itself; laws with derived factors override this."""
        return {name: 1.0}

    def factor_value(self, name: str, signals: Mapping[str, float]) -> float:
        return sum(c * signals[s] for s, c in self.factor_terms(name).items())

    def reference_force_spec(self) -> ForceSpec:
        """The active reference force F_d* of Figs. 3.3-3.5 (the "on" force, unclipped)."""
        return self.force_spec(True)

    def condition(self, signals: Mapping[str, float]) -> float:
        """Condition function Phi of Table 2.1."""
        phi = self.phi_sign
        for f in self.factors:
            phi *= self.factor_value(f, signals)
        return phi

    def is_on(self, signals: Mapping[str, float]) -> bool:
        return condition_on(self.phi_sign, [self.factor_value(f, signals) for f in self.factors])

    def stage_spec(self, signs: tuple[int, ...]) -> ForceSpec:
        """The force of the stage whose factors have ``signs`` (+1/-1 each; 0 on a
        surface counts as neither): the "on" or "off" force by Table 2.1's product rule.
        A law with more than two stages (each part clipped by its own condition)
        overrides this."""
        return self.force_spec(condition_on(self.phi_sign, signs))

    def force(self, signals: Mapping[str, float]) -> float:
        """F_d for measured ``signals`` (a mapping with the keys of ``signals``)."""
        values = [self.factor_value(f, signals) for f in self.factors]
        signs = tuple((v > 0.0) - (v < 0.0) for v in values)  # 0 on a surface
        return self.stage_spec(signs).evaluate(signals)

    def side_forces(self, signals: Mapping[str, float]) -> tuple[float, float]:
        """(F+, F-): the force on each side of vr = 0 at ``signals`` -- the stage with vr's
        sign set to +1 and to -1, every other factor's sign from the signals.  What a
        two-sided law's force-pair command carries (``saq_plant.shared.protocol``, mode
        FORCE_PAIR); ``LawError`` for a law without vr among its factors."""
        if "vr" not in self.factors:
            raise LawError(f"law: {self.name} has no factor vr: it has no sides of vr = 0")
        values = [self.factor_value(f, signals) for f in self.factors]
        signs = [(v > 0.0) - (v < 0.0) for v in values]
        k = self.factors.index("vr")
        out = []
        for side in (1, -1):
            signs[k] = side
            out.append(float(self.stage_spec(tuple(signs)).evaluate(signals)))
        return out[0], out[1]

    def two_sided(self) -> bool:
        """True when some stage acts on both sides of vr = 0 at once, so that one held
        force cannot carry it to the damper (``side_forces``; the kind decides:
        ``ContinuousKind.two_sided``)."""
        return self.kind.two_sided(self)

    def derived(self) -> dict[str, Any]:
        """What the law derived from the car (``finish``), for ``run.yaml``; {} if nothing."""
        return {}

    def gains(self) -> dict[str, float]:
        """The SI gains in use (``run.yaml``'s ``law_gains``)."""
        return {g.field: getattr(self, g.field) for g in self.gain_schema}

    def command(self, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        """What a controller sends the damper: ``(kind, value, damper)`` -- the law's kind
        decides (``LawKind.command``): the demanded force of a continuous law in every
        stage, the clipped force of a variable-coefficient law, any force of an active
        one, the stage's coefficient or Table A.4 setting of an on-off or passive law."""
        return self.kind.command(self, signals)

    @classmethod
    def require_graph(cls) -> None:
        """``LawError`` naming ``law`` if the controller node cannot run this law."""
        if not cls.graph_ready:
            raise LawError(f"law: {cls.name} runs in the ideal engine only (the graph's damper command "
                           "cannot carry its two-sided lock-up range yet)")

    @classmethod
    def gain(cls, name: str) -> Gain:
        for g in cls.gain_schema:
            if g.name == name:
                return g
        known = ", ".join(g.name for g in cls.gain_schema) or "none"
        raise LawError(f"{name}: not a gain of law {cls.name} (its gains: {known})")

    @classmethod
    def check_order(cls, values: Mapping[str, float], given: Iterable[str] = ()) -> None:
        """``LawError`` when ``values`` (every gain, dimensionless) break an ordering of
        the schema (``Gain.at_least``), naming the lower gain of the pair when the user
        ``given`` it, else the upper one."""
        given = set(given)
        for g in cls.gain_schema:
            low = g.at_least
            if low and values[g.name] < values[low]:
                got = f"got {g.name} {values[g.name]!r} < {low} {values[low]!r}"
                if low in given:
                    raise LawError(f"{low}: must be <= {g.name} ({got})")
                raise LawError(f"{g.name}: must be >= {low} ({g.help.split(',')[0]}; {got})")

    @classmethod
    def build(
        cls,
        gains: Mapping[str, float | None] | None = None,
        *,
        omega1_rad_s: float,
        m1_kg: float,
        dampers: Mapping[str, DamperCharacteristic] | None = None,
        car: Any = None,
    ) -> "Law":
        """The law for a car with w1 and m1, from dimensionless ``gains`` (missing or
        ``None``: the default) or, for the fields of ``table_a4``, damper ``dampers``
        (then the viscous gains do not apply).  ``car``: the whole
        ``QuarterCarParams``, for laws designed on the full model (``finish``)."""
        given = {k: v for k, v in (gains or {}).items() if v is not None}
        for name in given:
            cls.gain(name)  # LawError for a gain this law does not have
        if dampers:
            unknown = sorted(set(dampers) - set(cls.table_a4))
            if unknown or not cls.table_a4:
                raise LawError(f"damper: law {cls.name} takes no Table A.4 damper model")
            missing = sorted(set(cls.table_a4) - set(dampers))
            if missing:
                raise LawError(f"damper: law {cls.name} with damper models needs {', '.join(sorted(cls.table_a4))}")
            return cls(**dict(dampers))
        chosen = {g.name: g.check(given.get(g.name, g.default)) for g in cls.gain_schema}
        cls.check_order(chosen, given)
        values = {g.field: g.to_si(chosen[g.name], omega1_rad_s=omega1_rad_s, m1_kg=m1_kg) for g in cls.gain_schema}
        return cls(**values).finish(omega1_rad_s=omega1_rad_s, m1_kg=m1_kg, car=car)

    def finish(self, *, omega1_rad_s: float, m1_kg: float, car: Any = None) -> "Law":
        """The law with what it derives from the car filled in (e.g. K1 = w1^2 m1, an
        LQR gain); the base class needs nothing more."""
        return self

    @classmethod
    def describe(cls) -> dict[str, Any]:
        """What ``saq laws --json`` prints for this law."""
        return {
            "name": cls.name,
            "title": cls.title,
            "reference": cls.reference,
            "kind": cls.kind.name,
            "dissipative": cls.kind.dissipative,
            "needs_frictionless": cls.needs_frictionless,
            "condition": {"factors": list(cls.factors), "sign": cls.phi_sign},
            "signals": [{"name": s, "symbol": SIGNALS[s].symbol, "unit": SIGNALS[s].unit} for s in cls.signals],
            "gains": [
                {"name": g.name, "flag": g.flag, "symbol": g.symbol, "unit": g.unit, "default": g.default,
                 "range": [g.low, g.high], "help": g.help, "si_field": g.field, "si_unit": g.si_unit,
                 "at_least": g.at_least or None}
                for g in cls.gain_schema
            ],
            "table_a4": dict(cls.table_a4),
            "engines": ["ideal", "graph"] if cls.graph_ready else ["ideal"],
        }
