"""The fit report (text or CSV), Figs. A.7-A.9, and the ``python -m`` entry point."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Sequence
import numpy as np
from saq_sweep.thesis.damper_fit.tables import ComparisonResult, FIGURE_OF_MODE, MODES, READINGS, TABLE_OF_MODE
from saq_sweep.thesis.damper_fit.fitting import compare_with_table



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
    from saq_plant.shared.atomic import atomic_path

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
