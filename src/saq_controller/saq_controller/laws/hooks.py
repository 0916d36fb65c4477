"""Laws of the sky-hook / groundhook family beyond the thesis.

Groundhook (the mirror of the sky-hook type 1, damping the unsprung mass against the
ground) and the hybrid sky-hook/groundhook blend (Ahmadian et al.).  Gains are
dimensionless as in the thesis: c = 2 zeta w1 m1.
"""

from __future__ import annotations

from dataclasses import dataclass

from .base import ForceSpec, Gain, Law

__all__ = ["GroundHook", "LAWS"]


@dataclass(frozen=True)
class GroundHook(Law):
    """Groundhook: F_d = -c x2' when -x2'(x1' - x2') > 0, else 0 (continuous).

    The mirror of the sky-hook type 1 (Eq. 2.9): a damper between the unsprung mass and
    the ground, realised by the suspension damper wherever that dissipates, for road
    holding near wheel hop (Valášek, Novák, Šika & Vaculín, "Extended ground-hook --
    new concept of semi-active control of truck's suspension", Vehicle System Dynamics
    27, 1997).  Sign convention of Eq. 2.7: F_d > 0 pushes the unsprung mass up, so
    -c x2' opposes the wheel's motion; F_d vr = -c x2' vr > 0 exactly where Phi > 0.
    Lock-up at vr = 0 is the Filippov sliding of §2.5, as for type 1.
    """

    c_Ns_m: float = 0.0
    name = "groundhook"
    title = "groundhook: force −c·x2' where it dissipates (continuous)"
    reference = "Valášek et al. 1997; the mirror of Eq. 2.9"
    kind = "continuous"
    factors = ("v2", "vr")
    phi_sign = -1.0
    signals = ("v2", "vr")
    gain_schema = (Gain("zeta", "ζ", 0.707, 0.0, 100.0, "groundhook damping ratio, c = 2ζω₁m₁", "c_Ns_m"),)

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"v2": -self.c_Ns_m}) if on else ForceSpec({})


#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = (GroundHook,)
