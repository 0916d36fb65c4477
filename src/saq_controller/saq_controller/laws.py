"""Semi-active control laws of Table 2.1 (types 1-4) and §3.4.2 (type 2*).

A law is a small frozen object with

* ``factors`` / ``phi_sign``: the condition function Phi = phi_sign * prod(factors),
  each factor one of the measured signals ``z = x1 - x2`` (suspension deflection),
  ``vr = x1' - x2'`` (relative velocity) and ``v1 = x1'`` (absolute sprung velocity);
* ``force_spec(on)``: the damper force in the "on" (Phi > 0) and "off" (Phi < 0) stage,
  as a linear combination of signals plus, optionally, a damper characteristic of the
  relative velocity (for the bilinear firm/soft dampers of Table A.4);
* ``kind``: ``"continuous"`` (types 1 and 3: a servo valve produces a demanded force,
  so holding the masses together at vr = 0 -- lock-up, Eq. 2.16 -- is physical) or
  ``"on-off"`` (types 2, 2*, 4: an orifice switched between two settings).

Adding a law is one new class and one entry in ``LAWS``.  Every law here only
dissipates: F_d * vr >= 0 whenever F_d != 0 (tests check it on trajectories).

Sign convention (Eq. 2.7): F_d > 0 pulls the sprung mass down and the unsprung mass up.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

__all__ = [
    "SIGNALS",
    "ForceSpec",
    "Law",
    "Passive",
    "SkyHookType1",
    "OnOffType2",
    "OnOffType2Star",
    "SpringCancelType3",
    "OnOffType4",
    "LAWS",
    "make_law",
    "LawError",
]

#: Signals a law may use -- what the rig measures (§4.2): LVDT, LVT, integrated accelerometer.
SIGNALS = ("z", "vr", "v1")


class LawError(ValueError):
    """Bad law name or gain; the message names the parameter."""


class DamperCharacteristic(Protocol):
    """A force-velocity law F(vr); see ``saq_plant.dampers``."""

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


def _check_gain(name: str, value: float, *, upper: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LawError(f"{name} must be a finite number (got {value!r})")
    if value < 0.0:
        raise LawError(f"{name} must be >= 0 (got {value!r})")
    if upper is not None and value > upper:
        raise LawError(f"{name} must be <= {upper} (got {value!r})")
    return float(value)


class Law:
    """Base class: subclasses set ``name``, ``kind``, ``factors``, ``phi_sign``."""

    name: str = ""
    kind: str = "on-off"
    factors: tuple[str, ...] = ()
    phi_sign: float = 1.0

    def force_spec(self, on: bool) -> ForceSpec:  # pragma: no cover - abstract
        raise NotImplementedError

    def reference_force_spec(self) -> ForceSpec:
        """The active reference force F_d* of Figs. 3.3-3.5 (the "on" force, unclipped)."""
        return self.force_spec(True)

    def condition(self, signals: Mapping[str, float]) -> float:
        """Condition function Phi of Table 2.1."""
        phi = self.phi_sign
        for f in self.factors:
            phi *= signals[f]
        return phi

    def is_on(self, signals: Mapping[str, float]) -> bool:
        return not self.factors or self.condition(signals) > 0.0

    def force(self, signals: Mapping[str, float]) -> float:
        """F_d for measured ``signals`` (dict with keys of ``SIGNALS``)."""
        return self.force_spec(self.is_on(signals)).evaluate(signals)

    def gains(self) -> dict[str, Any]:
        return {}

    def command(self, signals: Mapping[str, float]) -> tuple[str, float, Any]:
        """What a controller sends the damper: ``(kind, value, damper)``.

        * continuous laws (types 1, 3): ``("force", F_d*, None)`` -- the *demanded* force
          in every stage.  The semi-active valve itself delivers it only while
          F_d* (x1' - x2') > 0, which is exactly Phi > 0 for these laws, and holds the
          masses at x1' - x2' = 0 (lock-up).  Sending 0 in the "off" stage instead would
          release every lock-up as soon as round-off flips the sign of Phi at vr = 0.
        * on-off laws: ``("viscous", c, None)`` or ``("setting", 0.0, damper)``.
        """
        if self.kind == "continuous":
            return "force", self.reference_force_spec().evaluate(signals), None
        spec = self.force_spec(self.is_on(signals))
        if spec.damper is not None:
            return "setting", 0.0, spec.damper
        return "viscous", float(spec.linear.get("vr", 0.0)), None


@dataclass(frozen=True)
class Passive(Law):
    """Passive viscous (or bilinear) damper: F_d = c vr, no switching (Fig. 3.1)."""

    c_Ns_m: float = 0.0
    damper: DamperCharacteristic | None = None
    name: str = "passive"
    kind: str = "passive"

    def force_spec(self, on: bool) -> ForceSpec:
        if self.damper is not None:
            return ForceSpec({}, self.damper)
        return ForceSpec({"vr": self.c_Ns_m})

    def gains(self) -> dict[str, Any]:
        return {"c_Ns_m": self.c_Ns_m}


@dataclass(frozen=True)
class SkyHookType1(Law):
    """Type 1, Eq. 2.9: F_d = c x1' when x1'(x1' - x2') > 0, else 0 (continuous)."""

    c_Ns_m: float = 0.0
    name: str = "type1"
    kind: str = "continuous"
    factors: tuple[str, ...] = ("v1", "vr")

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"v1": self.c_Ns_m}) if on else ForceSpec({})

    def gains(self) -> dict[str, Any]:
        return {"c_Ns_m": self.c_Ns_m}


@dataclass(frozen=True)
class OnOffType2(Law):
    """Type 2, Eq. 2.10: F_d = c (x1' - x2') when x1'(x1' - x2') > 0, else 0."""

    c_Ns_m: float = 0.0
    name: str = "type2"
    factors: tuple[str, ...] = ("v1", "vr")

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"vr": self.c_Ns_m}) if on else ForceSpec({})

    def gains(self) -> dict[str, Any]:
        return {"c_Ns_m": self.c_Ns_m}


