"""Plots (matplotlib, Agg): computing is elsewhere; these functions only draw data objects."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["plot_transmissibility", "draw_transmissibility", "save_figure_atomic", "draw_overlay", "plot_overlay"]

PANELS = (
    ("T_acc", r"$|\ddot x_1 / \dot x_3|$  [1/s]", "sprung mass acceleration"),
    ("T_susp", r"$|(x_1 - x_2) / \dot x_3|$  [s]", "suspension deflection"),
    ("T_tire", r"$|(x_2 - x_3) / \dot x_3|$  [s]", "tire deflection"),
)


#: x-axis label of every transmissibility plot.
OMEGA_LABEL = r"excitation frequency $\omega$  [rad/s]"
_PANEL_TITLES = {attr: name for attr, _, name in PANELS}


def pyplot() -> "object":
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_and_close(fig: "object", path: Path, dpi: int = 120) -> Path:
    """``save_figure_atomic``, then the figure is closed (its memory freed)."""
    out = save_figure_atomic(fig, path, dpi=dpi)
    pyplot().close(fig)  # type: ignore[attr-defined]
    return out


def save_figure_atomic(fig: "object", path: Path, dpi: int = 120) -> Path:
    """Save a matplotlib figure through a temporary file and a rename; the saved area is
    the drawn one (``bbox_inches="tight"``), so a legend below the axes is kept."""
    from saq_plant.shared.atomic import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or "png", bbox_inches="tight")  # type: ignore[attr-defined]
    return path


def legend_below(axes: "object") -> None:
    """The legend of the top panel's entries, in two columns under the bottom panel's
    axis label, where it covers no curve (a legend inside a panel of ten entries hid
    the top panel's resonances)."""
    handles, labels = axes[0, 0].get_legend_handles_labels()  # type: ignore[index]
    if handles:
        axes[-1, 0].legend(handles, labels, fontsize=7, ncol=2, loc="upper center",  # type: ignore[index]
                           bbox_to_anchor=(0.5, -0.2), frameon=False)


def plot_transmissibility(
    runs: Sequence["object"],
    path: Path,
    *,
    natural_frequencies_rad_s: Sequence[float] = (),
    title: str = "",
    panels: Sequence[str] = ("T_acc", "T_susp", "T_tire"),
    markers: Sequence["object"] = (),
) -> Path:
    """:func:`draw_transmissibility`, saved to ``path`` and closed."""
    fig = draw_transmissibility(runs, natural_frequencies_rad_s=natural_frequencies_rad_s, title=title,
                                panels=panels, markers=markers)
    return save_and_close(fig, path)


def draw_transmissibility(
    runs: Sequence["object"],
    *,
    natural_frequencies_rad_s: Sequence[float] = (),
    title: str = "",
    panels: Sequence[str] = ("T_acc", "T_susp", "T_tire"),
    markers: Sequence["object"] = (),
) -> "object":
    """The thesis' transmissibility panels (Fig. 3.2 style), log-log, one line per run.

    ``runs`` are ``Transmissibility`` objects; their ``label`` names law and gains.
    Points whose status is not ``converged`` are left out (drawn as gaps) and marked.
    ``markers``: runs drawn as markers only, ``markers[i]`` in the colour of ``runs[i]``
    (e.g. the node graph's frequencies on the ideal engine's dense curves).  The natural
    frequencies are dotted vertical lines in every panel, labelled ("ω1 = 7.78") as
    ticks on a top axis of the first panel: matplotlib places that panel's title above
    them, so a label never runs into a title.  The caller saves and closes the figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [p for p in PANELS if p[0] in panels]
    fig, axes = plt.subplots(len(chosen), 1, figsize=(7.0, 3.0 * len(chosen)), sharex=True, squeeze=False)
    colors: list[str] = []
    for ax, (attr, ylabel, name) in zip(axes[:, 0], chosen):
        for run in runs:
            w = np.asarray(run.omega_rad_s)  # type: ignore[attr-defined]
            y = np.asarray(getattr(run, attr), dtype=float)
            ok = np.array([s == "converged" for s in run.status], dtype=bool)  # type: ignore[attr-defined]
            y_plot = np.where(ok, y, np.nan)
            (line,) = ax.loglog(w, y_plot, label=run.label)  # type: ignore[attr-defined]
            colors.append(line.get_color())
            if (~ok).any():
                # A rug along the bottom of the axes (axes coordinates): no value is implied.
                ax.plot(w[~ok], np.full((~ok).sum(), 0.03), "x", color=line.get_color(),
                        transform=ax.get_xaxis_transform(), clip_on=False,
                        label=f"{run.label}: no steady state")  # type: ignore[attr-defined]
        for color, mrun in zip(colors, markers):
            w = np.asarray(mrun.omega_rad_s)  # type: ignore[attr-defined]
            ok = np.array([s == "converged" for s in mrun.status], dtype=bool)  # type: ignore[attr-defined]
            y = np.asarray(getattr(mrun, attr), dtype=float)
            ax.loglog(w[ok], y[ok], "o", ms=4, mfc="none", color=color,
                      label=mrun.label)  # type: ignore[attr-defined]
        colors.clear()
        for wn in natural_frequencies_rad_s:
            ax.axvline(wn, color="0.6", ls=":", lw=1)
        ax.set_ylabel(ylabel)
        ax.set_title(name, fontsize=9, loc="left")
        ax.grid(True, which="both", alpha=0.3)
    if len(natural_frequencies_rad_s):
        from matplotlib.ticker import NullLocator

        top = axes[0, 0].secondary_xaxis("top")
        top.set_xticks(list(natural_frequencies_rad_s),
                       labels=[f"ω{i + 1} = {wn:.3g}" for i, wn in enumerate(natural_frequencies_rad_s)])
        top.xaxis.set_minor_locator(NullLocator())  # a log axis would add its own
        top.tick_params(axis="x", labelsize=7, labelcolor="0.4", color="0.6", length=3)
    axes[-1, 0].set_xlabel(OMEGA_LABEL)
    legend_below(axes)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def draw_overlay(data: "object") -> "object":
    """The figure of a ``saq plot`` overlay (``saq_sweep.plots.csv_overlay.Overlay``): one
    panel per y column, stacked, sharing x; one line, marker set or bar group per series,
    in the style of :func:`plot_transmissibility` (gaps where a row did not converge).
    The caller saves (:func:`save_figure_atomic`) and closes it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = data.panels  # type: ignore[attr-defined]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.0, 3.0 * len(panels)), sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        if data.style == "bar":  # type: ignore[attr-defined]
            cats = list(dict.fromkeys(c for s in panel.series for c in s.x))
            width = 0.8 / max(1, len(panel.series))
            for k, s in enumerate(panel.series):
                pos = [cats.index(c) + (k - (len(panel.series) - 1) / 2) * width for c in s.x]
                ax.bar(pos, s.y, width=width, label=s.label)
            ax.set_xticks(range(len(cats)), cats, rotation=30 if len(cats) > 4 else 0, ha="right" if len(cats) > 4 else "center")
        else:
            fmt = "o" if data.style == "scatter" else "-"  # type: ignore[attr-defined]
            for s in panel.series:
                (line,) = ax.plot(s.x, s.y, fmt, ms=4, label=s.label)
                if s.gaps:
                    bad = np.isnan(s.y)
                    ax.plot(np.asarray(s.x)[bad], np.full(int(bad.sum()), 0.03), "x", color=line.get_color(),
                            transform=ax.get_xaxis_transform(), clip_on=False, label=f"{s.label}: no steady state")
            if data.logx:  # type: ignore[attr-defined]
                ax.set_xscale("log")
        if data.logy:  # type: ignore[attr-defined]
            ax.set_yscale("log")
        ax.set_ylabel(panel.ylabel)
        ax.set_title(_PANEL_TITLES.get(panel.column, ""), fontsize=9, loc="left")
        ax.grid(True, which="both", alpha=0.3)
    axes[-1, 0].set_xlabel(data.xlabel)  # type: ignore[attr-defined]
    legend_below(axes)
    fig.tight_layout()
    return fig


def plot_overlay(data: "object", path: Path) -> Path:
    """:func:`draw_overlay`, saved atomically to ``path`` (png, pdf or svg by its suffix)."""
    import matplotlib.pyplot as plt

    fig = draw_overlay(data)
    try:
        return save_figure_atomic(fig, path)
    finally:
        plt.close(fig)
