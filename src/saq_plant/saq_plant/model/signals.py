"""The signal table: every quantity a semi-active law may switch on or scale by.

One home for the names the law registry (``saq_controller.laws``), the ideal engine
(``saq_plant.model.engine``) and the controller node (``saq_controller.node``) use.  Each
signal is a linear form of the quarter car's mechanical state (x1, x1', x2, x2') of
Eqs. 2.7-2.8 and the base displacement x3, so the engine can watch its zero crossings
exactly, and its time derivative is the same form applied to (x1', x1'', x2', x2'', x3')
-- what the controller extrapolates to predict a switch inside the control period.

What a controller can measure (§4.2): z and the tire deflection (LVDTs), vr (LVT) and
x1'' (accelerometer).  x1' is the plant's state or the integrated accelerometer
(``v1_source``); x2' = x1' - vr follows from it and the LVT.

Pure Python: no numpy, no ROS.
"""

from __future__ import annotations

from typing import Any

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["Signal", "SIGNALS", "signal_names", "friction_conflict", "friction_refusal", "product_unit", "condition_on"]


@dataclass(frozen=True)
class Signal:
    """A law signal: ``form`` = coefficients on (x1, x1', x2, x2'), ``base`` on x3."""

    name: str
    symbol: str
    unit: str
    description: str
    form: tuple[float, float, float, float]
    base: float = 0.0

    def value(self, x1: float, v1: float, x2: float, v2: float, x3: float = 0.0) -> float:
        """The signal at a mechanical state (and base displacement x3)."""
        a, b, c, d = self.form
        return a * x1 + b * v1 + c * x2 + d * v2 + self.base * x3

    def rate(self, v1: float, a1: float, v2: float, a2: float, v3: float = 0.0) -> float:
        """Its time derivative, from the velocities and accelerations of both masses."""
        return self.value(v1, a1, v2, a2, v3)


SIGNALS: Mapping[str, Signal] = MappingProxyType({
    s.name: s
    for s in (
        Signal("z", "x1 - x2", "m", "suspension deflection (LVDT)", (1.0, 0.0, -1.0, 0.0)),
        Signal("vr", "x1' - x2'", "m/s", "relative velocity (LVT)", (0.0, 1.0, 0.0, -1.0)),
        Signal("v1", "x1'", "m/s", "absolute sprung-mass velocity (state or integrated accelerometer)",
               (0.0, 1.0, 0.0, 0.0)),
        Signal("v2", "x2'", "m/s", "absolute unsprung-mass velocity (x1' - vr)", (0.0, 0.0, 0.0, 1.0)),
        Signal("zt", "x2 - x3", "m", "tire deflection (LVDT)", (0.0, 0.0, 1.0, 0.0), base=-1.0),
    )
})


def signal_names() -> tuple[str, ...]:
    return tuple(SIGNALS)


def friction_conflict(factors: tuple[str, ...]) -> str | None:
    """The factor of Phi whose switching surface is a guide-friction stick surface
    (x1' = 0 or x2' = 0, Eq. 5.2), or None.  The engine cannot resolve two coinciding
    discontinuities on one surface, so such a law cannot run with guide friction."""
    for name in factors:
        if name in ("v1", "v2"):
            return name
    return None


def friction_refusal(law: Any) -> str | None:
    """Why Coulomb guide friction (Eqs. 5.2-5.4) cannot run with ``law``, or None: the one
    rule (and wording) that the engine and every command apply.  A law whose rule reads
    x1'' (``needs_frictionless``: friction makes it discontinuous) or whose switching
    surface is a stick surface (``friction_conflict``) is refused."""
    if getattr(law, "needs_frictionless", False):
        return (f"Coulomb guide friction is not supported with law {law.name!r} "
                "(its rule reads x1'', which guide friction makes discontinuous)")
    clash = friction_conflict(tuple(law.factors))
    if clash is not None:
        return (f"Coulomb guide friction is not supported with law {law.name!r} "
                f"(its switching surface {SIGNALS[clash].symbol} = 0 coincides with the friction surface)")
    return None


_SUPERSCRIPT = {1: "", 2: "²", 3: "³", 4: "⁴"}


def product_unit(names: tuple[str, ...]) -> str:
    """The unit of a product of signals, e.g. the condition function Phi of Table 2.1:
    ("v1", "vr") -> "m²/s²", ("z", "vr") -> "m²/s"."""
    metres = seconds = 0
    for name in names:
        num, _, den = SIGNALS[name].unit.partition("/")
        metres += num == "m"
        seconds += den == "s"
    if not metres:
        return "1" if not seconds else f"1/s{_SUPERSCRIPT[seconds]}"
    out = f"m{_SUPERSCRIPT[metres]}"
    return out + (f"/s{_SUPERSCRIPT[seconds]}" if seconds else "")


def condition_on(phi_sign: float, factors: Sequence[float]) -> bool:
    """Table 2.1's rule: the "on" stage where Phi = phi_sign * prod(factors) > 0 (always
    on without factors).  ``factors`` may be signal values or their signs."""
    if not factors:
        return True
    phi = phi_sign
    for f in factors:
        phi *= f
    return phi > 0.0
