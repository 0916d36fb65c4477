"""Time-history and Lissajous plots (matplotlib, Agg); computing is elsewhere.

* :func:`plot_time_history` -- the stacked steady-state panels of Figs. 3.3-3.5 for a
  :class:`saq_plant.model.steady.TimeHistory`: x1'', relative velocity vr, condition
  function Φ, damper force F_d with the active reference F_d*, and the resultant R_f.
* :func:`plot_lissajous` -- damper force vs displacement (Figs. A.3-A.6).

Both write PNGs atomically (:func:`saq_sweep.plots.transmissibility.save_figure_atomic`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.plots.transmissibility import save_figure_atomic

__all__ = ['plot_time_history', 'plot_lissajous', 'HISTORY_PANELS']

#: (attribute(s), y label) of the Figs. 3.3-3.5 panels, top to bottom.
HISTORY_PANELS = (
    (('x1ddot_m_s2',), r"sprung acceleration $\ddot x_1$  [m/s²]"),
    (('vr_m_s',), r"relative velocity $v_r = \dot x_1 - \dot x_2$  [m/s]"),
    (('phi',), r"condition function $\Phi$  [m²/s²]"),
    (('fd_N', 'fd_ref_N'), r"damper force $F_d$, $F_d^*$  [N]"),
    (('rf_N',), r"resultant $R_f = m_1\ddot x_1 + K_1(x_1 - x_2)$  [N]"),
)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def plot_time_history(hist: Any, path: str | Path, *, title: str = '') -> Path:
    """Stacked panels of one steady-state period (Figs. 3.3-3.5) -> PNG at ``path``.

    ``hist`` is a :class:`saq_plant.model.steady.TimeHistory` (or any object with its
    attributes).  The time axis is in s and also in periods ωt/2π on top.
    Lock-up intervals (``hist.locked``) are shaded; a panel whose data are all
    non-finite says so instead of drawing.
    """
    plt = _pyplot()
    t = np.asarray(hist.t_s, dtype=float)
    n = len(HISTORY_PANELS)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.9 * n + 0.8), sharex=True, squeeze=False)
    locked = np.asarray(getattr(hist, 'locked', np.zeros(len(t), bool)), dtype=bool)
    for ax, (attrs, ylabel) in zip(axes[:, 0], HISTORY_PANELS):
        drew = False
        for attr, style in zip(attrs, ('-', '--')):
            y = np.asarray(getattr(hist, attr), dtype=float)
            if y.shape != t.shape or not np.isfinite(y).any():
                continue
            lab = {'fd_N': r'$F_d$', 'fd_ref_N': r'$F_d^*$'}.get(attr)
            ax.plot(t, y, style, lw=1.2, label=lab)
            drew = True
        if not drew:
            ax.text(0.5, 0.5, 'not available', ha='center', va='center', transform=ax.transAxes, color='0.4')
        if locked.any() and len(t) == len(locked):
            ax.fill_between(t, 0, 1, where=locked, transform=ax.get_xaxis_transform(),
                            color='0.85', step='mid', lw=0, label=None)
        ax.axhline(0.0, color='0.6', lw=0.6)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, alpha=0.3)
        if len(attrs) > 1 and drew:
            ax.legend(fontsize=7, loc='upper right')
    axes[-1, 0].set_xlabel('time t  [s]')
    w = float(getattr(hist, 'omega_rad_s', math.nan))
    if math.isfinite(w) and w > 0:
        top = axes[0, 0].secondary_xaxis(
            'top', functions=(lambda x: x * w / (2 * math.pi), lambda p: p * 2 * math.pi / w))
        top.set_xlabel(r'$\omega t / 2\pi$  [periods]', fontsize=8)
    head = title or (f'steady-state response, ω = {w:.4g} rad/s' if math.isfinite(w) else 'steady-state response')
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    out = save_figure_atomic(fig, Path(path))
    plt.close(fig)
    return out


def plot_lissajous(displacement_m: Any, force_N: Any, path: str | Path, label: str = '') -> Path:
    """Damper force vs displacement over (at least) one period (Figs. A.4-A.6) -> PNG.

    ``displacement_m``: damper stroke, e.g. suspension deflection x1 - x2 [m] (drawn
    in mm); ``force_N``: damper force [N].  ``label`` titles the plot.
    """
    x = np.asarray(displacement_m, dtype=float).reshape(-1)
    f = np.asarray(force_N, dtype=float).reshape(-1)
    if x.shape != f.shape:
        raise ValueError(f'displacement_m and force_N differ in length ({x.size} vs {f.size})')
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ok = np.isfinite(x) & np.isfinite(f)
    if ok.any():
        ax.plot(x[ok] * 1e3, f[ok], '-', lw=1.3)
        ax.plot(x[ok][:1] * 1e3, f[ok][:1], 'o', ms=4, color='C3', label='start of period')
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, 'no data', ha='center', va='center', transform=ax.transAxes)
    ax.axhline(0.0, color='0.6', lw=0.6)
    ax.axvline(0.0, color='0.6', lw=0.6)
    ax.set_xlabel('displacement $x_1 - x_2$  [mm]')
    ax.set_ylabel('damper force $F_d$  [N]')
    ax.set_title(label or 'damper force vs displacement', fontsize=9)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    out = save_figure_atomic(fig, Path(path))
    plt.close(fig)
    return out
