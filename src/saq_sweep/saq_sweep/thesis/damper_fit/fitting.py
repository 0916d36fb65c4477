"""Bilinear least-squares fits of the measured characteristics and their comparison
with Table A.4 under both readings of its labels."""

from __future__ import annotations

import math
from typing import Mapping
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar
from saq_sweep.thesis.damper_fit.tables import BilinearFit, BilinearLaw, BilinearTable, ComparisonResult, MODES, MeasuredDamper, ParamDiff, READINGS, STROKES, StrokeComparison, load_measured, load_table_a4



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
