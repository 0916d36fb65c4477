"""Plots of road rides (``saq road``): time histories, the PSD of x1'', metrics bars.

Each takes computed data (``saq_plant.model.road.RideHistory``, ``RideMetrics`` dicts)
and writes one PNG.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_time_history", "plot_psd", "plot_metrics_bars"]


def _plt() -> Any:
    from saq_sweep.plots.transmissibility import pyplot

    return pyplot()


def _save(fig: Any, path: Path) -> Path:
    from saq_sweep.plots.transmissibility import save_and_close

    return save_and_close(fig, path, dpi=110)


def plot_time_history(h: Any, path: Path, *, title: str = "") -> Path:
    """Road x3, body acceleration x1'', suspension deflection and tire deflection against t."""
    plt = _plt()
    fig, axes = plt.subplots(4, 1, figsize=(9.0, 8.0), sharex=True)
    for ax, y, label in zip(axes, (h.x3_m * 1e3, h.x1ddot_m_s2, h.z_m * 1e3, h.tire_m * 1e3),
                            ("road x3 (mm)", "x1'' (m/s²)", "x1 − x2 (mm)", "x2 − x3 (mm)")):
        ax.plot(h.t_s, y, lw=0.6)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def plot_psd(runs: Sequence[tuple[str, Any]], params: Any, profile: Any, speed_m_s: float, path: Path) -> Path:
    """Welch PSD of x1'' of each run, with the passive ζ = 0.25 closed form |H|² G(f) overlaid."""
    from scipy.signal import welch

    from saq_sweep.analysis.ride import PSD_SEGMENT_S, passive_acc_psd

    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.0, 5.0))
    for law, h in runs:
        dt = float(h.t_s[1] - h.t_s[0])
        f, pxx = welch(h.x1ddot_m_s2, fs=1.0 / dt, nperseg=min(len(h.t_s), int(PSD_SEGMENT_S / dt)))
        ax.loglog(f[1:], pxx[1:], lw=1.0, label=f"{law} (Welch)")
    f_cf, s_cf = passive_acc_psd(params, params.c_from_zeta(0.25), profile, speed_m_s)
    ax.loglog(f_cf, s_cf, "k--", lw=1.4, label="passive ζ = 0.25, closed form |H|²·G")
    for w in params.natural_frequencies_rad_s():
        ax.axvline(w / (2 * math.pi), color="0.8", lw=0.8)
    lo, hi = profile.n_band_cycles_m
    ax.set_xlim(lo * speed_m_s, hi * speed_m_s)
    ax.set_ylim(float(np.min(s_cf)) / 30.0, 30.0 * float(np.max(s_cf)))  # Welch's end bins fall to round-off
    ax.set_xlabel("f (Hz); grey: natural frequencies")
    ax.set_ylabel("PSD of x1'' ((m/s²)²/Hz)")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8)
    ax.set_title(f"{profile.spec.label} at {speed_m_s:g} m/s, seed {profile.seed}")
    fig.tight_layout()
    return _save(fig, path)


_BARS = (("rms_acc_wk_m_s2", "a_w (m/s²)"), ("vdv_m_s1_75", "VDV (m/s^1.75)"), ("max_susp_m", "max |z| (m)"),
         ("tire_force_ratio", "RMS tire force / static"))


def plot_metrics_bars(runs: Sequence[tuple[str, Mapping[str, float]]], path: Path) -> Path:
    """One bar per law for comfort (a_w, VDV), working space and road holding."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(_BARS), figsize=(3.0 * len(_BARS), 4.0))
    names = [law for law, _ in runs]
    for ax, (key, label) in zip(axes, _BARS):
        ax.bar(np.arange(len(runs)), [m[key] for _, m in runs], color="tab:blue")
        ax.set_xticks(np.arange(len(runs)), names, rotation=60, ha="right", fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)
