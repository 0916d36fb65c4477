"""Laws whose force is a demanded force F* clipped to what the damper can give.

A damper with coefficient c in [c_min, c_max] can produce, at relative velocity vr,
exactly the forces between c_min vr and c_max vr (Eq. 2.7's sign: F vr >= 0).  The laws
here ask for a force F* that is linear in the signals and get its projection on that
range,

    F = c_max vr  where F* lies beyond c_max vr,
        c_min vr  where F* lies short of c_min vr (F* vr <= c_min vr^2, F* vr < 0 included),
        F*        in between,

a force that is continuous, piecewise linear in the state and dissipative everywhere.
The two switching factors are f_hi = F* - c_max vr and f_lo = F* - c_min vr (with vr
itself, which orders the range): the ideal engine locates their zeros exactly.

Why the acceleration-driven laws take this form (``add``, ``shadd``).  ADD's rule (Savaresi,
Silani & Bittanti, ASME J. Dyn. Sys. Meas. Control 127(2), 2005) is two-state: c_max
when x1'' vr > 0, else c_min.  But x1'' = -(K1 z + F)/m1 (Eq. 2.7) depends on the
setting chosen, and in the wedge c_min vr < -K1 z < c_max vr (vr > 0; reversed for vr
< 0) neither setting is consistent: under c_max x1'' vr < 0 asks for c_min, under c_min
x1'' vr > 0 asks for c_max.  A real valve has a small lag tau; with it, F is a state,
both settings push F towards -K1 z (where x1'' = 0), and the motion slides on x1'' = 0
-- the Filippov solution, the limit tau -> 0 of infinitely fast switching, with the
equivalent force F = -K1 z.  Outside the wedge exactly one setting is consistent.  So
ADD's Filippov solution is the projection of F* = -K1 z: the damper cancels the spring
wherever it can, x1'' = 0 there.  ``tests/test_law_clipped.py`` checks this against
the two-state rule integrated with a lagging valve (tau -> 0).  A controller that
samples x1'' with the damper in the loop and holds a setting per period toggles every
period in the wedge (x1'' measured under one setting asks for the other): a 50 %
duty, not the Filippov limit -- the chattering that the literature reports for ADD.
The graph therefore commands the equivalent force (a continuously variable valve, or
a two-state valve switched much faster than the control rate).

The mixed sky-hook-ADD (Savaresi & Spelta, ASME JDSMC 129(4), 2007) chooses per instant
between two-state sky-hook (c_max when x1' vr > 0) and ADD (c_max when x1'' vr > 0)
by the sign of x1''^2 - alpha^2 x1'^2.  The same lag argument, case by case (sign of
vr and of x1'), puts the sliding point at the edge of the band |x1''| <= alpha |x1'|
that the sky-hook branch holds: x1'' = -alpha x1', F = -K1 z + alpha m1 x1' -- spring
cancellation plus a sky-hook damper of coefficient alpha m1 -- clipped to the range.
alpha = 0 is ADD.

The power-driven damper (Morselli & Zanasi, Mechatronics 18, 2008) is published as
three cases: c_min or c_max where those keep the sign of the power balance, else the
continuously varied c = -K1 z / vr that neutralises the spring force -- the same
projection of -K1 z, so in an ideal (instant) damper PDD is ADD's Filippov solution.
SAQ keeps both names: ``pdd`` is the continuously variable damper the paper describes,
``add`` the two-state law whose limit it is (their numbers agree; docs/laws.md).

No Table A.4 models (the projection needs a viscous range) and no guide friction (the
rules read x1'', which Eq. 5.3 makes discontinuous) for these laws.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from saq_controller.laws.base import ForceSpec, Gain, Law
from saq_controller.laws.kinds import VARIABLE
from saq_controller.laws.thesis import OnOffType4

__all__ = ["ClippedDemand", "AccelerationDriven", "MixedSkyHookADD", "PowerDriven", "range_gains", "LAWS"]

_ZETA_HIGH = 100.0


#: Type 4's zeta_on / zeta_off (Fig. 4.4): the range every two-state law here defaults to.
_TYPE4_RANGE = (OnOffType4.gain("zeta_on").default, OnOffType4.gain("zeta_off").default)


def range_gains(c_max_default: float = _TYPE4_RANGE[0], c_min_default: float = _TYPE4_RANGE[1]) -> tuple[Gain, Gain]:
    """The damper's range [c_min, c_max] as gains ``zeta`` and ``zeta_min``; the defaults
    are type 4's zeta_on / zeta_off (Fig. 4.4), so the two-state laws compare on one range."""
    return (
        Gain("zeta", "ζ", c_max_default, 0.0, _ZETA_HIGH, "firm (maximum) damping ratio, c_max = 2ζω₁m₁",
             "c_max_Ns_m", at_least="zeta_min"),
        Gain("zeta_min", "ζ_min", c_min_default, 0.0, _ZETA_HIGH, "soft (minimum) damping ratio, c_min = 2ζ_min ω₁m₁",
             "c_min_Ns_m"),
    )