@dataclass(frozen=True)
class OnOffType2Star(Law):
    """Type 2*, §3.4.2: type 2 with a passive c0 in parallel (Fig. 3.9)."""

    c_Ns_m: float = 0.0
    c0_Ns_m: float = 0.0
    name: str = "type2star"
    factors: tuple[str, ...] = ("v1", "vr")

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"vr": (self.c_Ns_m + self.c0_Ns_m) if on else self.c0_Ns_m})

    def gains(self) -> dict[str, Any]:
        return {"c_Ns_m": self.c_Ns_m, "c0_Ns_m": self.c0_Ns_m}


@dataclass(frozen=True)
class SpringCancelType3(Law):
    """Type 3, Eq. 2.11: F_d = -alpha K1 (x1 - x2) when -(x1-x2)(x1'-x2') > 0, else 0."""

    alpha_k1_N_m: float = 0.0
    name: str = "type3"
    kind: str = "continuous"
    factors: tuple[str, ...] = ("z", "vr")
    phi_sign: float = -1.0

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"z": -self.alpha_k1_N_m}) if on else ForceSpec({})

    def gains(self) -> dict[str, Any]:
        return {"alpha_k1_N_m": self.alpha_k1_N_m}


@dataclass(frozen=True)
class OnOffType4(Law):
    """Type 4, Eq. 2.12: c_on (x1'-x2') when -(x1-x2)(x1'-x2') > 0, else c_off (x1'-x2').

    With damper models (Chapter 4) "on" is the firm and "off" the soft setting.
    """

    c_on_Ns_m: float = 0.0
    c_off_Ns_m: float = 0.0
    damper_on: DamperCharacteristic | None = None
    damper_off: DamperCharacteristic | None = None
    name: str = "type4"
    factors: tuple[str, ...] = ("z", "vr")
    phi_sign: float = -1.0

    def force_spec(self, on: bool) -> ForceSpec:
        damper = self.damper_on if on else self.damper_off
        if damper is not None:
            return ForceSpec({}, damper)
        return ForceSpec({"vr": self.c_on_Ns_m if on else self.c_off_Ns_m})

    def gains(self) -> dict[str, Any]:
        return {"c_on_Ns_m": self.c_on_Ns_m, "c_off_Ns_m": self.c_off_Ns_m}


