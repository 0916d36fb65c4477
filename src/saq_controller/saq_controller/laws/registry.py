"""The law registry: every law SAQ knows, and what is generated from it.

``LAWS`` maps a law's name to its class (``saq_controller.laws.base.Law``), collected
from the law modules in listing order; ``register_law`` adds one from outside SAQ (a
plugin, a test) and ``unregister_law`` takes it out again.  From it come the CLI's ``--law`` choices and gain
flags, the controller node's ROS parameters, ``run.yaml``'s gain options, the figures' unit of Phi
and ``saq laws``.  A new law is one class in a law module (listed in that module's
``LAWS`` tuple) plus its tests.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from saq_controller.laws import clipped, hooks, lqr, thesis
from saq_controller.laws.base import DamperCharacteristic, Gain, Law, LawError
from saq_controller.laws.kinds import LawKind

__all__ = ["LAWS", "law_class", "make_law", "gain_table", "table_dampers", "LawChoice", "describe_laws",
           "format_laws", "register_law", "unregister_law", "default_gains", "gains_text"]

#: The registry itself; read it through ``LAWS`` (read-only), change it only through
#: ``register_law`` / ``unregister_law``.
_REGISTERED: dict[str, type[Law]] = {cls.name: cls for cls in (*thesis.LAWS, *hooks.LAWS, *clipped.LAWS, *lqr.LAWS)}
LAWS: Mapping[str, type[Law]] = MappingProxyType(_REGISTERED)
_BUILT_IN = frozenset(_REGISTERED)


def register_law(cls: type[Law]) -> type[Law]:
    """Add law class ``cls`` to the registry (usable as a class decorator) and return it.

    From then on the CLI's ``--law`` (parsers built afterwards), the controller node's
    parameters, both engines and ``saq laws`` know it.  ``LawError`` naming ``law`` when
    the name is empty or taken, or the class is no ``Law`` of a ``LawKind``."""
    if not (isinstance(cls, type) and issubclass(cls, Law)):
        raise LawError(f"law: {cls!r} is not a subclass of saq_controller.laws.Law")
    if not cls.name or cls.name in _REGISTERED:
        raise LawError(f"law: the name {cls.name!r} is {'taken' if cls.name else 'empty'}")
    if not isinstance(cls.kind, LawKind):
        raise LawError(f"law: {cls.name}'s kind {cls.kind!r} is not a saq_controller.laws.kinds.LawKind")
    _REGISTERED[cls.name] = cls
    return cls


def unregister_law(name: str) -> None:
    """Take law ``name`` out of the registry again; SAQ's own laws stay (``LawError``)."""
    if name in _BUILT_IN:
        raise LawError(f"law: {name} is one of SAQ's own laws and stays registered")
    if _REGISTERED.pop(name, None) is None:
        raise LawError(f"law: {name!r} is not registered")


def law_class(name: str) -> type[Law]:
    """The registered class ``name``; ``LawError`` naming ``law`` if unknown."""
    try:
        return LAWS[name]
    except KeyError:
        raise LawError(f"law: unknown law {name!r} (choose from {', '.join(LAWS)})") from None


def default_gains(name: str) -> tuple[tuple[str, float], ...]:
    """Law ``name``'s gains at their registry defaults, in schema order: the one home of
    the settings the figures, the findings, the demo and the comparisons use (for the
    thesis' laws the Fig. 3.25 / Fig. 4.4 settings, ``saq_controller.laws.thesis``)."""
    return tuple((g.name, float(g.default)) for g in law_class(name).gain_schema)


def gains_text(name: str, gains: tuple[tuple[str, float], ...] | None = None) -> str:
    """``"ζ=0.707 ζ₀=0.16"``: ``gains`` (default: ``default_gains``) by their symbols, as
    labels write them."""
    cls = law_class(name)
    return " ".join(f"{cls.gain(k).symbol}={v!r}" for k, v in (default_gains(name) if gains is None else gains))


def gain_table() -> dict[str, list[tuple[str, Gain]]]:
    """Every gain name in the registry -> the (law, Gain) pairs that use it, in order."""
    out: dict[str, list[tuple[str, Gain]]] = {}
    for cls in LAWS.values():
        for g in cls.gain_schema:
            out.setdefault(g.name, []).append((cls.name, g))
    return out