@dataclass(frozen=True)
class ClippedDemand(Law):
    """F* (``demand_terms``) projected on [c_min vr, c_max vr]; see the module docstring."""

    c_max_Ns_m: float = 0.0
    c_min_Ns_m: float = 0.0
    kind = VARIABLE
    factors = ("f_hi", "f_lo", "vr")
    needs_frictionless: ClassVar[bool] = True

    def demand_terms(self) -> Mapping[str, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def derived(self) -> dict[str, Any]:
        """The demanded force F* (N) as coefficients on its signals (SI units)."""
        return {"demand_N": {k: float(v) for k, v in self.demand_terms().items()}}

    def factor_terms(self, name: str) -> Mapping[str, float]:
        if name == "vr":
            return {"vr": 1.0}
        c = self.c_max_Ns_m if name == "f_hi" else self.c_min_Ns_m
        terms = dict(self.demand_terms())
        terms["vr"] = terms.get("vr", 0.0) - c
        return terms

    def stage_name(self, signs: tuple[int, ...]) -> str:
        """``firm`` (c_max vr), ``soft`` (c_min vr) or ``demand`` (F* delivered: for the
        acceleration-driven laws, the Filippov sliding stage) for factor ``signs``."""
        s_hi, s_lo, s_r = signs
        if s_r >= 0:  # range [c_min vr, c_max vr]; at vr = 0 every stage gives 0
            return "firm" if s_hi > 0 else ("soft" if s_lo < 0 else "demand")
        return "firm" if s_hi < 0 else ("soft" if s_lo > 0 else "demand")  # [c_max vr, c_min vr]

    def stage_spec(self, signs: tuple[int, ...]) -> ForceSpec:
        stage = self.stage_name(signs)
        if stage == "demand":
            return ForceSpec(dict(self.demand_terms()))
        return ForceSpec({"vr": self.c_max_Ns_m if stage == "firm" else self.c_min_Ns_m})

    def force_spec(self, on: bool) -> ForceSpec:
        """"On": the demanded force F*, unclipped (the active reference of Figs. 3.3-3.5)."""
        return ForceSpec(dict(self.demand_terms())) if on else ForceSpec({"vr": self.c_min_Ns_m})


@dataclass(frozen=True)
class AccelerationDriven(ClippedDemand):
    """ADD: c_max where x1'' vr > 0, else c_min; its Filippov solution F = clip(-K1 z)."""

    k1_N_m: float = 0.0
    name = "add"
    title = "ADD: c_max where x1''·vr > 0, else c_min (Filippov: x1'' = 0 where the range allows)"
    reference = "Savaresi, Silani & Bittanti 2005 (ASME JDSMC 127(2))"
    signals = ("z", "vr")
    gain_schema = range_gains()

    def demand_terms(self) -> Mapping[str, float]:
        return {"z": -self.k1_N_m}

    def finish(self, *, omega1_rad_s: float, m1_kg: float, car: Any = None) -> Law:
        return dataclasses.replace(self, k1_N_m=omega1_rad_s**2 * m1_kg)  # K1 = w1^2 m1


@dataclass(frozen=True)
class MixedSkyHookADD(ClippedDemand):
    """SH-ADD: sky-hook where x1''^2 <= alpha^2 x1'^2, else ADD (two-state); Filippov
    solution F = clip(-K1 z + alpha m1 x1')."""

    k1_N_m: float = 0.0
    m1_kg: float = 0.0
    alpha_rad_s: float = 0.0
    name = "shadd"
    title = "mixed SH-ADD: sky-hook where x1''² ≤ α²x1'², else ADD (two-state)"
    reference = "Savaresi & Spelta 2007 (ASME JDSMC 129(4))"
    signals = ("z", "v1", "vr")
    gain_schema = (
        *range_gains(),
        Gain("crossover", "α", 10.0, 0.0, 1.0e3, "crossover frequency between sky-hook and ADD", "alpha_rad_s",
             scale="as_is", unit="rad/s"),
    )

    def demand_terms(self) -> Mapping[str, float]:
        return {"z": -self.k1_N_m, "v1": self.alpha_rad_s * self.m1_kg}

    def finish(self, *, omega1_rad_s: float, m1_kg: float, car: Any = None) -> Law:
        return dataclasses.replace(self, k1_N_m=omega1_rad_s**2 * m1_kg, m1_kg=m1_kg)


@dataclass(frozen=True)
class PowerDriven(AccelerationDriven):
    """PDD: c_min / c_max where they keep the power balance's sign, else c = -K1 z / vr --
    the same projection of -K1 z as ADD's Filippov solution (module docstring)."""

    name = "pdd"
    title = "PDD: c = −K₁z/vr clipped to [c_min, c_max] (continuously variable)"
    reference = "Morselli & Zanasi 2008 (Mechatronics 18)"


#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = (AccelerationDriven, MixedSkyHookADD, PowerDriven)
