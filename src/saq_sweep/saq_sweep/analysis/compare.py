"""Every law on one car: transmissibility, where each law wins, and the literature's claims.

``compare_laws`` sweeps each case of :data:`COMPARE_CASES` (the thesis' sky-hook, the
laws the field has compared since, passive zeta = 0.25 as the reference and the active
LQR force as the bound) with the ideal engine; :func:`band_rows` condenses the curves
into the bands a suspension is judged on (comfort at the body resonance, the band
between, wheel hop), :func:`check_claims` tests the literature's qualitative claims
on them, and :func:`plot_comparison` draws the curves.  All two-state laws share one
damper range, [zeta_min, zeta] = [0.05, 0.707] (type 4's Fig. 4.4 settings), so that
they are compared on the same hardware.  ``saq compare`` writes it all.

Bands (w1, w2: the car's coupled natural frequencies, ``natural_frequencies_rad_s``):
body [w1 / 1.4, 1.4 w1], between [2 w1, w2 / 2], wheel hop [w2 / 1.4, 1.4 w2].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from saq_controller.laws import default_gains

__all__ = ["CompareCase", "COMPARE_CASES", "Comparison", "BandRow", "Claim", "compare_laws", "band_rows",
           "check_claims", "comparison_csv", "band_table_markdown", "claims_markdown", "plot_comparison", "BANDS"]

#: name -> (what it is judged on, T column, how the band's values are condensed)
BANDS: Mapping[str, tuple[str, str, str]] = {
    "body": ("comfort at the body resonance", "T_acc", "max"),
    "between": ("comfort between the resonances", "T_acc", "mean"),
    "wheel_hop": ("road holding at wheel hop", "T_tire", "max"),
    "travel": ("suspension travel, whole band", "T_susp", "max"),
}


@dataclass(frozen=True)
class CompareCase:
    """One curve: ``key`` (CSV), ``label`` (plot), the law as the user states it, its role."""

    key: str
    label: str
    law: str
    gains: tuple[tuple[str, float], ...] = ()
    role: str = "semi-active"  # "reference" (passive), "bound" (active), "semi-active"
    family: str = ""  # "continuous", "two-state", "variable" (continuously variable coefficient)

    def build(self, params: Any) -> Any:
        """The law of this case for the car ``params``."""
        from saq_controller.laws import LawChoice

        return LawChoice.of(self.law, dict(self.gains)).build(params)


COMPARE_CASES: tuple[CompareCase, ...] = (
    CompareCase("passive", "passive ζ = 0.25", "passive", (("zeta", 0.25),), role="reference"),
    CompareCase("active-lqr", "active LQR (bound)", "active-lqr", role="bound"),
    CompareCase("type1", "sky-hook, type 1", "type1", default_gains("type1"), family="continuous"),
    CompareCase("groundhook", "groundhook", "groundhook", default_gains("groundhook"), family="continuous"),
    # ζ = 0.707 leaves wheel hop without a periodic response on chalasani; 1.5 has one
    CompareCase("groundhook15", "groundhook ζ = 1.5", "groundhook", (("zeta", 1.5),), family="continuous"),
    CompareCase("hybrid", "hybrid B = 0.5", "hybrid", default_gains("hybrid"), family="continuous"),
    CompareCase("sh2", "two-state sky-hook", "type2star", (("zeta", 0.657), ("zeta0", 0.05)), family="two-state"),
    CompareCase("type4", "type 4", "type4", default_gains("type4"), family="two-state"),
    CompareCase("add", "ADD", "add", family="two-state"),
    CompareCase("shadd", "SH-ADD", "shadd", family="two-state"),
    CompareCase("pdd", "PDD", "pdd", family="variable"),
    CompareCase("clipped-lqr", "clipped LQR", "clipped-lqr", family="variable"),
)


@dataclass(frozen=True)
class Comparison:
    """T of every case on one frequency grid (NaN where not converged, with its status)."""

    preset: str
    amplitude_m: float
    omega_rad_s: np.ndarray
    natural_frequencies_rad_s: tuple[float, float]
    cases: tuple[CompareCase, ...]
    T: Mapping[str, Mapping[str, np.ndarray]]  # case key -> T name -> values
    status: Mapping[str, tuple[str, ...]]
    reasons: Mapping[str, tuple[str, ...]] = field(default_factory=dict)


def compare_laws(params: Any, omegas: Sequence[float], amplitude_m: float = 0.01,
                 cases: Sequence[CompareCase] = COMPARE_CASES,
                 map_fn: Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]] | None = None) -> Comparison:
    """Sweep every case on ``omegas`` with the ideal engine (``map_fn``: a parallel map,
    e.g. ``saq_sweep.runs.forkmap.fork_map``; default serial)."""
    from saq_plant.model.steady import steady_state

    laws = {c.key: c.build(params) for c in cases}
    jobs = [(c.key, float(w)) for c in cases for w in omegas]

    def solve(job: tuple[str, float]) -> Any:
        key, w = job
        return steady_state(params, laws[key], w, amplitude_m)

    results = (map_fn or (lambda f, xs: [f(x) for x in xs]))(solve, jobs)
    T: dict[str, dict[str, np.ndarray]] = {}
    status: dict[str, tuple[str, ...]] = {}
    reasons: dict[str, tuple[str, ...]] = {}
    n = len(omegas)
    for i, c in enumerate(cases):
        rs = results[i * n:(i + 1) * n]
        T[c.key] = {k: np.array([getattr(r, k) if r.converged else math.nan for r in rs]) for k in
                    ("T_acc", "T_susp", "T_tire")}
        status[c.key] = tuple(r.status for r in rs)
        reasons[c.key] = tuple(r.reason for r in rs)
    w1, w2 = params.natural_frequencies_rad_s()
    return Comparison(params.name, float(amplitude_m), np.array([float(w) for w in omegas]), (float(w1), float(w2)),
                      tuple(cases), T, status, reasons)


def _band_mask(comp: Comparison, band: str) -> np.ndarray:
    w1, w2 = comp.natural_frequencies_rad_s
    w = comp.omega_rad_s
    lo, hi = {"body": (w1 / 1.4, 1.4 * w1), "between": (2.0 * w1, w2 / 2.0), "wheel_hop": (w2 / 1.4, 1.4 * w2),
              "travel": (0.0, math.inf)}[band]
    return (w >= lo) & (w <= hi)


#: A band value needs at least this share of the band's frequencies converged; a claim
#: is decided only on such values.
MIN_COVERAGE = 0.5


@dataclass(frozen=True)
class BandRow:
    """One case condensed over the bands: the max or mean over the band's *converged*
    frequencies, ``coverage`` their share (``None``: under :data:`MIN_COVERAGE`)."""

    key: str
    label: str
    role: str
    values: Mapping[str, float | None]
    ratio_to_passive: Mapping[str, float | None]
    coverage: Mapping[str, float]
    unconverged: int


def band_rows(comp: Comparison) -> list[BandRow]:
    """Each case's value in each band of :data:`BANDS` (max or mean of its T column over
    the converged frequencies in the band) and its ratio to passive zeta = 0.25."""
    masks = {b: _band_mask(comp, b) for b in BANDS}
    raw: dict[str, dict[str, float | None]] = {}
    cover: dict[str, dict[str, float]] = {}
    for c in comp.cases:
        vals: dict[str, float | None] = {}
        cov: dict[str, float] = {}
        for band, (_, column, how) in BANDS.items():
            v = comp.T[c.key][column][masks[band]]
            ok = v[~np.isnan(v)]
            cov[band] = float(ok.size / v.size) if v.size else 0.0
            vals[band] = (float(ok.max() if how == "max" else ok.mean())
                          if ok.size and cov[band] >= MIN_COVERAGE else None)
        raw[c.key], cover[c.key] = vals, cov
    ref = raw.get("passive", {})
    rows = []
    for c in comp.cases:
        ratio = {b: (v / ref[b] if v is not None and ref.get(b) else None) for b, v in raw[c.key].items()}
        rows.append(BandRow(c.key, c.label, c.role, raw[c.key], ratio, cover[c.key],
                            sum(s != "converged" for s in comp.status[c.key])))
    return rows


@dataclass(frozen=True)
class Claim:
    """A qualitative claim from the literature, tested on the band values."""

    claim: str
    source: str
    holds: bool | None  # None: not decidable (a band without numbers)
    detail: str


def _best(rows: Sequence[BandRow], band: str, keys: Sequence[str]) -> tuple[str | None, dict[str, float | None]]:
    """The lowest value among ``keys`` in ``band`` (None if any of them has no value)."""
    vals = {r.key: r.values[band] for r in rows if r.key in keys}
    if any(v is None for v in vals.values()):
        return None, vals
    clean = {k: float(v) for k, v in vals.items() if v is not None}
    return min(clean, key=clean.__getitem__), vals


def _fmt(vals: Mapping[str, float | None]) -> str:
    known = sorted(((k, v) for k, v in vals.items() if v is not None), key=lambda kv: kv[1])
    missing = [k for k, v in vals.items() if v is None]
    text = ", ".join(f"{k} {v:.3g}" for k, v in known)
    return text + (f"; no value (too few converged frequencies): {', '.join(missing)}" if missing else "")


def check_claims(rows: Sequence[BandRow]) -> list[Claim]:
    """The literature's claims, each with the band numbers that decide it."""
    out = []
    two_state = ("sh2", "type4", "add")
    best, vals = _best(rows, "between", two_state)
    out.append(Claim("ADD gives the best comfort of the two-state laws above the body resonance",
                     "Savaresi, Silani & Bittanti 2005; Savaresi & Spelta 2007",
                     None if best is None else best == "add", f"mean T_acc over the band between: {_fmt(vals)}"))
    best, vals = _best(rows, "body", ("sh2", "add"))
    out.append(Claim("two-state sky-hook beats ADD at the body resonance (ADD's weak band)",
                     "Savaresi & Spelta 2007", None if best is None else best == "sh2",
                     f"peak T_acc in the body band: {_fmt(vals)}"))
    # Every semi-active law with a value competes; the claim needs a groundhook with one.
    hop = {r.key: r.values["wheel_hop"] for r in rows if r.role == "semi-active"}
    have = {k: float(v) for k, v in hop.items() if v is not None}
    hooks = [r for r in rows if r.key.startswith("groundhook")]
    holds = None
    if any(r.key in have for r in hooks):
        holds = min(have, key=have.__getitem__).startswith("groundhook")
    why = "".join(
        f"; {r.label}: response periodic at only {r.coverage['wheel_hop']:.0%} of the band's frequencies (elsewhere "
        "bounded but not periodic, its shooting orbit Floquet-unstable), so no transmissibility to compare"
        for r in hooks if r.values["wheel_hop"] is None)
    out.append(Claim("groundhook gives the best road holding of the semi-active laws near wheel hop",
                     "Valášek et al. 1997", holds, f"peak T_tire in the wheel-hop band: {_fmt(hop)}{why}"))
    body = {r.key: r.values["body"] for r in rows}
    between = {r.key: r.values["between"] for r in rows}
    decidable = all(v is not None for v in (body.get("shadd"), body.get("add"), between.get("shadd"),
                                            between.get("sh2")))
    holds = None
    detail = "a band without numbers"
    if decidable:
        holds = body["shadd"] < body["add"] and between["shadd"] < between["sh2"]  # type: ignore[operator]
        detail = (f"body peak T_acc: SH-ADD {body['shadd']:.3g} vs ADD {body['add']:.3g}; band between mean "
                  f"T_acc: SH-ADD {between['shadd']:.3g} vs two-state sky-hook {between['sh2']:.3g}")
    out.append(Claim("SH-ADD beats ADD at the body resonance and two-state sky-hook between the resonances",
                     "Savaresi & Spelta 2007", holds, detail))
    return out