@dataclass(frozen=True)
class LawSettings:
    """Dimensionless gains as the thesis states them (ζ = c / (2 w1 m1))."""

    zeta: float | None = None
    zeta0: float | None = None
    alpha: float | None = None
    zeta_on: float | None = None
    zeta_off: float | None = None
    damper_on: DamperCharacteristic | None = None
    damper_off: DamperCharacteristic | None = None


def _zeta(settings: LawSettings, name: str, default: float) -> float:
    value = getattr(settings, name)
    return _check_gain(name, default if value is None else value)


def _build_passive(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    if s.damper_on is not None:
        return Passive(damper=s.damper_on)
    return Passive(c_Ns_m=c_of(_zeta(s, "zeta", 0.25)))


def _build_type1(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    return SkyHookType1(c_Ns_m=c_of(_zeta(s, "zeta", 0.707)))


def _build_type2(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    return OnOffType2(c_Ns_m=c_of(_zeta(s, "zeta", 0.707)))


def _build_type2star(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    return OnOffType2Star(c_Ns_m=c_of(_zeta(s, "zeta", 0.707)), c0_Ns_m=c_of(_zeta(s, "zeta0", 0.16)))


def _build_type3(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    return SpringCancelType3(alpha_k1_N_m=_zeta(s, "alpha", 1.0) * k1)


def _build_type4(s: LawSettings, c_of: Callable[[float], float], k1: float) -> Law:
    if s.damper_on is not None or s.damper_off is not None:
        if s.damper_on is None or s.damper_off is None:
            raise LawError("damper: type4 with damper models needs both the on and the off setting")
        return OnOffType4(damper_on=s.damper_on, damper_off=s.damper_off)
    return OnOffType4(c_on_Ns_m=c_of(_zeta(s, "zeta_on", 0.707)), c_off_Ns_m=c_of(_zeta(s, "zeta_off", 0.05)))


#: Law registry: name -> builder(settings, c_from_zeta, K1).
LAWS: Mapping[str, Callable[[LawSettings, Callable[[float], float], float], Law]] = MappingProxyType(
    {
        "passive": _build_passive,
        "type1": _build_type1,
        "type2": _build_type2,
        "type2star": _build_type2star,
        "type3": _build_type3,
        "type4": _build_type4,
    }
)

#: Defaults used when a gain is not given: the Fig. 3.25 / Fig. 4.4 settings.
DEFAULT_GAINS: Mapping[str, Mapping[str, float]] = MappingProxyType(
    {
        "passive": {"zeta": 0.25},
        "type1": {"zeta": 0.707},
        "type2": {"zeta": 0.707},
        "type2star": {"zeta": 0.707, "zeta0": 0.16},
        "type3": {"alpha": 1.0},
        "type4": {"zeta_on": 0.707, "zeta_off": 0.05},
    }
)


def make_law(
    name: str,
    settings: LawSettings,
    *,
    omega1_rad_s: float,
    m1_kg: float,
) -> Law:
    """Build law ``name`` from dimensionless gains for a car with w1 and m1."""
    try:
        builder = LAWS[name]
    except KeyError:
        raise LawError(f"law: unknown law {name!r} (choose from {', '.join(LAWS)})") from None

    def c_of(zeta: float) -> float:
        return 2.0 * zeta * omega1_rad_s * m1_kg

    return builder(settings, c_of, omega1_rad_s**2 * m1_kg)
