"""Every finding evaluated (``compute_findings``) and ``report.md`` / ``report.html``."""

from __future__ import annotations

import html as _html
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from saq_sweep.thesis.findings.inputs import Finding, VERDICTS
from saq_sweep.thesis.findings.measures import FindingFn
from saq_sweep.thesis.findings.chapter3 import f_accel_natural, f_lockup, f_susp, f_tire, f_type1_best_n1, f_type1_phi, f_type2_unstable, f_type2s_compromise, f_type3_alpha_gt1, f_type3_best_mid, f_type3_phi, f_zero_finder
from saq_sweep.thesis.findings.chapter4 import f_correlation, f_rig_2dof, f_rig_accel_order, f_rig_single_peak, f_rig_susp, f_rig_tire, f_rig_type4_vs_soft, f_switching_limit, f_vehicle

__all__ = ["FINDINGS", "compute_findings", "write_report"]


#: Every finding, in report order (§3.7, §4.6, §5.2).
FINDINGS: tuple[FindingFn, ...] = (
    f_lockup, f_type1_phi, f_type3_phi, f_accel_natural, f_type1_best_n1, f_type3_best_mid, f_type2s_compromise,
    f_type2_unstable, f_type3_alpha_gt1, f_susp, f_tire, f_zero_finder, f_rig_single_peak, f_rig_2dof,
    f_rig_accel_order, f_rig_type4_vs_soft, f_rig_susp, f_rig_tire, f_correlation, f_switching_limit, f_vehicle,
)


# ----------------------------------------------------------------------------- run / report


def compute_findings(sweeps: Mapping[str, Any]) -> list[Finding]:
    """Evaluate every finding whose inputs are in ``sweeps`` (the others come back ``pending``)."""
    out = []
    for fn in FINDINGS:
        needs = fn.needs  # type: ignore[attr-defined]
        missing = [n for n in needs if n not in sweeps]
        if missing:
            out.append(Finding(fn.__name__[2:], "", fn.__doc__ or "", {}, "pending", "",
                               f"inputs not computed: {', '.join(missing[:4])}"))
            continue
        out.append(fn(sweeps))
    return out


def _fmt_numbers(nums: Mapping[str, Any]) -> list[str]:
    return [f"{k}: {v}" for k, v in nums.items()]


def write_report(findings: Sequence[Finding], figures: Mapping[str, Path], out_dir: str | Path,
                 *, elapsed_s: float | None = None) -> tuple[Path, Path]:
    """``report.md`` and ``report.html`` in ``out_dir``: figures (link + caption), then the findings."""
    from saq_plant.shared.atomic import write_atomic
    from saq_sweep.thesis.figures import FIGURES

    out = Path(out_dir)
    md: list[str] = ["# SAQ: reproduction of Rengarajan (1991)", ""]
    stamp = time.strftime("%Y-%m-%d %H:%M:%S")
    md.append(f"Generated {stamp}" + (f" in {elapsed_s:.1f} s" if elapsed_s is not None else "") + ".")
    md += ["", "## Figures", ""]
    h: list[str] = ["<!doctype html><html><head><meta charset='utf-8'><title>SAQ report</title>",
                    "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
                    "td,th{border:1px solid #bbb;padding:4px;vertical-align:top;font-size:13px}"
                    ".agrees{background:#dfd}.partly{background:#ffd}.disagrees{background:#fdd}"
                    "img{max-width:520px}</style></head><body>",
                    "<h1>SAQ: reproduction of Rengarajan (1991)</h1>", f"<p>Generated {stamp}.</p><h2>Figures</h2>"]
    for fid, path in figures.items():
        spec = FIGURES[fid]
        rel = Path(path).name
        md.append(f"- **Fig. {fid}** -- {spec.caption}. ![Fig. {fid}]({rel}) [{rel}]({rel})")
        h.append(f"<figure><a href='{rel}'><img src='{rel}' alt='Fig. {fid}'></a><figcaption><b>Fig. {fid}</b> "
                 f"{_html.escape(spec.caption)}</figcaption></figure>")
    counts = {v: sum(1 for f in findings if f.verdict == v) for v in VERDICTS}
    md += ["", "## Findings", "", "Verdicts: " + ", ".join(f"{v} {n}" for v, n in counts.items() if n), "",
           "| id | section | thesis says | SAQ numbers | rule | verdict | reason |", "|---|---|---|---|---|---|---|"]
    h.append("<h2>Findings</h2><table><tr><th>id</th><th>section</th><th>thesis says</th><th>SAQ numbers</th>"
             "<th>rule</th><th>verdict</th><th>reason</th></tr>")

    def cell(s: str) -> str:
        return s.replace("|", "\\|").replace("\n", " ")

    for f in findings:
        nums = _fmt_numbers(f.numbers)
        md.append(f"| {f.id} | {f.section} | {cell(f.statement)} | {cell('<br>'.join(nums))} | {cell(f.rule)} | "
                  f"**{f.verdict}** | {cell(f.reason)} |")
        h.append(f"<tr class='{f.verdict.replace('/', '')}'><td>{f.id}</td><td>{f.section}</td>"
                 f"<td>{_html.escape(f.statement)}</td><td>{'<br>'.join(_html.escape(n) for n in nums)}</td>"
                 f"<td>{_html.escape(f.rule)}</td><td><b>{f.verdict}</b></td><td>{_html.escape(f.reason)}</td></tr>")
    h.append("</table></body></html>")
    md_path, html_path = out / "report.md", out / "report.html"
    write_atomic(md_path, "\n".join(md) + "\n")
    write_atomic(html_path, "\n".join(h) + "\n")
    return md_path, html_path
