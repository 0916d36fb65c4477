"""Quarter-car parameters and the thesis' named parameter sets.

The model is the 2-DOF quarter car of Rengarajan (1991), Eqs. 2.7-2.8::

    x1'' + w1^2 (x1 - x2) + F_d / m1 = 0
    x2'' + w2^2 (x2 - x3) - F_d / m2 + (K1 / m2) (x2 - x1) = 0

with w1^2 = K1/m1 and w2^2 = K2/m2.  ``x3`` is the base (road/shaker) displacement,
``F_d`` the damper force, positive when it pulls the sprung mass down (it opposes
extension ``x1' - x2' > 0`` for a passive damper).

Presets:

* ``chalasani`` -- Table 3.1 (after Chalasani [6,7]): 240 kg, 36 kg, 16 000 N/m, 160 000 N/m.
* ``rig`` -- Table 4.1, the laboratory rig: 106 kg, 13.5 kg, 6842 N/m, 28 643 N/m.
  The 8.6 N linear-guide dry friction of Eq. 5.1 is an option (``friction_N``).
* ``vehicle`` -- §4.5, a typical road vehicle: 264 kg, 44 kg, 24 500 N/m, 175 000 N/m.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any
from saq_plant.shared.errors import ParameterError

__all__ = [
    "QuarterCarParams",
    "PRESETS",
    "DEFAULT_PRESET",
    "HardwareProfile",
    "hardware_profile",
    "switch_timing_for",
    "SWITCH_TIMINGS",
    "V1_SOURCES",
    "RIG_GUIDE_FRICTION_N",
    "ParameterError",
    "preset",
    "load_params_yaml",
]

#: Total linear-guide dry friction measured on the rig, Eq. 5.1 (N).
RIG_GUIDE_FRICTION_N = 8.6
#: Width of the viscous band of the regularised friction law, Eq. 5.1 (m/s).
FRICTION_EPS_M_S = 0.001


@dataclass(frozen=True)
class QuarterCarParams:
    """Masses and stiffnesses of the quarter car (SI units), Eqs. 2.7-2.8.

    ``friction_N`` is the total guide friction F_f of Eqs. 5.1-5.4; Eqs. 5.3-5.4
    put half of it on each mass, against that mass's absolute velocity.
    """

    m1_kg: float
    m2_kg: float
    k1_N_m: float
    k2_N_m: float
    friction_N: float = 0.0
    name: str = "custom"

    def __post_init__(self) -> None:
        for field in ("m1_kg", "m2_kg", "k1_N_m", "k2_N_m"):
            value = getattr(self, field)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
                raise ParameterError(f"{field}: must be a finite number > 0 (got {value!r})")
        if not math.isfinite(self.friction_N) or self.friction_N < 0.0:
            raise ParameterError(f"friction_N: must be a finite number >= 0 (got {self.friction_N!r})")

    @property
    def omega1_rad_s(self) -> float:
        """Sprung-mass frequency w1 = sqrt(K1/m1) of Eq. 2.7 (rad/s)."""
        return math.sqrt(self.k1_N_m / self.m1_kg)

    @property
    def omega2_rad_s(self) -> float:
        """Unsprung-mass frequency w2 = sqrt(K2/m2) of Eq. 2.8 (rad/s)."""
        return math.sqrt(self.k2_N_m / self.m2_kg)

    def natural_frequencies_rad_s(self) -> tuple[float, float]:
        """Undamped natural frequencies of the coupled 2-DOF system (rad/s), low first."""
        m1, m2, k1, k2 = self.m1_kg, self.m2_kg, self.k1_N_m, self.k2_N_m
        # det(K - w^2 M) = 0 with K = [[k1, -k1], [-k1, k1 + k2]], M = diag(m1, m2).
        a = m1 * m2
        b = -(k1 * m2 + (k1 + k2) * m1)
        c = k1 * k2
        disc = math.sqrt(b * b - 4.0 * a * c)
        lo = (-b - disc) / (2.0 * a)
        hi = (-b + disc) / (2.0 * a)
        return math.sqrt(lo), math.sqrt(hi)

    def c_from_zeta(self, zeta: float) -> float:
        """Viscous coefficient c = 2 zeta w1 m1 (N s/m), as in Eqs. 2.9-2.12."""
        return 2.0 * zeta * self.omega1_rad_s * self.m1_kg

    def with_friction(self, friction_N: float) -> "QuarterCarParams":
        return replace(self, friction_N=friction_N)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


PRESETS: Mapping[str, QuarterCarParams] = MappingProxyType(
    {
        "chalasani": QuarterCarParams(240.0, 36.0, 16000.0, 160000.0, name="chalasani"),
        "rig": QuarterCarParams(106.0, 13.5, 6842.0, 28643.0, name="rig"),
        "vehicle": QuarterCarParams(264.0, 44.0, 24500.0, 175000.0, name="vehicle"),
    }
)
#: The car every command and node uses when none is named: Table 3.1's (Chalasani).
DEFAULT_PRESET = "chalasani"


#: How the controller times an on-off switch: inside the control period at the predicted
#: zero of Phi, or at samples only (zero-order hold); see ``saq_controller.node``.
SWITCH_TIMINGS = ("predicted", "sampled")
#: Where the controller's x1' comes from: the plant's state or the integrated accelerometer.
V1_SOURCES = ("state", "accelerometer")


def switch_timing_for(switch_time_s: float) -> str:
    """The default switch timing for a damper that needs ``switch_time_s`` per switch: a
    shutter with a switching time cannot act inside a control period (``sampled``); an
    instant actuator switches at the predicted instant (``predicted``)."""
    return "sampled" if switch_time_s > 0.0 else "predicted"


@dataclass(frozen=True)
class HardwareProfile:
    """What a preset's hardware implies for the node graph's defaults.

    ``switch_time_s``: damper switching time (the rig's Nissan 300ZX damper needs 180 ms,
    §4.2); ``v1_source``: the rig had an accelerometer and no velocity sensor (§4.2), so
    its controller integrates x1''; ``guide_friction_N``: the rig's measured guide
    friction (Eq. 5.1), offered as ``--friction`` but not on by default.
    """

    switch_time_s: float = 0.0
    v1_source: str = "state"
    guide_friction_N: float = 0.0

    @property
    def switch_timing(self) -> str:
        return switch_timing_for(self.switch_time_s)


HARDWARE: Mapping[str, HardwareProfile] = MappingProxyType(
    {"rig": HardwareProfile(switch_time_s=0.18, v1_source="accelerometer", guide_friction_N=RIG_GUIDE_FRICTION_N)}
)


def hardware_profile(name: str) -> HardwareProfile:
    """The hardware of parameter set ``name`` (an ideal instant actuator and the plant's
    x1' for every set but ``rig``)."""
    return HARDWARE.get(name, HardwareProfile())


def preset(name: str) -> QuarterCarParams:
    """The named parameter set; ``ParameterError`` naming ``preset`` if unknown."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"preset: unknown preset {name!r} (choose from {', '.join(sorted(PRESETS))})"
        ) from None


_YAML_KEYS = {"m1_kg", "m2_kg", "k1_N_m", "k2_N_m", "friction_N", "preset", "name"}


def load_params_yaml(path: str | Path) -> QuarterCarParams:
    """Read parameters from a YAML mapping.

    Keys: ``m1_kg``, ``m2_kg``, ``k1_N_m``, ``k2_N_m``, ``friction_N`` and optionally
    ``preset`` (a base set whose values the other keys override).  Errors name the file
    and the offending key.
    """
    import yaml  # deferred: only custom-parameter runs pay for it

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"params: cannot read {p}: {exc.strerror or exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ParameterError(f"params: {p} is not valid YAML{where}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"params: {p} must hold a mapping of parameter names to values")
    unknown = set(data) - _YAML_KEYS
    if unknown:
        raise ParameterError(
            f"params: {p}: unknown key {sorted(unknown)[0]!r} (allowed: {', '.join(sorted(_YAML_KEYS))})"
        )
    base = preset(str(data["preset"])) if "preset" in data else None
    values: dict[str, Any] = asdict(base) if base is not None else {"name": p.stem}
    for key in ("m1_kg", "m2_kg", "k1_N_m", "k2_N_m", "friction_N"):
        if key in data:
            value = data[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{key} must be a number (got {value!r} in {p})")
            values[key] = float(value)
    missing = [k for k in ("m1_kg", "m2_kg", "k1_N_m", "k2_N_m") if k not in values]
    if missing:
        raise ParameterError(f"{missing[0]}: missing in {p}")
    if "name" in data:
        values["name"] = str(data["name"])
    return QuarterCarParams(**values)
