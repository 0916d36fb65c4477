"""Figures of a design search (``saq design``); they draw a ``DesignResult``, nothing more.

* :func:`plot_front`: objective space -- every converged design, the infeasible ones,
  the Pareto front (its points labelled by their gains), the passive ζ sweep as the
  reference curve, and the marked designs (the law's defaults: the thesis' choices for
  its laws).  Two objectives: one panel; three: the three pairwise projections.
* :func:`plot_gain_map`: gain space, one panel per objective, each design coloured by
  that objective (no number: grey cross).  One gain: the objective against it.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.design.problem import DesignProblem, DesignRow
from saq_sweep.design.search import REFERENCE_GAIN, DesignResult

__all__ = ["plot_front", "plot_gain_map", "gains_label"]

#: Pareto points labelled at most (evenly along the front), so that labels stay legible.
MAX_LABELS = 12


def _plt() -> Any:
    from saq_sweep.plots.transmissibility import pyplot

    return pyplot()


def _save(fig: Any, path: Path) -> Path:
    from saq_sweep.plots.transmissibility import save_and_close

    return save_and_close(fig, path, dpi=120)


def gains_label(problem: DesignProblem, row: DesignRow) -> str:
    return ", ".join(f"{g}={v:.3g}" for g, v in zip(problem.gain_names, row.gains))


def _xy(rows: Sequence[DesignRow], keys: tuple[str, str]) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([r.values[keys[0]] for r in rows], dtype=float),
            np.array([r.values[keys[1]] for r in rows], dtype=float))


def plot_front(result: DesignResult, path: Path) -> Path:
    """Objective space (module docstring); log axes."""
    plt = _plt()
    p = result.problem
    objs = [m.text for m in p.objectives]
    pairs = list(itertools.combinations(range(len(objs)), 2))
    fig, axes = plt.subplots(1, len(pairs), figsize=(7.5 * len(pairs), 6.0), squeeze=False)
    ok = [r for r in result.rows if r.ok]
    infeasible = [r for r in result.rows if r.status == "infeasible"]
    front = list(result.front)
    for ax, (i, j) in zip(axes[0], pairs):
        keys = (objs[i], objs[j])
        if ok:
            ax.scatter(*_xy(ok, keys), s=10, color="0.7", label=f"{p.law} designs ({len(ok)} feasible)")
        if infeasible:
            ax.scatter(*_xy(infeasible, keys), s=12, marker="x", color="0.5", lw=0.8,
                       label=f"infeasible ({len(infeasible)})")
        if front:
            fx, fy = _xy(front, keys)
            order = np.argsort(fx)
            ax.plot(fx[order], fy[order], "o", color="C3", ms=5, label=f"Pareto set ({len(front)})")
            if len(pairs) == 1:
                ax.step(fx[order], fy[order], where="post", color="C3", lw=1, alpha=0.6)
            step = max(1, int(np.ceil(len(front) / MAX_LABELS)))
            for r in front[::step]:
                ax.annotate(gains_label(p, r), (r.values[keys[0]], r.values[keys[1]]), fontsize=6,
                            xytext=(4, 3), textcoords="offset points", color="C3")
        ref = [r for r in result.reference if r.ok]
        if ref:
            rx, ry = _xy(ref, keys)
            ax.plot(rx, ry, "-", color="C0", lw=1.5, label=f"passive, {REFERENCE_GAIN} sweep")
            for r in (ref[0], ref[len(ref) // 2], ref[-1]):
                ax.annotate(f"ζ={r.gains[0]:.3g}", (r.values[keys[0]], r.values[keys[1]]), fontsize=7,
                            color="C0", xytext=(4, -9), textcoords="offset points")
        for k, m in enumerate(result.marks):
            if m.row.values:
                ax.plot(m.row.values[keys[0]], m.row.values[keys[1]], "*", ms=13, color=f"C{(k + 1) % 10}",
                        mec="k", label=f"{m.label}: {gains_label(p, m.row)}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(p.objectives[i].label)
        ax.set_ylabel(p.objectives[j].label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"saq design: {p.law} on {p.params.name}, objectives {', '.join(objs)} (lower is better)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_gain_map(result: DesignResult, path: Path) -> Path:
    """Gain space coloured by each objective (module docstring)."""
    plt = _plt()
    p = result.problem
    fig, axes = plt.subplots(1, len(p.objectives), figsize=(5.5 * len(p.objectives), 4.6), squeeze=False)
    rows = list(result.rows)
    ok = [r for r in rows if r.values]
    none = [r for r in rows if not r.values]
    front_ids = {r.index for r in result.front}
    g = p.gain_names
    for ax, metric in zip(axes[0], p.objectives):
        key = metric.text
        if len(g) == 1:
            xs = np.array([r.gains[0] for r in ok])
            ys = np.array([r.values[key] for r in ok])
            order = np.argsort(xs)
            ax.plot(xs[order], ys[order], "o-", ms=3, color="0.3")
            fr = [r for r in ok if r.index in front_ids]
            ax.plot([r.gains[0] for r in fr], [r.values[key] for r in fr], "o", color="C3", label="Pareto set")
            ax.set_xlabel(g[0])
            ax.set_ylabel(metric.label)
            ax.set_yscale("log")
        else:
            xs = np.array([r.gains[0] for r in ok])
            ys = np.array([r.gains[1] for r in ok])
            cs = np.array([r.values[key] for r in ok])
            if ok:
                sc = ax.scatter(xs, ys, c=np.log10(cs), s=28, marker="s", cmap="viridis")
                fig.colorbar(sc, ax=ax, label=f"log10 {key}")
            fr = [r for r in ok if r.index in front_ids]
            ax.scatter([r.gains[0] for r in fr], [r.gains[1] for r in fr], s=40, facecolors="none",
                       edgecolors="C3", label="Pareto set")
            if none:
                ax.scatter([r.gains[0] for r in none], [r.gains[1] for r in none], marker="x", color="0.5",
                           s=20, label="no number (status)")
            ax.set_xlabel(g[0])
            ax.set_ylabel(g[1])
        logs = tuple(result.log_gains) + (False,) * len(g)
        if logs[0]:
            ax.set_xscale("log")
        if len(g) > 1 and logs[1]:
            ax.set_yscale("log")
        for k, m in enumerate(result.marks):
            x = m.row.gains[0]
            y = m.row.values.get(key, np.nan) if len(g) == 1 else m.row.gains[1]
            ax.plot(x, y, "*", ms=12, color=f"C{(k + 1) % 10}", mec="k", label=m.label)
        ax.set_title(metric.label, fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    more = f" (the first two of {len(g)} gains)" if len(g) > 2 else ""
    fig.suptitle(f"saq design: {p.law} gain map{more}", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
