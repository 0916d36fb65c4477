"""Laws of the sky-hook / groundhook family beyond the thesis.

Groundhook (the mirror of the sky-hook type 1, damping the unsprung mass against the
ground) and the hybrid sky-hook/groundhook blend (Ahmadian et al.).  Gains are
dimensionless as in the thesis: c = 2 zeta w1 m1.
"""

from __future__ import annotations

from dataclasses import dataclass

from saq_controller.laws.base import ForceSpec, Gain, Law
from saq_controller.laws.kinds import CONTINUOUS
from saq_controller.laws.thesis import SkyHookType1

__all__ = ["GroundHook", "Hybrid", "LAWS"]


#: The sky-hook's thesis setting (type 1, Fig. 3.25): the default of its mirror and of the blend.
_SKY_HOOK_ZETA = SkyHookType1.gain("zeta").default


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
    kind = CONTINUOUS
    factors = ("v2", "vr")
    phi_sign = -1.0
    signals = ("v2", "vr")
    gain_schema = (Gain("zeta", "ζ", _SKY_HOOK_ZETA, 0.0, 100.0, "groundhook damping ratio, c = 2ζω₁m₁", "c_Ns_m"),)

    def force_spec(self, on: bool) -> ForceSpec:
        return ForceSpec({"v2": -self.c_Ns_m}) if on else ForceSpec({})


@dataclass(frozen=True)
class Hybrid(Law):
    """Hybrid sky-hook/groundhook: F_d = B F_sky + (1 - B) F_gh, each part clipped by its
    own condition (Ahmadian, Song & Southward, "No-jerk skyhook control methods for
    semiactive suspensions", J. Vib. Acoust. 126, 2004; the hybrid of Ahmadian &
    Pare, 2000): F_sky = c x1' where x1' vr > 0 (type 1, Eq. 2.9), F_gh = -c x2' where
    -x2' vr > 0 (groundhook).  B = 1 is type 1, B = 0 groundhook, with the same c.

    Three factors (x1', x2', vr), four stages (``stage_spec``).  Continuous: at vr = 0 the
    damper locks up while the holding force lies between the forces on the two sides of
    vr = 0, here [-(1 - B) c v, B c v] for the common velocity v > 0 (both signs).  In the
    node graph the controller sends both sides' forces (``Law.side_forces``; the
    FORCE_PAIR command of ``saq_plant.shared.protocol``) whenever both act.
    """

    c_Ns_m: float = 0.0
    blend: float = 0.5
    name = "hybrid"
    title = "hybrid: B·sky-hook + (1−B)·groundhook, each where it dissipates (continuous)"
    reference = "Ahmadian et al. 2004; B = 1: Eq. 2.9, B = 0: groundhook"
    kind = CONTINUOUS
    factors = ("v1", "v2", "vr")
    signals = ("v1", "v2", "vr")
    gain_schema = (
        Gain("zeta", "ζ", _SKY_HOOK_ZETA, 0.0, 100.0, "damping ratio of both parts, c = 2ζω₁m₁", "c_Ns_m"),
        Gain("blend", "B", 0.5, 0.0, 1.0, "share of the sky-hook part (1: type 1, 0: groundhook)", "blend",
             scale="as_is"),
    )
    def stage_spec(self, signs: tuple[int, ...]) -> ForceSpec:
        s1, s2, sr = signs
        linear: dict[str, float] = {}
        if s1 * sr > 0:
            linear["v1"] = self.blend * self.c_Ns_m
        if -s2 * sr > 0:
            linear["v2"] = -(1.0 - self.blend) * self.c_Ns_m
        return ForceSpec(linear)

    def force_spec(self, on: bool) -> ForceSpec:
        """"On": both parts, unclipped -- the active reference force F_d* of Figs. 3.3-3.5."""
        return ForceSpec({"v1": self.blend * self.c_Ns_m, "v2": -(1.0 - self.blend) * self.c_Ns_m}) if on \
            else ForceSpec({})


#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = (GroundHook, Hybrid)