def comparison_csv(comp: Comparison) -> str:
    """``case,law,label,omega_rad_s,T_acc,T_susp,T_tire,status``, one row per case and
    frequency; T empty where not converged (RFC 4180 quoting: labels hold commas)."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["case", "law", "label", "omega_rad_s", "T_acc", "T_susp", "T_tire", "status"])
    for c in comp.cases:
        t = comp.T[c.key]
        for i, w in enumerate(comp.omega_rad_s):
            vals = ["" if math.isnan(t[k][i]) else repr(float(t[k][i])) for k in ("T_acc", "T_susp", "T_tire")]
            writer.writerow([c.key, c.law, c.label, repr(float(w)), *vals, comp.status[c.key][i]])
    return buf.getvalue()


def _cell(v: float | None, r: float | None, coverage: float) -> str:
    if v is None:
        return f"n/a ({coverage:.0%} converged)"
    text = f"{v:.3g}" + ("" if r is None else f" ({r:.2f})")
    return text + ("" if coverage >= 1.0 else f" [{coverage:.0%}]")


def band_table_markdown(comp: Comparison, rows: Sequence[BandRow]) -> str:
    w1, w2 = comp.natural_frequencies_rad_s
    head = ["law"] + [f"{BANDS[b][0]} ({BANDS[b][2]} {BANDS[b][1]})" for b in BANDS] + ["unconverged"]
    lines = [f"Preset {comp.preset}, A = {comp.amplitude_m:g} m, w1 = {w1:.3g} rad/s, w2 = {w2:.3g} rad/s; "
             "in round brackets: the ratio to passive ζ = 0.25 (lower is better); in square brackets: the share of "
             "the band's frequencies that converged, where not all did (the value is over those).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([r.label] + [_cell(r.values[b], r.ratio_to_passive[b], r.coverage[b])
                                                     for b in BANDS]
                                       + [str(r.unconverged)]) + " |")
    lines.append("")
    sa = [r for r in rows if r.role == "semi-active"]
    for b in BANDS:
        have = [r for r in sa if r.values[b] is not None]
        if have:
            win = min(have, key=lambda r: r.values[b])  # type: ignore[arg-type, return-value]
            lines.append(f"- {BANDS[b][0]}: best semi-active law {win.label} ({win.values[b]:.3g})")
    return "\n".join(lines) + "\n"


def claims_markdown(claims: Sequence[Claim]) -> str:
    word = {True: "agrees", False: "disagrees", None: "undecided"}
    return "\n".join(f"- **{word[c.holds]}**: {c.claim} ({c.source}). {c.detail}." for c in claims) + "\n"


def plot_comparison(comp: Comparison, path: str | Path) -> Path:
    """Three panels (T_acc, T_susp, T_tire) against w, log-log: every case, passive
    dashed black, the active bound dotted grey, the natural frequencies marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8.0, 10.5), sharex=True)
    colors = plt.get_cmap("tab10")
    k = 0
    labels = {c.key: c.label for c in comp.cases}
    drawn: list[CompareCase] = []
    for c in comp.cases:
        twin = next((d for d in drawn if all(np.array_equal(comp.T[c.key][n], comp.T[d.key][n], equal_nan=True)
                                             for n in ("T_acc", "T_susp", "T_tire"))), None)
        if twin is not None:  # identical curves (ADD and PDD): one line, both names
            labels[twin.key] += f" = {c.label}"
        else:
            drawn.append(c)
    for c in drawn:
        style: dict[str, Any]
        if c.role == "reference":
            style = {"color": "black", "ls": "--", "lw": 1.6}
        elif c.role == "bound":
            style = {"color": "0.45", "ls": ":", "lw": 2.0}
        else:
            style = {"color": colors(k % 10), "ls": "-" if c.family != "two-state" else "-.", "lw": 1.2}
            k += 1
        for ax, name in zip(axes, ("T_acc", "T_susp", "T_tire")):
            ax.plot(comp.omega_rad_s, comp.T[c.key][name], label=labels[c.key], **style)
    titles = {"T_acc": "T_acc: max |x1''| / (A ω)  (1/s)", "T_susp": "T_susp: max |x1 − x2| / (A ω)  (s)",
              "T_tire": "T_tire: max |x2 − x3| / (A ω)  (s)"}
    ref = next((c.key for c in comp.cases if c.role == "reference"), None)
    for ax, name in zip(axes, ("T_acc", "T_susp", "T_tire")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel(titles[name])
        if ref is not None:  # a near-undamped resonance (strong groundhook) would squash the rest
            top = 10.0 * float(np.nanmax(comp.T[ref][name]))
            lows = [float(np.nanmin(comp.T[c.key][name])) for c in comp.cases
                    if np.isfinite(comp.T[c.key][name]).any()]
            ax.set_ylim(0.5 * min(lows), top)
            ax.text(0.99, 0.98, "clipped at 10× passive", transform=ax.transAxes, ha="right", va="top",
                    fontsize=7, color="0.4")
        for w in comp.natural_frequencies_rad_s:
            ax.axvline(w, color="0.8", lw=0.8, zorder=0)
        ax.grid(True, which="both", alpha=0.25)
    axes[-1].set_xlabel("ω (rad/s); grey lines: ω1, ω2")
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"All laws on the {comp.preset} car, A = {comp.amplitude_m:g} m (ideal engine)")
    fig.tight_layout()
    from saq_sweep.plots.transmissibility import save_figure_atomic

    out = save_figure_atomic(fig, Path(path))
    plt.close(fig)
    return out