def table_dampers(name: str, setting: str | None, capacity: float = 1.0) -> dict[str, DamperCharacteristic]:
    """Table A.4 characteristics for law ``name`` with damper ``setting`` at ``capacity``
    (``{}`` when ``setting`` is None or empty): the fields the law's ``table_a4`` names,
    each with its fixed setting or, where that is None, the chosen one."""
    if not setting:
        return {}
    from saq_plant.model.dampers import damper_model

    cls = law_class(name)
    if not cls.table_a4:
        takers = " and ".join(n for n, c in LAWS.items() if c.table_a4)
        raise LawError(f"damper: damper models apply to {takers}, not {name}")
    return {fld: damper_model(fixed or setting, capacity) for fld, fixed in cls.table_a4.items()}


def make_law(
    name: str,
    gains: Mapping[str, float | None] | None = None,
    *,
    omega1_rad_s: float,
    m1_kg: float,
    dampers: Mapping[str, DamperCharacteristic] | None = None,
    car: Any = None,
) -> Law:
    """Build law ``name`` from dimensionless gains (None or missing: the law's default)
    for a car with w1 and m1; ``dampers``: Table A.4 characteristics (``table_dampers``);
    ``car``: the whole ``QuarterCarParams`` (needed by the laws designed on it, LQR)."""
    return law_class(name).build(gains, omega1_rad_s=omega1_rad_s, m1_kg=m1_kg, dampers=dampers, car=car)


@dataclass(frozen=True)
class LawChoice:
    """A law as a user states it: name, dimensionless gains, Table A.4 damper setting.

    The one description both engines build from (``build``) and the graph hands the
    controller node as its ROS parameters (``ros_parameters``), so that the node's
    declared parameters are the values in use."""

    name: str
    gains: tuple[tuple[str, float], ...] = ()
    damper: str = ""
    capacity: float = 1.0

    @classmethod
    def of(cls, name: str, gains: Mapping[str, float | None] | None = None, damper: str | None = None,
           capacity: float = 1.0) -> "LawChoice":
        """Validated: unknown law or gain, or a damper for a law without one, raise ``LawError``."""
        law_cls = law_class(name)
        given = tuple((k, float(v)) for k, v in (gains or {}).items() if v is not None)
        for k, v in given:
            law_cls.gain(k).check(v)
        choice = cls(name, given, damper or "", float(capacity))
        law_cls.check_order(choice.resolved_gains(), dict(given))
        table_dampers(name, choice.damper, choice.capacity)  # LawError for a law without dampers
        return choice

    def resolved_gains(self) -> dict[str, float]:
        """Every gain of the law, defaults filled in."""
        given = dict(self.gains)
        return {g.name: float(given.get(g.name, g.default)) for g in law_class(self.name).gain_schema}

    def build(self, car: Any) -> Law:
        """The law for ``car`` (a ``QuarterCarParams``: w1 and m1 scale the gains)."""
        return make_law(self.name, dict(self.gains), omega1_rad_s=car.omega1_rad_s, m1_kg=car.m1_kg,
                        dampers=table_dampers(self.name, self.damper, self.capacity), car=car)

    def ros_parameters(self) -> dict[str, Any]:
        """The controller node's law parameters for this choice (``saq_controller.node``)."""
        return {"law": self.name, **self.resolved_gains(), "damper": self.damper, "capacity": self.capacity}


def describe_laws() -> list[dict[str, Any]]:
    """``saq laws --json``: every law with its gains, defaults and units."""
    return [cls.describe() for cls in LAWS.values()]


def format_laws() -> str:
    """``saq laws``: a plain-text listing, one block per law."""
    lines: list[str] = []
    for cls in LAWS.values():
        lines.append(f"{cls.name:<10} {cls.title}  [{cls.reference}]")
        cond = (" · ".join(cls.factors) if cls.factors else "none")
        sign = "-" if cls.phi_sign < 0 and cls.factors else ""
        lines.append(f"{'':<10} kind {cls.kind.name}; Φ = {sign}{cond}; signals {', '.join(cls.signals)}")
        for g in cls.gain_schema:
            unit = "" if g.unit == "1" else f" {g.unit}"
            order = f", >= {g.at_least}" if g.at_least else ""
            lines.append(f"{'':<10} {g.flag:<12} {g.symbol} = {g.default:g}{unit} in [{g.low:g}, {g.high:g}]{order}"
                         f" -> {g.field} ({g.si_unit}): {g.help}")
        if cls.table_a4:
            roles = ", ".join(f"{f}={s or 'the --damper setting'}" for f, s in cls.table_a4.items())
            lines.append(f"{'':<10} --damper     Table A.4 models: {roles}")
    return "\n".join(lines) + "\n"
