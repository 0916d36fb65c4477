"""The laws of the thesis: passive, types 1-4 of Table 2.1 and type 2* of §3.4.2.

Defaults are the Fig. 3.25 / Fig. 4.4 settings (zeta = 0.25 passive; 0.707 for types 1,
2 and 2*; zeta0 = 0.16; alpha = 1; zeta_on = 0.707 and zeta_off = 0.05).  Gains are
dimensionless as the thesis gives them: c = 2 zeta w1 m1, alpha scales K1 = w1^2 m1.
"""

from __future__ import annotations

from dataclasses import dataclass

from saq_controller.laws.base import DamperCharacteristic, ForceSpec, Gain, Law
from saq_controller.laws.kinds import CONTINUOUS, PASSIVE

__all__ = ["Passive", "SkyHookType1", "OnOffType2", "OnOffType2Star", "SpringCancelType3", "OnOffType4", "LAWS"]

_ZETA_HIGH = 100.0


def _zeta(default: float, help: str, field: str = "c_Ns_m", name: str = "zeta", symbol: str = "ζ",
          at_least: str = "") -> Gain:
    return Gain(name, symbol, default, 0.0, _ZETA_HIGH, help, field, at_least=at_least)


@dataclass(frozen=True)
class Passive(Law):
    """Passive viscous (or bilinear Table A.4) damper: F_d = c vr, no switching (Fig. 3.1)."""

    c_Ns_m: float = 0.0
    damper: DamperCharacteristic | None = None
    name = "passive"
    title = "passive damper F_d = c·vr"
    reference = "Fig. 3.1; Table A.4 with --damper"
    kind = PASSIVE
    gain_schema = (_zeta(0.25, "damping ratio, c = 2ζω₁m₁"),)
    table_a4 = {"damper": None}

    def force_spec(self, on: bool) -> ForceSpec:
        if self.damper is not None:
            return ForceSpec({}, self.damper)
        return ForceSpec({"vr": self.c_Ns_m})


@dataclass(frozen=True)
class SkyHookType1(Law):
    """Type 1, Eq. 2.9: F_d = c x1' when x1'(x1' - x2') > 0, else 0 (continuous)."""

    c_Ns_m: float = 0.0
    name = "type1"
    title = "SA type 1: sky-hook force c·x1' where it dissipates (continuous)"
    reference = "Eq. 2.9 (Karnopp & Crosby)"
    kind = CONTINUOUS
    factors = ("v1", "vr")
    signals = ("v1", "vr")
    gain_schema = (_zeta(0.707, "sky-hook damping ratio, c = 2ζω₁m₁"),)

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"v1": self.c_Ns_m}) if on else ForceSpec({})


@dataclass(frozen=True)
class OnOffType2(Law):
    """Type 2, Eq. 2.10: F_d = c (x1' - x2') when x1'(x1' - x2') > 0, else 0."""

    c_Ns_m: float = 0.0
    name = "type2"
    title = "SA type 2: on-off sky-hook, c·vr or 0"
    reference = "Eq. 2.10"
    factors = ("v1", "vr")
    signals = ("v1", "vr")
    gain_schema = (_zeta(0.707, "'on' damping ratio, c = 2ζω₁m₁"),)

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"vr": self.c_Ns_m}) if on else ForceSpec({})


@dataclass(frozen=True)
class OnOffType2Star(Law):
    """Type 2*, §3.4.2: type 2 with a passive c0 in parallel (Fig. 3.9)."""

    c_Ns_m: float = 0.0
    c0_Ns_m: float = 0.0
    name = "type2star"
    title = "SA type 2*: type 2 with a parallel passive ζ₀"
    reference = "§3.4.2, Eq. 2.10 with ζ₀ (Fig. 3.9)"
    factors = ("v1", "vr")
    signals = ("v1", "vr")
    gain_schema = (
        _zeta(0.707, "'on' damping ratio added to ζ₀"),
        _zeta(0.16, "parallel passive damping ratio (always on)", field="c0_Ns_m", name="zeta0", symbol="ζ₀"),
    )

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"vr": (self.c_Ns_m + self.c0_Ns_m) if on else self.c0_Ns_m})


@dataclass(frozen=True)
class SpringCancelType3(Law):
    """Type 3, Eq. 2.11: F_d = -alpha K1 (x1 - x2) when -(x1-x2)(x1'-x2') > 0, else 0."""

    alpha_k1_N_m: float = 0.0
    name = "type3"
    title = "SA type 3: spring-force cancelling −αK₁z where it dissipates (continuous)"
    reference = "Eq. 2.11"
    kind = CONTINUOUS
    factors = ("z", "vr")
    phi_sign = -1.0
    signals = ("z", "vr")
    gain_schema = (Gain("alpha", "α", 1.0, 0.0, 100.0, "tuning factor: fraction of K₁ cancelled",
                        "alpha_k1_N_m", scale="stiffness"),)

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"z": -self.alpha_k1_N_m}) if on else ForceSpec({})


@dataclass(frozen=True)
class OnOffType4(Law):
    """Type 4, Eq. 2.12: c_on (x1'-x2') when -(x1-x2)(x1'-x2') > 0, else c_off (x1'-x2').

    With damper models (Chapter 4) "on" is the firm and "off" the soft setting.
    """

    c_on_Ns_m: float = 0.0
    c_off_Ns_m: float = 0.0
    damper_on: DamperCharacteristic | None = None
    damper_off: DamperCharacteristic | None = None
    name = "type4"
    title = "SA type 4: ζ_on where −z·vr > 0, else ζ_off"
    reference = "Eq. 2.12; Table A.4 firm/soft with --damper"
    factors = ("z", "vr")
    phi_sign = -1.0
    signals = ("z", "vr")
    gain_schema = (
        _zeta(0.707, "'on' damping ratio", field="c_on_Ns_m", name="zeta_on", symbol="ζ_on", at_least="zeta_off"),
        _zeta(0.05, "'off' damping ratio", field="c_off_Ns_m", name="zeta_off", symbol="ζ_off"),
    )
    table_a4 = {"damper_on": "firm", "damper_off": "soft"}

    def force_spec(self, on: bool) -> ForceSpec:
        damper = self.damper_on if on else self.damper_off
        if damper is not None:
            return ForceSpec({}, damper)
        return ForceSpec({"vr": self.c_on_Ns_m if on else self.c_off_Ns_m})


#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = (Passive, SkyHookType1, OnOffType2, OnOffType2Star, SpringCancelType3, OnOffType4)
