"""Bilinear fits of the measured Nissan 300ZX damper characteristics.

Source: Rengarajan (1991), Appendix 1 ("Experimental evaluation of damping
characteristics of the shock absorber") and section 4.2 / Table 4.1 (which
defers the damping values "C" to Appendix 1).

* Tables A.1, A.2, A.3 give, for the firm, normal and soft modes, the peak
  damper force on the extension and compression strokes at 11 excitation
  frequencies (0.1-15 Hz, 12.7 mm peak-to-peak harmonic input) together with
  the piston velocity computed from the input displacement and frequency.
  The measured force "represents the net force realized in the shock absorber
  including the forces due to the seal friction and gas spring" (App. 1).
* Table A.4 gives bilinear damping coefficients with a break velocity, in a
  "COMPRESSION" and an "EXTENSION" section whose coefficient labels (C_e under
  COMPRESSION, C_c under EXTENSION) contradict the headings.
* Figs. A.7-A.9 compare the measured force-velocity relation with the
  manufacturer's curves; :func:`plot_damper_characteristics` redraws them
  from the tabulated data with our fit and the Table A.4 law.

The bilinear law (continuous at the break velocity ``vb``) is::

    F(v) = F0 + c1 * v                        for v <= vb
    F(v) = F0 + c1 * vb + c2 * (v - vb)       for v >  vb

with ``F0 = 0`` for the Table A.4 law and for ``fit_bilinear(...,
through_origin=True)``. Velocities and forces are magnitudes (>= 0) on each
stroke; the sign convention is only applied when plotting.

This module has no ROS dependency (numpy/scipy/matplotlib only).
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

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


# --------------------------------------------------------------------------
# fitting
# --------------------------------------------------------------------------
def _design(v: NDArray[np.float64], vb: float, through_origin: bool) -> NDArray[np.float64]:
    """Columns [F0?, c1, c2] of the bilinear model for fixed ``vb``."""
    low = v <= vb
    col_c1 = np.where(low, v, vb)
    col_c2 = np.where(low, 0.0, v - vb)
    cols = [col_c1, col_c2] if through_origin else [np.ones_like(v), col_c1, col_c2]
    return np.column_stack(cols)


def _solve(v: NDArray[np.float64], F: NDArray[np.float64], vb: float,
           through_origin: bool) -> tuple[NDArray[np.float64], float]:
    A = _design(v, vb, through_origin)
    p, *_ = np.linalg.lstsq(A, F, rcond=None)
    r = F - A @ p
    return p, float(r @ r)


def _line_fit(x: NDArray[np.float64], y: NDArray[np.float64],
              intercept: bool) -> tuple[float, float] | None:
    """(intercept, slope) least squares; None if under-determined."""
    if intercept:
        if x.size < 2 or np.ptp(x) == 0:
            return None
        A = np.column_stack([np.ones_like(x), x])
    else:
        if x.size < 1 or not np.any(x):
            return None
        A = x[:, None]
    p, *_ = np.linalg.lstsq(A, y, rcond=None)
    return (float(p[0]), float(p[1])) if intercept else (0.0, float(p[0]))


def fit_bilinear(v: ArrayLike, F: ArrayLike, *, through_origin: bool = True,
                 vb_bounds: tuple[float, float] | None = None,
                 n_scan: int = 200) -> BilinearFit:
    """Least-squares fit of the continuous bilinear law (see module docstring).

    For a given break velocity ``vb`` the model is linear in (F0,) c1, c2, which
    are obtained by linear least squares. ``vb`` is found globally over the
    data range: the sum of squares is smooth in ``vb`` between consecutive data
    velocities, so in each such interval we (a) take the exact unconstrained
    solution for that partition of the points if its implied break lies inside
    the interval, (b) scan ``n_scan`` points, and (c) refine the best scan point
    with a bounded 1-D search (``scipy.optimize.minimize_scalar``). The best of
    all candidates is returned. Noise-free bilinear data are recovered exactly
    (to rounding) by (a).

    Search range: ``vb`` in [v_(k), v_(n-1)] (sorted, distinct velocities) with
    k = 1 (through origin) or k = 2 (with offset), so that both segments keep
    enough points to be identified; at least one point lies above ``vb``.
    ``vb_bounds`` narrows this range further (intersected with it).

    Note on the measured data: with ``through_origin=True`` and the full range,
    the optimum for Tables A.1-A.3 puts ``vb`` at the first one or two rows
    with a very steep ``c1`` -- the first segment absorbs the ~100-170 N seal
    friction / gas force present at 0.008 m/s. That is the least-squares
    answer, not a damping coefficient; use ``through_origin=False`` or
    ``vb_bounds`` for physically comparable numbers.

    Args:
        v: velocity magnitudes [m/s] (e.g. Tables A.1-A.3 "v").
        F: force magnitudes [N].
        through_origin: if False, also fit a constant offset F0 (seal friction
            and gas spring, which the thesis says are included in the measured
            force).
        n_scan: scan points per inter-data interval.

    Returns:
        :class:`BilinearFit` with the law, RMS and max residual.
    """
    va = np.asarray(v, dtype=float).ravel()
    Fa = np.asarray(F, dtype=float).ravel()
    if va.shape != Fa.shape:
        raise ValueError("v and F must have the same length")
    if np.any(va < 0):
        raise ValueError("velocities must be magnitudes (>= 0)")
    uv = np.unique(va)
    kmin = 1 if through_origin else 2  # points needed at or below vb
    if uv.size < kmin + 1 + 1:
        raise ValueError("not enough distinct velocities for a bilinear fit")
    # interval endpoints: uv[kmin-1] .. uv[-2]
    knots = uv[kmin - 1:-1]
    if vb_bounds is not None:
        lo_b, hi_b = float(min(vb_bounds)), float(max(vb_bounds))
        lo_b, hi_b = max(lo_b, float(knots[0])), min(hi_b, float(knots[-1]))
        if lo_b > hi_b:
            raise ValueError(f"vb_bounds {vb_bounds} do not intersect the data range")
        inner = knots[(knots > lo_b) & (knots < hi_b)]
        knots = np.unique(np.concatenate([[lo_b], inner, [hi_b]]))

    best_vb, best_sse = float(knots[0]), math.inf

    def consider(vb: float) -> None:
        nonlocal best_vb, best_sse
        _, sse = _solve(va, Fa, vb, through_origin)
        if sse < best_sse:
            best_vb, best_sse = float(vb), sse

    for vb in knots:
        consider(float(vb))
    for lo, hi in zip(knots[:-1], knots[1:]):
        if hi <= lo:
            continue
        # (a) exact solution for the partition {v <= lo} / {v >= hi}
        low, high = va <= lo, va > lo
        g1 = _line_fit(va[low], Fa[low], intercept=not through_origin)
        g2 = _line_fit(va[high], Fa[high], intercept=True)
        if g1 is not None and g2 is not None:
            (a1, s1), (a2, s2) = g1, g2
            if s1 != s2:
                vb_star = (a2 - a1) / (s1 - s2)
                if lo <= vb_star <= hi:
                    consider(float(vb_star))
        # (b) scan and (c) refine
        grid = np.linspace(lo, hi, n_scan)
        sses = np.array([_solve(va, Fa, g, through_origin)[1] for g in grid])
        i = int(np.argmin(sses))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        consider(float(grid[i]))
        if b > a:
            res = minimize_scalar(lambda x: _solve(va, Fa, x, through_origin)[1],
                                  bounds=(a, b), method="bounded",
                                  options={"xatol": 1e-12 * max(1.0, hi)})
            consider(float(res.x))

    p, _ = _solve(va, Fa, best_vb, through_origin)
    if through_origin:
        law = BilinearLaw(v_break=best_vb, c1=float(p[0]), c2=float(p[1]))
    else:
        law = BilinearLaw(v_break=best_vb, c1=float(p[1]), c2=float(p[2]), F0=float(p[0]))
    r = Fa - law.force(va)
    return BilinearFit(law=law, through_origin=through_origin,
                       rms=float(np.sqrt(np.mean(r ** 2))),
                       max_abs=float(np.max(np.abs(r))), residuals=r)


def law_errors(law: BilinearLaw, v: ArrayLike, F: ArrayLike) -> tuple[float, float]:
    """(RMS, max |error|) [N] of ``law`` against data ``(v, F)``."""
    r = np.asarray(F, dtype=float) - law.force(v)
    return float(np.sqrt(np.mean(r ** 2))), float(np.max(np.abs(r)))


# --------------------------------------------------------------------------
# comparison with Table A.4
# --------------------------------------------------------------------------
def _diffs(fit: BilinearFit, law: BilinearLaw) -> dict[str, ParamDiff]:
    return {"c1": ParamDiff(fit.c1, law.c1), "c2": ParamDiff(fit.c2, law.c2),
            "v_break": ParamDiff(fit.v_break, law.v_break)}


def compare_with_table(measured: Mapping[str, MeasuredDamper] | None = None,
                       table: Mapping[str, BilinearTable] | None = None, *,
                       vb_bounds: tuple[float, float] | None = None) -> ComparisonResult:
    """Compare Tables A.1-A.3 with fits and with Table A.4 under both readings.

    For each mode and stroke: a through-origin fit, an offset fit and a
    through-origin fit with ``vb`` in ``vb_bounds`` (:func:`fit_bilinear`);
    the RMS / max error of Table A.4's law under the "as_printed" reading
    (COMPRESSION section = compression stroke) and the "swapped" reading
    (sections exchanged); and the differences fitted minus Table A.4 (c1, c2,
    v_break; absolute and percent) for both readings.

    The verdict is the reading with the smaller RMS pooled over all 66 points
    (3 modes x 2 strokes x 11 rows); per-mode verdicts and an offset-corrected
    verdict (each mode/stroke residual minus its mean, so that the seal
    friction the thesis mentions does not decide) are also given.

    Args:
        measured: defaults to :func:`load_measured`.
        table: defaults to :func:`load_table_a4`.
        vb_bounds: break range for ``fit_restricted``; default the min-max of
            all Table A.4 break velocities.
    """
    meas = dict(measured) if measured is not None else load_measured()
    tab = dict(table) if table is not None else load_table_a4()
    if vb_bounds is None:
        vbs = [t.compression_section.v_break for t in tab.values()] + \
              [t.extension_section.v_break for t in tab.values()]
        vb_bounds = (min(vbs), max(vbs))
    rows: dict[tuple[str, str], StrokeComparison] = {}
    sq: dict[str, list[float]] = {r: [] for r in READINGS}
    sq_off: dict[str, list[float]] = {r: [] for r in READINGS}
    sq_mode: dict[str, dict[str, list[float]]] = {m: {r: [] for r in READINGS} for m in meas}
    for mode in [m for m in MODES if m in meas] + [m for m in meas if m not in MODES]:
        md = meas[mode]
        for stroke in STROKES:
            F = md.force(stroke)
            fit = fit_bilinear(md.v, F, through_origin=True)
            fit_off = fit_bilinear(md.v, F, through_origin=False)
            fit_res = fit_bilinear(md.v, F, through_origin=True, vb_bounds=vb_bounds)
            t_rms: dict[str, float] = {}
            t_max: dict[str, float] = {}
            t_off: dict[str, float] = {}
            diffs: dict[str, dict[str, ParamDiff]] = {}
            diffs_r: dict[str, dict[str, ParamDiff]] = {}
            for reading in READINGS:
                law = tab[mode].law_for(stroke, reading)
                r = F - law.force(md.v)
                rc = r - r.mean()
                sq[reading].extend((r ** 2).tolist())
                sq_off[reading].extend((rc ** 2).tolist())
                sq_mode[mode][reading].extend((r ** 2).tolist())
                t_rms[reading] = float(np.sqrt(np.mean(r ** 2)))
                t_max[reading] = float(np.max(np.abs(r)))
                t_off[reading] = float(np.sqrt(np.mean(rc ** 2)))
                diffs[reading] = _diffs(fit, law)
                diffs_r[reading] = _diffs(fit_res, law)
            rows[(mode, stroke)] = StrokeComparison(mode, stroke, fit, fit_off, fit_res,
                                                    t_rms, t_max, t_off, diffs, diffs_r)
    total = {r: float(np.sqrt(np.mean(sq[r]))) for r in READINGS}
    total_off = {r: float(np.sqrt(np.mean(sq_off[r]))) for r in READINGS}
    verdict = min(READINGS, key=lambda r: total[r])
    verdict_off = min(READINGS, key=lambda r: total_off[r])
    mode_verdict = {m: min(READINGS, key=lambda r: float(np.mean(sq_mode[m][r]))) for m in sq_mode}
    return ComparisonResult(rows=rows, total_rms=total, verdict=verdict, mode_verdict=mode_verdict,
                            total_rms_offset=total_off, verdict_offset=verdict_off,
                            vb_bounds=(float(vb_bounds[0]), float(vb_bounds[1])),
                            measured=meas, table=tab)


# --------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------
def format_fit_report(result: ComparisonResult, *, csv_format: bool = False) -> str:
    """Text (or CSV) table of fits vs Table A.4 and the label-reading verdict.

    Per mode and stroke: the three fits of :func:`compare_with_table` (c1, c2,
    vb, RMS; F0 for the offset fit), Table A.4's values under the supported
    reading with differences fitted - table (abs, %) for the free and the
    vb-restricted through-origin fits, and Table A.4's RMS under both readings
    (raw and offset-corrected), then the verdict.

    Args:
        result: output of :func:`compare_with_table`.
        csv_format: if True return CSV (one row per mode/stroke) instead.
    """
    best = result.verdict
    other = "swapped" if best == "as_printed" else "as_printed"
    if csv_format:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        hdr = ["mode", "stroke"]
        for k in ("fit", "res", "off"):
            hdr += [f"{k}_c1", f"{k}_c2", f"{k}_vb", f"{k}_rms", f"{k}_max"]
        hdr += ["off_F0", "tab_reading", "tab_c1", "tab_c2", "tab_vb"]
        for k in ("fit", "res"):
            hdr += [f"{k}_d_c1", f"{k}_d_c1_pct", f"{k}_d_c2", f"{k}_d_c2_pct",
                    f"{k}_d_vb", f"{k}_d_vb_pct"]
        hdr += ["tab_rms_as_printed", "tab_rms_swapped",
                "tab_rms_offset_as_printed", "tab_rms_offset_swapped", "verdict"]
        w.writerow(hdr)
        for (mode, stroke), c in result.rows.items():
            row: list[object] = [mode, stroke]
            for f in (c.fit, c.fit_restricted, c.fit_offset):
                row += [f"{f.c1:.1f}", f"{f.c2:.1f}", f"{f.v_break:.4f}", f"{f.rms:.2f}", f"{f.max_abs:.2f}"]
            law = result.table[mode].law_for(stroke, best)
            row += [f"{c.fit_offset.F0:.1f}", best, law.c1, law.c2, law.v_break]
            for d in (c.diffs[best], c.diffs_restricted[best]):
                row += [f"{d['c1'].abs_diff:.1f}", f"{d['c1'].pct_diff:.1f}",
                        f"{d['c2'].abs_diff:.1f}", f"{d['c2'].pct_diff:.1f}",
                        f"{d['v_break'].abs_diff:.4f}", f"{d['v_break'].pct_diff:.1f}"]
            row += [f"{c.table_rms['as_printed']:.2f}", f"{c.table_rms['swapped']:.2f}",
                    f"{c.table_rms_offset['as_printed']:.2f}", f"{c.table_rms_offset['swapped']:.2f}", best]
            w.writerow(row)
        return buf.getvalue()

    lo_b, hi_b = result.vb_bounds
    L: list[str] = []
    L.append("Bilinear damper fits, Rengarajan (1991) Tables A.1-A.3 vs Table A.4")
    L.append("(forces N, velocities m/s, coefficients N s/m; RMS/max over the 11 rows of each table)")
    L.append("")
    L.append("Least-squares fits. free: F = c1 v (v<=vb), c1 vb + c2 (v-vb) above, vb over the data range;")
    L.append(f"  vb-restr.: same with vb in [{lo_b:.3f}, {hi_b:.3f}] (span of Table A.4 breaks); "
             "+F0: constant offset added.")
    L.append(f"{'mode':7}{'stroke':12}{'fit':10}{'F0':>8}{'c1':>9}{'c2':>9}{'vb':>8}{'RMS':>8}{'max':>8}")
    for (mode, stroke), c in result.rows.items():
        for name, f in (("free", c.fit), ("vb-restr.", c.fit_restricted), ("+F0", c.fit_offset)):
            L.append(f"{mode:7}{stroke:12}{name:10}{f.F0:8.1f}{f.c1:9.1f}{f.c2:9.1f}"
                     f"{f.v_break:8.4f}{f.rms:8.1f}{f.max_abs:8.1f}")
    L.append("")
    L.append(f"Table A.4 under the supported reading ({best}) and fitted - table (abs, %):")
    L.append(f"{'mode':7}{'stroke':12}{'fit':10}{'tab c1':>8}{'tab c2':>8}{'tab vb':>8}"
             f"{'dc1':>9}{'dc1%':>8}{'dc2':>8}{'dc2%':>7}{'dvb':>8}{'dvb%':>7}")
    for (mode, stroke), c in result.rows.items():
        for name, d in (("free", c.diffs[best]), ("vb-restr.", c.diffs_restricted[best])):
            L.append(f"{mode:7}{stroke:12}{name:10}{d['c1'].table:8.0f}{d['c2'].table:8.0f}"
                     f"{d['v_break'].table:8.3f}{d['c1'].abs_diff:9.1f}{d['c1'].pct_diff:8.1f}"
                     f"{d['c2'].abs_diff:8.1f}{d['c2'].pct_diff:7.1f}{d['v_break'].abs_diff:8.3f}"
                     f"{d['v_break'].pct_diff:7.1f}")
    L.append("")
    L.append("RMS [N] of the Table A.4 law vs measured data under both readings of the headings")
    L.append("(as_printed: COMPRESSION section = compression stroke; swapped: sections exchanged);")
    L.append("'-off' columns: after removing the best constant offset (friction-insensitive).")
    L.append(f"{'mode':7}{'stroke':12}{'as_printed':>11}{'swapped':>9}{'as_pr-off':>11}{'swap-off':>10}"
             f"{'fit':>8}{'better':>12}")
    for (mode, stroke), c in result.rows.items():
        bt = min(READINGS, key=lambda r: c.table_rms[r])
        L.append(f"{mode:7}{stroke:12}{c.table_rms['as_printed']:11.1f}{c.table_rms['swapped']:9.1f}"
                 f"{c.table_rms_offset['as_printed']:11.1f}{c.table_rms_offset['swapped']:10.1f}"
                 f"{c.fit.rms:8.1f}{bt:>12}")
    L.append(f"{'pooled (66 pts)':19}{result.total_rms['as_printed']:11.1f}{result.total_rms['swapped']:9.1f}"
             f"{result.total_rms_offset['as_printed']:11.1f}{result.total_rms_offset['swapped']:10.1f}")
    L.append("")
    L.append("Per-mode verdict: " + ", ".join(f"{m}: {r}" for m, r in result.mode_verdict.items()))
    L.append(f"Offset-corrected verdict: {result.verdict_offset}")
    L.append(f"VERDICT: the data support the '{best}' reading of Table A.4 "
             f"(pooled RMS {result.total_rms[best]:.1f} N vs {result.total_rms[other]:.1f} N "
             f"for '{other}').")
    if best == "as_printed":
        L.append("  i.e. the section HEADINGS hold and the coefficient labels C_e/C_c are the misprint.")
    else:
        L.append("  i.e. the coefficient LABELS C_e/C_c hold and the section headings are swapped.")
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------
# plotting
# --------------------------------------------------------------------------
def _atomic_savefig(fig: "object", path: Path, dpi: int) -> None:
    from saq_plant.atomic import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)  # type: ignore[attr-defined]


def plot_damper_characteristics(results: ComparisonResult, out_dir: str | os.PathLike[str],
                                *, dpi: int = 150,
                                modes: Sequence[str] = MODES) -> list[Path]:
    """Redraw Figs. A.7 (firm), A.8 (normal), A.9 (soft): force vs velocity.

    One PNG per mode: ``fig_A7_firm.png``, ``fig_A8_normal.png``,
    ``fig_A9_soft.png``. Single axes, extension positive and compression
    plotted as NEGATIVE velocity and NEGATIVE force (third quadrant), as in
    the usual damper-characteristic plot (cf. Fig. 4.3b). Shown: measured
    points of Tables A.1-A.3, the least-squares bilinear fit (solid), the fit
    with offset F0 (dotted), and the Table A.4 law under the reading supported
    by the data (dashed; the other reading thin dash-dot).

    Files are written atomically (temporary file in ``out_dir``, then
    ``os.replace``). Uses the matplotlib Agg backend.

    Returns:
        Paths of the written files, in ``modes`` order.
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure  # noqa: E402 (after backend choice)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    best = results.verdict
    other = "swapped" if best == "as_printed" else "as_printed"
    written: list[Path] = []
    for mode in modes:
        md = results.measured[mode]
        tab = results.table[mode]
        fig = Figure(figsize=(7.5, 6.0))
        ax = fig.add_subplot(1, 1, 1)
        vmax = float(np.max(md.v)) * 1.05
        vv = np.linspace(0.0, vmax, 400)
        for stroke, sgn, col in (("extension", 1.0, "tab:blue"), ("compression", -1.0, "tab:red")):
            c = results.rows[(mode, stroke)]
            ax.plot(sgn * md.v, sgn * md.force(stroke), "o", color=col, ms=6,
                    label=f"measured {stroke} ({TABLE_OF_MODE[mode]})")
            ax.plot(sgn * vv, sgn * c.fit.law.force(vv), "-", color=col, lw=1.8,
                    label=f"LS fit {stroke}: c1={c.fit.c1:.0f}, c2={c.fit.c2:.0f}, "
                          f"vb={c.fit.v_break:.3f} (RMS {c.fit.rms:.0f} N)")
            ax.plot(sgn * vv, sgn * c.fit_offset.law.force(vv), ":", color=col, lw=1.4,
                    label=f"LS fit + F0 {stroke}: F0={c.fit_offset.F0:.0f} N (RMS {c.fit_offset.rms:.0f} N)")
            lb = tab.law_for(stroke, best)
            ax.plot(sgn * vv, sgn * lb.force(vv), "--", color="k" if sgn > 0 else "0.35", lw=1.4,
                    label=f"Table A.4 ({best}) {stroke} (RMS {c.table_rms[best]:.0f} N)")
            lo = tab.law_for(stroke, other)
            ax.plot(sgn * vv, sgn * lo.force(vv), "-.", color="0.6", lw=0.9,
                    label=f"Table A.4 ({other}) {stroke} (RMS {c.table_rms[other]:.0f} N)")
        ax.axhline(0.0, color="0.8", lw=0.8)
        ax.axvline(0.0, color="0.8", lw=0.8)
        ax.set_xlabel("piston velocity v [m/s]")
        ax.set_ylabel("damper force F [N]")
        ax.set_title(f"Fig. A.{FIGURE_OF_MODE[mode][1:]} ({mode} mode): Nissan 300ZX rear damper\n"
                     "extension > 0, compression < 0; 12.7 mm p-p, 0.1-15 Hz")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
        fig.tight_layout()
        path = out / f"fig_{FIGURE_OF_MODE[mode]}_{mode}.png"
        _atomic_savefig(fig, path, dpi)
        written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: print the report and optionally write the figures."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default=None, help="write fig_A7..A9 PNGs here")
    ap.add_argument("--csv", action="store_true", help="CSV report instead of text")
    args = ap.parse_args(argv)
    res = compare_with_table()
    print(format_fit_report(res, csv_format=args.csv), end="")
    if args.out_dir:
        for p in plot_damper_characteristics(res, args.out_dir):
            print(p)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
