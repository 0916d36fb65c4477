"""Damper force-velocity characteristics: linear viscous and bilinear asymmetric.

The bilinear characteristics are those of the Nissan 300ZX adjustable rear shock
absorber, Table A.4, used in Chapter 4.  Each stroke has a low-speed coefficient
``c1`` up to a break velocity ``vb`` and a high-speed coefficient ``c2`` beyond it, and
the force is continuous at the break::

    F(v) = c1 v                      for 0 <= v <= vb
    F(v) = c1 vb + c2 (v - vb)       for v > vb

(mirrored for compression with the compression values).  ``v = x1' - x2'`` is the
relative velocity: positive is extension (the sprung mass moves away from the wheel).

Reading of Table A.4: the table prints the coefficient symbol ``C_e`` in the
COMPRESSION section and ``C_c`` in the EXTENSION section.  Tables A.1-A.3 (measured
peak forces) decide which is meant: with the sections taken as headed, the pooled RMS
error of the table's laws against all 66 measured points is 138.5 N, against 181.8 N
with the sections swapped (per mode, firm and soft favour the headings, normal
slightly favours the swap: ``saq damper-fit`` prints the table).  So the section
headings are taken as right and the coefficient symbols as the misprint: SAQ reads the
COMPRESSION section as compression.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["LinearDamper", "BilinearDamper", "NISSAN_300ZX", "damper_model", "Damper"]


@dataclass(frozen=True)
class LinearDamper:
    """Linear viscous damper F = c v (N, with c in N s/m)."""

    c_Ns_m: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.c_Ns_m) or self.c_Ns_m < 0.0:
            raise ValueError(f"c_Ns_m must be >= 0 (got {self.c_Ns_m!r})")

    def breakpoints_m_s(self) -> tuple[float, ...]:
        return ()

    def piece(self, region: int) -> tuple[float, float]:
        """(slope N s/m, intercept N) on velocity region ``region`` (only 0 here)."""
        return self.c_Ns_m, 0.0

    def force(self, v_m_s: float) -> float:
        return self.c_Ns_m * v_m_s

    def scaled(self, factor: float) -> "LinearDamper":
        return LinearDamper(self.c_Ns_m * factor)


@dataclass(frozen=True)
class BilinearDamper:
    """Asymmetric bilinear characteristic of Table A.4 (all values positive, SI)."""

    ext_c1: float
    ext_c2: float
    ext_vb: float
    comp_c1: float
    comp_c2: float
    comp_vb: float
    label: str = ""

    def __post_init__(self) -> None:
        for name in ("ext_c1", "ext_c2", "comp_c1", "comp_c2"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be >= 0 (got {value!r})")
        for name in ("ext_vb", "comp_vb"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be > 0 (got {value!r})")

    def breakpoints_m_s(self) -> tuple[float, ...]:
        """Velocities where the slope changes, ascending: -vb_comp, 0, +vb_ext."""
        return (-self.comp_vb, 0.0, self.ext_vb)

    def piece(self, region: int) -> tuple[float, float]:
        """(slope, intercept) of F = slope v + intercept on region 0..3 (ascending v)."""
        if region == 0:  # fast compression, v < -vb_c
            return self.comp_c2, -(self.comp_c1 - self.comp_c2) * self.comp_vb
        if region == 1:  # slow compression
            return self.comp_c1, 0.0
        if region == 2:  # slow extension
            return self.ext_c1, 0.0
        if region == 3:  # fast extension, v > vb_e
            return self.ext_c2, (self.ext_c1 - self.ext_c2) * self.ext_vb
        raise ValueError(f"region must be 0..3 (got {region})")

    def region_of(self, v_m_s: float) -> int:
        return sum(1 for b in self.breakpoints_m_s() if v_m_s > b)

    def force(self, v_m_s: float) -> float:
        slope, intercept = self.piece(self.region_of(v_m_s))
        return slope * v_m_s + intercept

    def scaled(self, factor: float) -> "BilinearDamper":
        """Capacity scaling of Figs. 4.10-4.21: every force multiplied by ``factor``."""
        return BilinearDamper(
            self.ext_c1 * factor,
            self.ext_c2 * factor,
            self.ext_vb,
            self.comp_c1 * factor,
            self.comp_c2 * factor,
            self.comp_vb,
            label=f"{self.label}@{factor:g}",
        )


Damper = LinearDamper | BilinearDamper

#: Table A.4, read with the section headings as printed (see module docstring): the one
#: copy of the table in SAQ (``saq_sweep.thesis.damper_fit.load_table_a4`` reads it from here).
#:
#: Table A.4 of Rengarajan (1991), Appendix 1: "Experimentally evaluated damping values
#: for Nissan 300ZX Adjustable Rear Shock Absorber [70]", values as printed (velocity
#: m/s, coefficients N s/m).  Per section and mode it gives a break velocity V and the
#: coefficients for V < v_break (``c1``) and V > v_break (``c2``); ``comp_*`` are the
#: COMPRESSION section (coefficient row printed "C_e"), ``ext_*`` the EXTENSION section
#: (printed "C_c").  Printed oddities: firm COMPRESSION low coefficient printed
#: "2500.00" (two decimals, elsewhere one); the break velocities are printed with 2 or 3
#: decimals ("< 0.20", "< 0.15", "< 0.16"); soft EXTENSION has the same coefficient
#: (1666.0) on both sides of its break, i.e. it is linear.
NISSAN_300ZX: Mapping[str, BilinearDamper] = MappingProxyType(
    {
        "soft": BilinearDamper(1666.0, 1666.0, 0.15, 1250.0, 1578.0, 0.235, label="soft"),
        "normal": BilinearDamper(3000.0, 1428.0, 0.18, 2400.0, 1818.0, 0.16, label="normal"),
        "firm": BilinearDamper(3000.0, 1428.0, 0.16, 2500.0, 1107.0, 0.20, label="firm"),
    }
)


def damper_model(setting: str, capacity: float = 1.0) -> BilinearDamper:
    """The Table A.4 characteristic ``setting`` (firm/normal/soft) at ``capacity`` (0-1]."""
    if setting not in NISSAN_300ZX:
        raise ValueError(f"damper: unknown setting {setting!r} (choose firm, normal or soft)")
    if not math.isfinite(capacity) or not 0.0 < capacity <= 1.0:
        raise ValueError(f"capacity must be in (0, 1] (got {capacity!r})")
    model = NISSAN_300ZX[setting]
    return model if capacity == 1.0 else model.scaled(capacity)
