"""The figure of ``saq bound``: each law's J against the bracket, and the optimal damper
schedule beside the laws' on the same stretch of road (``saq_sweep.bound.nlp.BoundResult``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_bound", "plot_limit", "SCHEDULE_LAWS", "SCHEDULE_SPAN_S"]

#: Whose c(t) is drawn beside the bound's when they were ridden (sky-hook on-off, ADD).
SCHEDULE_LAWS = ("type2", "add")
#: The stretch of road drawn (s, from the start).
SCHEDULE_SPAN_S = 2.0


def plot_bound(result: Any, path: Path, *, title: str = "") -> Path:
    """Top: J of each law (hatched: force outside the set) with the active optimum, the
    bound and the best passive damper as lines.  Bottom: c(t) of the bound and of the
    ``SCHEDULE_LAWS`` ridden (their F/vr clipped into the set) over ``SCHEDULE_SPAN_S``."""
    from saq_sweep.plots.transmissibility import pyplot, save_and_close

    plt = pyplot()
    problem = result.problem
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9.0, 7.5))
    names = [r.law for r in result.laws]
    heights = [r.J for r in result.laws]
    bars = top.bar(range(len(names)), heights, color="0.6")
    for bar, r in zip(bars, result.laws):
        if not r.in_set:
            bar.set_hatch("//")
            bar.set_facecolor("0.85")
    for value, label, style in ((result.active.J, "active optimum", ":"), (result.J_bound, "semi-active bound", "-"),
                                (result.J_passive, "best passive", "--")):
        if value is not None:
            top.axhline(value, ls=style, color="k", lw=1.0, label=f"{label} {value:.4g}")
    top.set_xticks(range(len(names)), names, rotation=45, ha="right")
    top.set_ylabel("J (m²/s⁴)")
    top.legend(loc="upper left", fontsize=8)
    top.grid(True, axis="y", alpha=0.3)
    n = int(round(min(SCHEDULE_SPAN_S, problem.duration_s) / problem.h_s))
    t = np.arange(n) * problem.h_s
    if result.J_bound is not None:  # a schedule whose grid has not converged is not drawn
        bottom.step(t, result.best.c_N_s_m[:n], where="post", lw=0.9, color="k", label="bound")
    for r in result.laws:
        if r.law in SCHEDULE_LAWS:
            bottom.step(t, r.warm.c_N_s_m[:n], where="post", lw=0.7, alpha=0.8, label=r.law)
    bottom.set_xlabel("t (s)")
    bottom.set_ylabel("c (N s/m)")
    bottom.legend(loc="upper right", fontsize=8)
    bottom.grid(True, alpha=0.3)
    fig.suptitle(title or f"{problem.profile.spec.label} at {problem.speed_m_s:g} m/s: J against the bracket")
    fig.tight_layout()
    return save_and_close(fig, path, dpi=110)


def plot_limit(omega_rad_s: Any, T_limit: Any, T_passive_best: Any, laws: Any, path: Path, *,
               natural_frequencies_rad_s: Any = (), title: str = "") -> Path:
    """The periodic semi-active limit of T_acc (a gap where a frequency did not
    converge) beneath the laws' T_acc (``Transmissibility``, unconverged points left
    out) and the best constant damper per frequency, log-log."""
    from saq_sweep.plots.transmissibility import pyplot, save_and_close

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9.0, 5.5))
    w = np.asarray(omega_rad_s, dtype=float)
    for t in laws:
        ok = np.array([s == "converged" for s in t.status])
        ax.loglog(t.omega_rad_s[ok], t.T_acc[ok], lw=1.0, label=t.label)
    ax.loglog(w, np.asarray(T_passive_best, dtype=float), "--", color="0.4", lw=1.0, label="best constant c, per frequency")
    ax.loglog(w, np.array([np.nan if v is None else v for v in T_limit], dtype=float), "k-", lw=2.0,
              label="semi-active limit, c(t) in [c_min, c_max]")
    for wn in natural_frequencies_rad_s:
        ax.axvline(wn, color="0.7", lw=0.8, ls=":")
    ax.set_xlabel("ω (rad/s)")
    ax.set_ylabel("T_acc = max|x1''| / (A ω)  (1/s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_and_close(fig, path, dpi=110)
