"""LQR laws: the clipped-optimal semi-active damper and the active bound it is judged by.

The design (python-control's ``lqr``) is on the quarter car of Eqs. 2.7-2.8 with state
x = (z, x1', zt, x2') -- suspension deflection z = x1 - x2, sprung velocity, tire
deflection zt = x2 - x3, unsprung velocity -- and input the damper force F (F > 0 pulls
the sprung mass down and the unsprung mass up, Eq. 2.7):

    z'   = x1' - x2'
    x1'' = (-K1 z - F) / m1
    zt'  = x2' - x3'          (x3', the base velocity, is the disturbance)
    x2'' = ( K1 z - K2 zt + F) / m2

minimising J = integral of x1''^2 + rho_z (w1^2 z)^2 + rho_t (K2 zt / m1)^2 + rho_f (F / m1)^2
-- every term an acceleration squared, so the weights rho are dimensionless.  x1''
depends on F, so J has a cross term; ``lqr(A, B, Q, R, N)`` takes it.  Full-state
feedback F* = -K x does not depend on the disturbance's spectrum (the base velocity as
white noise is the classical setting: Hrovat, Automatica 33(10), 1997).

* ``active-lqr``: F = F*, any sign -- an actuator, not dissipative: the bound a
  semi-active law is compared against.
* ``clipped-lqr``: F* where the damper can deliver it, clipped to [c_min, c_max] |vr|
  (Butsuen 1989; Karnopp's clipped-optimal) -- the projection of
  ``saq_controller.laws.clipped``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from saq_controller.laws.base import ForceSpec, Gain, Law, LawError
from saq_controller.laws.kinds import ACTIVE
from saq_controller.laws.clipped import ClippedDemand, range_gains

__all__ = ["lqr_gain", "designed", "design_record", "STATE_SIGNALS", "ClippedLQR", "ActiveLQR", "LAWS"]

_WEIGHTS = (
    Gain("rho_z", "ρ_z", 1.0, 0.0, 1.0e6, "weight on the suspension deflection, as (ω₁² z)²", "rho_z", scale="as_is"),
    Gain("rho_t", "ρ_t", 0.1, 0.0, 1.0e6, "weight on the dynamic tire force, as (K₂ zt / m₁)²", "rho_t",
         scale="as_is"),
    Gain("rho_f", "ρ_f", 0.0, 0.0, 1.0e6, "weight on the damper force, as (F / m₁)²", "rho_f", scale="as_is"),
)

#: The signals of x, in the order of the gain K.
STATE_SIGNALS = ("z", "v1", "zt", "v2")


def lqr_gain(car: Any, rho_z: float, rho_t: float, rho_f: float) -> tuple[float, float, float, float]:
    """K of F* = -K x for ``car`` (a ``QuarterCarParams``), x = (z, x1', zt, x2')."""
    import numpy as np
    import control  # python-control: imported here, only laws designed by LQR pay for it

    m1, m2, k1, k2 = car.m1_kg, car.m2_kg, car.k1_N_m, car.k2_N_m
    A = np.array([[0.0, 1.0, 0.0, -1.0], [-k1 / m1, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [k1 / m2, 0.0, -k2 / m2, 0.0]])
    B = np.array([[0.0], [-1.0 / m1], [0.0], [1.0 / m2]])
    w1sq = k1 / m1
    # Performance outputs y = C x + D F, each an acceleration; J = integral y' W y.
    C = np.array([[-k1 / m1, 0.0, 0.0, 0.0], [w1sq, 0.0, 0.0, 0.0], [0.0, 0.0, k2 / m1, 0.0], [0.0, 0.0, 0.0, 0.0]])
    D = np.array([[-1.0 / m1], [0.0], [0.0], [1.0 / m1]])
    W = np.diag([1.0, rho_z, rho_t, rho_f])
    Q, R, N = C.T @ W @ C, D.T @ W @ D, C.T @ W @ D
    try:
        K, _, _ = control.lqr(A, B, Q, R, N)
    except (ValueError, np.linalg.LinAlgError, control.ControlArgument) as exc:
        raise LawError(f"rho_z: no stabilising LQR design for these weights ({exc})") from None
    return tuple(float(k) for k in np.asarray(K).ravel())  # type: ignore[return-value]


def _demand(k: tuple[float, float, float, float]) -> dict[str, float]:
    return {s: -g for s, g in zip(STATE_SIGNALS, k)}


def designed(law: Any, car: Any) -> Any:
    """``law`` (an LQR law: fields rho_z, rho_t, rho_f, k_gain) with its gain designed on ``car``."""
    if car is None:
        raise LawError(f"law: {law.name} is designed on the whole car; build it with the car's parameters")
    return dataclasses.replace(law, k_gain=lqr_gain(car, law.rho_z, law.rho_t, law.rho_f))


def design_record(k_gain: tuple[float, float, float, float]) -> dict[str, Any]:
    """``run.yaml``'s ``law_derived`` of an LQR law: K and F*'s coefficients."""
    return {"lqr_K": dict(zip(STATE_SIGNALS, k_gain)), "demand_N": _demand(k_gain)}


@dataclass(frozen=True)
class ClippedLQR(ClippedDemand):
    """F* = -K x (LQR) where it dissipates, clipped to [c_min, c_max] |vr|."""

    rho_z: float = 1.0
    rho_t: float = 0.1
    rho_f: float = 0.0
    k_gain: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    name = "clipped-lqr"
    title = "clipped-optimal: LQR force −K·x where it dissipates, clipped to [c_min, c_max]·|vr|"
    reference = "Butsuen 1989; Karnopp clipped-optimal; LQR by python-control"
    signals = ("z", "v1", "zt", "v2", "vr")
    needs_frictionless = False
    gain_schema = (*range_gains(), *_WEIGHTS)

    def demand_terms(self) -> Mapping[str, float]:
        return _demand(self.k_gain)

    def derived(self) -> dict[str, Any]:
        return design_record(self.k_gain)

    def finish(self, *, omega1_rad_s: float, m1_kg: float, car: Any = None) -> Law:
        return designed(self, car)


@dataclass(frozen=True)
class ActiveLQR(Law):
    """F = -K x (LQR), any sign: an active actuator, the bound for the semi-active laws."""

    rho_z: float = 1.0
    rho_t: float = 0.1
    rho_f: float = 0.0
    k_gain: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    name = "active-lqr"
    title = "active LQR force −K·x (an actuator: not dissipative, the bound)"
    reference = "LQR by python-control (Hrovat 1997)"
    kind = ACTIVE
    signals = ("z", "v1", "zt", "v2")
    gain_schema = _WEIGHTS

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec(_demand(self.k_gain))

    def derived(self) -> dict[str, Any]:
        return design_record(self.k_gain)

    def finish(self, *, omega1_rad_s: float, m1_kg: float, car: Any = None) -> Law:
        return designed(self, car)


#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = (ClippedLQR, ActiveLQR)
