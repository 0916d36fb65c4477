"""The measured Nissan 300ZX characteristics (Tables A.1-A.3), Table A.4's bilinear
laws, and the data objects of a fit and its comparison."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from importlib import resources
import numpy as np
from numpy.typing import ArrayLike, NDArray
from saq_plant.model.dampers import NISSAN_300ZX


MODES: tuple[str, ...] = ("firm", "normal", "soft")
STROKES: tuple[str, ...] = ("extension", "compression")
READINGS: tuple[str, ...] = ("as_printed", "swapped")

#: Thesis table for each mode (Tables A.1-A.3) and figure for each mode (A.7-A.9).
TABLE_OF_MODE: dict[str, str] = {"firm": "Table A.1", "normal": "Table A.2", "soft": "Table A.3"}
FIGURE_OF_MODE: dict[str, str] = {"firm": "A7", "normal": "A8", "soft": "A9"}

#: Excitation used for Tables A.1-A.3: 12.7 mm (0.5 in) peak-to-peak.
EXCITATION_P2P_M: float = 0.0127

_DATA_PACKAGE = "saq_plant.data"
_CSV_NAME = "damper_tables_A1_A3.csv"


# --------------------------------------------------------------------------
# data containers
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class MeasuredDamper:
    """One mode of Tables A.1-A.3 (peak force vs piston velocity).

    Attributes:
        mode: "firm" (Table A.1), "normal" (Table A.2) or "soft" (Table A.3).
        f_hz: excitation frequency [Hz].
        v: piston velocity as printed [m/s] (same for both strokes).
        F_ext: peak force on the extension stroke [N] (magnitude).
        F_comp: peak force on the compression stroke [N] (magnitude).
    """

    mode: str
    f_hz: NDArray[np.float64]
    v: NDArray[np.float64]
    F_ext: NDArray[np.float64]
    F_comp: NDArray[np.float64]

    def force(self, stroke: str) -> NDArray[np.float64]:
        """Measured force magnitudes for ``stroke`` ("extension"/"compression")."""
        if stroke == "extension":
            return self.F_ext
        if stroke == "compression":
            return self.F_comp
        raise ValueError(f"unknown stroke {stroke!r}")


@dataclass(frozen=True)
class BilinearLaw:
    """Continuous bilinear force-velocity law through ``(0, F0)``.

    ``F = F0 + c1 v`` for ``v <= v_break``, ``F = F0 + c1 v_break + c2 (v -
    v_break)`` above. Table A.4 laws have ``F0 = 0``.
    """

    v_break: float
    c1: float
    c2: float
    F0: float = 0.0

    def force(self, v: ArrayLike) -> NDArray[np.float64]:
        """Force magnitude [N] at velocity magnitude(s) ``v`` [m/s]."""
        va = np.asarray(v, dtype=float)
        low = self.F0 + self.c1 * va
        high = self.F0 + self.c1 * self.v_break + self.c2 * (va - self.v_break)
        return np.where(va <= self.v_break, low, high)


@dataclass(frozen=True)
class BilinearTable:
    """One mode of Table A.4, stored by the printed section HEADINGS.

    Attributes:
        mode: "soft", "normal" or "firm".
        compression_section: law printed under the "COMPRESSION" heading
            (its coefficient row is labelled "C_e" in the thesis).
        extension_section: law printed under the "EXTENSION" heading
            (its coefficient row is labelled "C_c" in the thesis).
        compression_label, extension_label: the printed coefficient labels.
    """

    mode: str
    compression_section: BilinearLaw
    extension_section: BilinearLaw
    compression_label: str = "C_e"
    extension_label: str = "C_c"

    def law_for(self, stroke: str, reading: str = "as_printed") -> BilinearLaw:
        """Table A.4 law applied to ``stroke`` under ``reading``.

        ``"as_printed"``: the COMPRESSION section is the compression stroke;
        ``"swapped"``: the two sections are exchanged.
        """
        if stroke not in STROKES:
            raise ValueError(f"unknown stroke {stroke!r}")
        if reading == "as_printed":
            return self.compression_section if stroke == "compression" else self.extension_section
        if reading == "swapped":
            return self.extension_section if stroke == "compression" else self.compression_section
        raise ValueError(f"unknown reading {reading!r}")


@dataclass(frozen=True)
class BilinearFit:
    """Least-squares bilinear fit result.

    Attributes:
        law: fitted :class:`BilinearLaw` (``F0 == 0`` if ``through_origin``).
        through_origin: whether F0 was fixed at zero.
        rms: root-mean-square residual [N].
        max_abs: largest absolute residual [N].
        residuals: data minus model [N], in input order.
    """

    law: BilinearLaw
    through_origin: bool
    rms: float
    max_abs: float
    residuals: NDArray[np.float64] = field(repr=False)

    @property
    def c1(self) -> float:
        return self.law.c1

    @property
    def c2(self) -> float:
        return self.law.c2

    @property
    def v_break(self) -> float:
        return self.law.v_break

    @property
    def F0(self) -> float:
        return self.law.F0


@dataclass(frozen=True)
class ParamDiff:
    """Fitted minus Table A.4 value, absolute and in percent of the table value."""

    fitted: float
    table: float

    @property
    def abs_diff(self) -> float:
        return self.fitted - self.table

    @property
    def pct_diff(self) -> float:
        return 100.0 * (self.fitted - self.table) / self.table if self.table != 0 else math.nan


@dataclass(frozen=True)
class StrokeComparison:
    """Comparison for one mode and stroke.

    Attributes:
        mode, stroke: identifiers.
        fit: through-origin least-squares fit, ``vb`` free over the data range
            (same functional form as Table A.4; see the note in
            :func:`fit_bilinear` about the steep first segment).
        fit_offset: fit with a constant offset F0 (seal friction / gas force).
        fit_restricted: through-origin fit with ``vb`` restricted to
            ``ComparisonResult.vb_bounds`` (default: the span of the Table A.4
            break velocities, 0.15-0.235 m/s).
        table_rms: RMS error [N] of the Table A.4 law vs the measured data,
            keyed by reading ("as_printed", "swapped").
        table_max: max |error| [N] of the Table A.4 law, keyed by reading.
        table_rms_offset: RMS [N] of the Table A.4 law after adding the best
            constant offset (= std of its residuals), keyed by reading.
        diffs: {reading: {"c1"|"c2"|"v_break": ParamDiff}} ``fit`` vs table.
        diffs_restricted: same for ``fit_restricted``.
    """

    mode: str
    stroke: str
    fit: BilinearFit
    fit_offset: BilinearFit
    fit_restricted: BilinearFit
    table_rms: dict[str, float]
    table_max: dict[str, float]
    table_rms_offset: dict[str, float]
    diffs: dict[str, dict[str, ParamDiff]]
    diffs_restricted: dict[str, dict[str, ParamDiff]]


@dataclass(frozen=True)
class ComparisonResult:
    """Outcome of :func:`compare_with_table`.

    Attributes:
        rows: {(mode, stroke): StrokeComparison}.
        total_rms: {reading: RMS of the Table A.4 law over all modes and
            strokes pooled [N]}.
        verdict: reading with the smaller ``total_rms``.
        mode_verdict: {mode: reading with the smaller pooled RMS of that mode}.
        total_rms_offset: as ``total_rms`` but each mode/stroke residual
            corrected by its best constant offset (friction-insensitive check).
        verdict_offset: reading with the smaller ``total_rms_offset``.
        vb_bounds: break-velocity range used for ``fit_restricted``.
        measured, table: the inputs (for plotting/reporting).
    """

    rows: dict[tuple[str, str], StrokeComparison]
    total_rms: dict[str, float]
    verdict: str
    mode_verdict: dict[str, str]
    total_rms_offset: dict[str, float]
    verdict_offset: str
    vb_bounds: tuple[float, float]
    measured: dict[str, MeasuredDamper] = field(repr=False)
    table: dict[str, BilinearTable] = field(repr=False)


# --------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------
def _read_text(name: str) -> str:
    return resources.files(_DATA_PACKAGE).joinpath(name).read_text(encoding="utf-8")


def load_measured() -> dict[str, MeasuredDamper]:
    """Load Tables A.1 (firm), A.2 (normal), A.3 (soft) from the package data.

    Returns:
        {mode: MeasuredDamper}, rows in table order (increasing frequency).
    """
    rows: dict[str, list[tuple[float, float, float, float]]] = {}
    reader = csv.DictReader(io.StringIO(_read_text(_CSV_NAME)))
    for r in reader:
        rows.setdefault(r["mode"], []).append(
            (float(r["f_hz"]), float(r["v_m_s"]), float(r["F_ext_N"]), float(r["F_comp_N"]))
        )
    out: dict[str, MeasuredDamper] = {}
    for mode, rr in rows.items():
        a = np.array(rr, dtype=float)
        cols = [np.ascontiguousarray(a[:, k]) for k in range(a.shape[1])]
        for c in cols:
            c.setflags(write=False)
        out[mode] = MeasuredDamper(mode=mode, f_hz=cols[0], v=cols[1], F_ext=cols[2], F_comp=cols[3])
    return out


def load_table_a4() -> dict[str, BilinearTable]:
    """Table A.4 (bilinear coefficients and break velocities) as printed.

    The table's one copy is :data:`saq_plant.model.dampers.NISSAN_300ZX` (the dampers the
    plant simulates), stored there by the section headings: its ``comp_*`` values are
    the COMPRESSION section, its ``ext_*`` values the EXTENSION section.

    Returns:
        {mode: BilinearTable} for "soft", "normal", "firm".
    """
    return {
        mode: BilinearTable(
            mode=mode,
            compression_section=BilinearLaw(d.comp_vb, d.comp_c1, d.comp_c2),
            extension_section=BilinearLaw(d.ext_vb, d.ext_c1, d.ext_c2),
        )
        for mode, d in NISSAN_300ZX.items()
    }
