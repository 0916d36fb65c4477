"""Reproduce the thesis figures (Rengarajan 1991, Chapters 3-4 and Appendix 1).

A registry ``FIGURES`` maps a thesis figure id (``"3.2a"``, ``"4.23"``, ``"A.7"``) to a
``FigureSpec``: what to compute (preset, guide friction, laws with gains, frequency grid,
amplitude) and which panel to draw.  Computing is separate from plotting:

* ``compute_figure(spec, cache) -> FigureData`` runs (or takes from ``cache``) the sweeps
  and steady-state histories the figure needs;
* ``plot_figure(data, path)`` draws one PNG.

``saq_sweep.thesis.reproduce.run_all(out_dir, jobs)`` computes every distinct sweep once (cache key: preset,
friction, law, gains, damper model, zero-finder, grid, amplitude -- so e.g. Figs. 3.6-3.8
and 3.25-3.27 share one type-1 sweep), in parallel across processes, then plots all
figures in parallel, evaluates ``saq_sweep.thesis.findings`` and writes ``report.md`` /
``report.html``.

Grids: Chapter 3 (``chalasani``, Table 3.1): 0.1-150 rad/s, A = 10 mm (the Chapter 3
laws are homogeneous, so A only scales).  Chapter 4 rig (Table 4.1): 0.1-10 Hz
(0.63-62.8 rad/s), 12.7 mm peak-to-peak, i.e. A = 6.35 mm (bilinear dampers and dry
friction make A matter).  Figs. 4.4-4.6 are part of §4.3 ("Analytical study using the
SA-type 4 suspension", "0.5 inch peak-to-peak ... 0.1 to 10 Hz"), i.e. the rig preset
with constant zeta values.  Vehicle (§4.5): 0.1-20 Hz so that the wheel-hop frequency
(about 67 rad/s) is inside the plot, A = 6.35 mm (not stated in the thesis).
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from saq_controller.laws import default_gains, gains_text, law_class
from saq_plant.model.signals import product_unit

__all__ = [
    "Curve",
    "SweepKey",
    "HistoryKey",
    "FigureSpec",
    "FigureData",
    "FIGURES",
    "CH3_GRID",
    "RIG_GRID",
    "VEHICLE_GRID",
    "compute_figure",
    "plot_figure",
    "figure_filename",
    "grid",
    "params_for",
]

CH3_A_M = 0.01
RIG_A_M = 0.0127 / 2.0
CH3_GRID = (0.1, 150.0, 36)
RIG_GRID = (0.2 * math.pi, 20.0 * math.pi, 32)
VEHICLE_GRID = (0.2 * math.pi, 40.0 * math.pi, 32)
#: Fixed integration grid of the zero-finder study (Figs. 3.19-3.24).
ZF_STEPS = 64


# ----------------------------------------------------------------------------- keys


@dataclass(frozen=True)
class Curve:
    """One law with its gains (the label is not part of the cache key).

    ``damper``: Table A.4 model -- passive: "firm" / "normal" / "soft"; type 4: "firm/soft"
    (on = firm, off = soft), at ``capacity`` (Figs. 4.10-4.21).
    """

    law: str
    gains: tuple[tuple[str, float], ...] = ()
    damper: str | None = None
    capacity: float = 1.0
    zero_finder: str = "exact"
    steps_per_period: int | None = None
    #: extra ``steady_state`` options, e.g. (("newton", False), ("tol", 1e-3), ("max_periods", 25))
    opts: tuple[tuple[str, Any], ...] = ()
    label: str = field(default="", compare=False)

    def solver_kwargs(self) -> dict[str, Any]:
        kw: dict[str, Any] = {"zero_finder": self.zero_finder}
        if self.steps_per_period is not None:
            kw["steps_per_period"] = self.steps_per_period
        kw.update(dict(self.opts))
        return kw

    def choice(self) -> Any:
        """The law as a ``saq_controller.laws.LawChoice``.  ``damper`` "on/off" names
        the fixed settings of a two-stage law (type 4: "firm/soft", its ``table_a4``)."""
        from saq_controller.laws import LawChoice, law_class

        damper = self.damper or ""
        if "/" in damper:
            fixed = "/".join(str(s) for s in law_class(self.law).table_a4.values())
            if damper != fixed:
                raise ValueError(f"damper: {self.law} switches {fixed}, not {damper}")
            damper = damper.split("/")[0]
        return LawChoice(self.law, self.gains, damper, self.capacity)

    def make(self, params: Any) -> Any:
        return self.choice().build(params)


def params_for(preset_name: str, friction_N: float) -> Any:
    from saq_plant.model.params import preset

    p = preset(preset_name)
    return p.with_friction(friction_N) if friction_N else p


def grid(spec: tuple[float, float, int]) -> tuple[float, ...]:
    start, stop, n = spec
    return tuple(float(w) for w in np.geomspace(start, stop, n))


@dataclass(frozen=True)
class SweepKey:
    preset: str
    curve: Curve
    omegas: tuple[float, ...]
    amplitude_m: float
    friction_N: float = 0.0

    def compute(self) -> Any:
        from saq_plant.model.steady import sweep

        p = params_for(self.preset, self.friction_N)
        kw = self.curve.solver_kwargs()
        return sweep(p, self.curve.make(p), self.omegas, self.amplitude_m, label=self.curve.label, **kw)

    def cost(self) -> float:
        # scheduling weight: switching laws cost more periods and events than passive
        c = law_class(self.curve.law).kind.schedule_cost
        if self.friction_N:
            c *= 3.0
        if self.curve.zero_finder == "none":
            c *= 8.0
        return c * len(self.omegas)


@dataclass(frozen=True)
class SettledSweepKey(SweepKey):
    """Like ``SweepKey`` for the approximate zero-finders of Figs. 3.19-3.24.

    Without an exact zero-finder the switching instants snap to the fixed grid; the
    response may then never repeat from period to period.  Each frequency is solved by
    ``steady_state`` with the same 1e-6 criterion as the exact runs but at most
    ``periods`` periods: a frequency that does not settle is reported ``not_converged``
    with no numbers (which is itself a finding: the approximate solution is not even
    periodic there).
    """

    periods: int = 40  # the findings quote this bound

    def compute(self) -> Any:
        from saq_plant.model.steady import Transmissibility, steady_state

        p = params_for(self.preset, self.friction_N)
        law = self.curve.make(p)
        out = [
            steady_state(p, law, w, self.amplitude_m, zero_finder=self.curve.zero_finder,
                         steps_per_period=self.curve.steps_per_period, max_periods=self.periods)
            for w in self.omegas
        ]
        return Transmissibility.from_results(out, label=self.curve.label)

    def cost(self) -> float:
        return 2.0 * self.periods * len(self.omegas) / 10.0


@dataclass(frozen=True)
class HistoryKey:
    """One steady-state period with its time history (Figs. 3.3-3.5, 3.13-3.15)."""

    preset: str
    curve: Curve
    omega_rad_s: float
    amplitude_m: float
    friction_N: float = 0.0

    def compute(self) -> Any:
        from saq_plant.model.steady import steady_state

        p = params_for(self.preset, self.friction_N)
        kw = self.curve.solver_kwargs()
        return steady_state(p, self.curve.make(p), self.omega_rad_s, self.amplitude_m, history=True, **kw)

    def cost(self) -> float:
        return 3.0


def sweep_key(preset: str, curve: Curve, omegas: tuple[float, ...], amplitude_m: float,
              friction_N: float = 0.0) -> SweepKey:
    """The cache key of one curve: approximate zero-finders use ``SettledSweepKey``."""
    cls = SettledSweepKey if curve.zero_finder != "exact" else SweepKey
    return cls(preset, curve, omegas, amplitude_m, friction_N)


# ----------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class FigureSpec:
    fig_id: str
    caption: str
    kind: str  # "transmissibility" | "history" | "damper"
    preset: str = "chalasani"
    curves: tuple[Curve, ...] = ()
    grid: tuple[float, float, int] | tuple[float, ...] = CH3_GRID
    amplitude_m: float = CH3_A_M
    friction_N: float = 0.0
    panel: str = "T_acc"
    freq_ratio: float = 1.0  # history: omega / omega1
    damper_mode: str = ""  # damper: firm / normal / soft

    def sweep_keys(self) -> list[SweepKey]:
        if self.kind != "transmissibility":
            return []
        om = grid(self.grid) if len(self.grid) == 3 and isinstance(self.grid[2], int) else tuple(self.grid)
        return [sweep_key(self.preset, c, om, self.amplitude_m, self.friction_N) for c in self.curves]

    def history_keys(self) -> list[HistoryKey]:
        if self.kind != "history":
            return []
        w = self.freq_ratio * params_for(self.preset, 0.0).omega1_rad_s
        return [HistoryKey(self.preset, c, w, self.amplitude_m, self.friction_N) for c in self.curves]


@dataclass
class FigureData:
    spec: FigureSpec
    runs: tuple[Any, ...] = ()  # Transmissibility, labelled
    histories: tuple[Any, ...] = ()  # SteadyState with history
    natural_frequencies_rad_s: tuple[float, ...] = ()
    damper_result: Any = None


def figure_filename(fig_id: str) -> str:
    """``"3.2a"`` -> ``fig_3_2a.png``; ``"A.7"`` -> ``fig_A_7.png``."""
    return "fig_" + fig_id.replace(".", "_") + ".png"


# Curves ------------------------------------------------------------------------------


def _passive(z: float, label: str | None = None) -> Curve:
    return Curve("passive", (("zeta", z),), label=label or f"passive ζ={z:g}")


# The Fig. 3.25 settings: the registry's defaults (``default_gains``).
T1 = Curve("type1", default_gains("type1"), label=f"SA type 1 {gains_text('type1')}")
T2S_REF = Curve("type2star", default_gains("type2star"), label=f"SA type 2* {gains_text('type2star')}")
T3_1 = Curve("type3", default_gains("type3"), label=f"SA type 3 {gains_text('type3')}")
P025 = _passive(0.25)


def _t2s(z: float, z0: float) -> Curve:
    return Curve("type2star", (("zeta", z), ("zeta0", z0)), label=f"SA type 2* ζ={z:g} ζ₀={z0:g}")


def _t3(a: float) -> Curve:
    return Curve("type3", (("alpha", a),), label=f"SA type 3 α={a:g}")


_BANDS = {
    "low": (0.15, 0.3, 0.5, 0.7),
    "n1": (0.85, 1.0, 1.18),
    "n2": (0.85, 1.0, 1.18),
    "high": (1.6, 2.5),
}


def probe_omegas(preset_name: str = "chalasani") -> tuple[tuple[float, ...], dict[str, slice]]:
    """The probe frequencies and the slice of each band."""
    wn1, wn2 = params_for(preset_name, 0.0).natural_frequencies_rad_s()
    parts = [
        ("low", [f * wn1 for f in _BANDS["low"]]),
        ("n1", [f * wn1 for f in _BANDS["n1"]]),
        ("mid", list(np.geomspace(2 * wn1, wn2 / 2, 4))),
        ("n2", [f * wn2 for f in _BANDS["n2"]]),
        ("high", [f * wn2 for f in _BANDS["high"]]),
    ]
    om: list[float] = []
    sl: dict[str, slice] = {}
    for name, ws in parts:
        sl[name] = slice(len(om), len(om) + len(ws))
        om.extend(float(w) for w in ws)
    return tuple(om), sl


#: Extra ``steady_state`` options of the approximate zero finders: none -- they are solved
#: with the exact runs' 1e-6 criterion, within ``SettledSweepKey.periods`` periods.
ZF_OPTS: tuple[tuple[str, Any], ...] = ()


def zf_curve(base: Curve, zf: str, name: str | None = None) -> Curve:
    """``base`` solved on the fixed grid of Figs. 3.19-3.24 with zero-finder ``zf``."""
    return dataclasses.replace(base, zero_finder=zf, steps_per_period=ZF_STEPS,
                               opts=() if zf == "exact" else ZF_OPTS,
                               label=f"{base.label}, zero-finder {name or zf} ({ZF_STEPS} steps/period)")


def zf_grid() -> tuple[float, ...]:
    """Frequencies of the zero-finder study: 0.1, 0.25, 0.5 rad/s and the findings' probes."""
    return (0.1, 0.25, 0.5) + probe_omegas("chalasani")[0]


_zf = zf_curve


def _rig_set(cap: float) -> tuple[Curve, ...]:
    pct = f" ({cap:.0%})" if cap != 1.0 else ""
    return tuple(
        [Curve("passive", damper=m, capacity=cap, label=f"passive {m}{pct}") for m in ("firm", "normal", "soft")]
        + [Curve("type4", damper="firm/soft", capacity=cap, label=f"SA type 4 firm/soft{pct}")]
    )


_PANEL_WORD = {"T_acc": "sprung mass maximum bounce acceleration", "T_susp": "maximum suspension deflection",
               "T_tire": "maximum tire deflection"}


def _build_registry() -> dict[str, FigureSpec]:
    R: dict[str, FigureSpec] = {}

    def tr(fid: str, caption: str, curves: Sequence[Curve], panel: str, **kw: Any) -> None:
        R[fid] = FigureSpec(fid, caption, "transmissibility", curves=tuple(curves), panel=panel, **kw)

    passive3 = [_passive(1.0, "passive high ζ=1.0"), _passive(0.25, "passive medium ζ=0.25"),
                _passive(0.05, "passive low ζ=0.05")]
    for letter, panel in zip("abc", ("T_acc", "T_susp", "T_tire")):
        tr(f"3.2{letter}", f"Influence of damping on the {_PANEL_WORD[panel]} for a passive suspension",
           passive3, panel)
    for fid, law, curve in (("3.3", 1, T1), ("3.13", 3, T3_1)):
        base = int(fid.split(".")[1])
        for i, ratio in enumerate((0.5, 1.0, 5.0)):
            R[f"3.{base + i}"] = FigureSpec(
                f"3.{base + i}", f"Steady-state response of an SA-type {law} system for ω/ω₁ = {ratio:g}",
                "history", curves=(curve,), freq_ratio=ratio)
    for fid, panel in (("3.6", "T_acc"), ("3.7", "T_tire"), ("3.8", "T_susp")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for passive and SA-type 1 suspensions", [P025, T1], panel)
    for num, panel in (("3.10", "T_acc"), ("3.11", "T_tire"), ("3.12", "T_susp")):
        for letter, z0 in zip("abc", (0.08, 0.16, 0.24)):
            tr(f"{num}{letter}", f"Comparison of the {_PANEL_WORD[panel]} for passive and SA-type 2* "
               f"(ζ₀ = {z0:g}) suspensions", [P025] + [_t2s(z, z0) for z in (0.25, 0.707, 1.0)], panel)
    for fid, panel in (("3.16", "T_acc"), ("3.17", "T_tire"), ("3.18", "T_susp")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for passive and SA-type 3 suspensions",
           [P025] + [_t3(a) for a in (0.5, 0.75, 1.0)], panel)
    for first, law, base in ((19, 1, T1), (22, 3, T3_1)):
        curves = [_zf(base, "exact", "exact"), _zf(base, "secant", "secant (Eq. 2.14)"), _zf(base, "none", "none")]
        for i, panel in enumerate(("T_acc", "T_tire", "T_susp")):
            tr(f"3.{first + i}", f"Influence of a zero-finder on the {_PANEL_WORD[panel]} in an SA-type {law} "
               "suspension", curves, panel, grid=zf_grid())
    for fid, panel in (("3.25", "T_acc"), ("3.26", "T_susp"), ("3.27", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for passive (ζ = 0.25), SA-type 1 (ζ = 0.707), "
           "SA-type 2* (ζ = 0.707, ζ₀ = 0.16) and SA-type 3 (α = 1.0) suspensions", [P025, T1, T2S_REF, T3_1], panel)

    rig = {"preset": "rig", "grid": RIG_GRID, "amplitude_m": RIG_A_M}
    t4z = Curve("type4", default_gains("type4"), label=f"SA type 4 {gains_text('type4')}")  # Fig. 4.4
    for fid, panel in (("4.4", "T_acc"), ("4.5", "T_susp"), ("4.6", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} of passive and SA-type 4 (ζ_on = 0.707, ζ_off = 0.05) "
           "suspensions (rig, Table 4.1)", passive3 + [t4z], panel, **rig)
    for fid, panel in (("4.7", "T_acc"), ("4.8", "T_susp"), ("4.9", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for firm, normal, soft, and SA-type 4 suspensions "
           "(rig, 100 % damping capacity)", _rig_set(1.0), panel, **rig)
    n = 10
    for panel in ("T_acc", "T_susp", "T_tire"):
        for cap in (0.75, 0.5, 0.25):
            tr(f"4.{n}", f"Comparison of the {_PANEL_WORD[panel]} for firm, normal, soft, and SA-type 4 suspensions "
               f"at {cap:.0%} of the damping capacity", _rig_set(cap), panel, **rig)
            n += 1
    t4caps = [Curve("type4", damper="firm/soft", capacity=c, label=f"SA type 4 firm/soft at {c:.0%}")
              for c in (1.0, 0.75, 0.5, 0.25)]
    for fid, panel in (("4.19", "T_acc"), ("4.20", "T_susp"), ("4.21", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} of SA-type 4 suspension at different damping capacities",
           t4caps, panel, **rig)
    for fid, panel in (("4.23", "T_acc"), ("4.29", "T_susp"), ("4.35", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for firm, normal, soft and SA-type 4 suspensions using "
           "the modified analytical model (8.6 N guide friction, Eqs. 5.2-5.4)", _rig_set(1.0), panel,
           friction_N=8.6, **rig)
    for fid, panel in (("4.40", "T_acc"), ("4.41", "T_susp"), ("4.42", "T_tire")):
        tr(fid, f"Comparison of the {_PANEL_WORD[panel]} for SA-type 4 suspension with firm, normal and soft type "
           "suspensions, quarter-car model of a typical road vehicle (§4.5)", _rig_set(1.0), panel,
           preset="vehicle", grid=VEHICLE_GRID, amplitude_m=RIG_A_M)
    for fid, mode in (("A.7", "firm"), ("A.8", "normal"), ("A.9", "soft")):
        R[fid] = FigureSpec(fid, f"Damping characteristics of the {mode} mode: Tables A.1-A.3 measurements, "
                            "least-squares bilinear fit and Table A.4", "damper", damper_mode=mode)
    return R


FIGURES: Mapping[str, FigureSpec] = _build_registry()


# ----------------------------------------------------------------------------- compute


def _get(cache: dict[Any, Any] | None, key: Any) -> Any:
    if cache is not None and key in cache:
        return cache[key]
    value = key.compute()
    if cache is not None:
        cache[key] = value
    return value


def compute_figure(spec: FigureSpec, cache: dict[Any, Any] | None = None) -> FigureData:
    """Everything ``plot_figure`` needs for ``spec``; sweeps come from ``cache`` when there."""
    if spec.kind == "damper":
        from saq_sweep.thesis import damper_fit
        key = "damper_fit"
        if cache is not None and key in cache:
            res = cache[key]
        else:
            res = damper_fit.compare_with_table()
            if cache is not None:
                cache[key] = res
        return FigureData(spec, damper_result=res)
    nat = tuple(params_for(spec.preset, 0.0).natural_frequencies_rad_s())
    if spec.kind == "history":
        hs = tuple(_get(cache, k) for k in spec.history_keys())
        return FigureData(spec, histories=hs, natural_frequencies_rad_s=nat)
    runs = []
    for key in spec.sweep_keys():
        r = _get(cache, key)
        label = key.curve.label
        if isinstance(key, SettledSweepKey):
            n_np = sum(1 for st in r.status if st != "converged")
            if n_np:
                label += f"; {n_np}/{len(r.status)} not periodic within {key.periods} periods"
        runs.append(dataclasses.replace(r, label=label))
    return FigureData(spec, runs=tuple(runs), natural_frequencies_rad_s=nat)


# ----------------------------------------------------------------------------- plot


def _title(spec: FigureSpec) -> str:
    if spec.kind == "damper":
        return f"Fig. {spec.fig_id}: {spec.caption}"
    where = {"chalasani": "Table 3.1 quarter car", "rig": "rig, Table 4.1", "vehicle": "vehicle, §4.5"}[spec.preset]
    extra = f", guide friction {spec.friction_N:g} N" if spec.friction_N else ""
    amp = f"A = {spec.amplitude_m * 1e3:g} mm"
    import textwrap

    text = "\n".join(textwrap.wrap(f"Fig. {spec.fig_id}: {spec.caption}", 80))
    return f"{text}\n[{where}{extra}, {amp}]"


def _plot_history(data: FigureData, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from saq_sweep.plots.transmissibility import save_figure_atomic

    spec = data.spec
    ss = data.histories[0]
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 9.0), sharex=True)
    if ss.history is None:
        axes[0].text(0.5, 0.5, f"no steady state: {ss.status} {ss.reason}", transform=axes[0].transAxes,
                     ha="center")
    else:
        h = ss.history
        T = 2 * math.pi / h.omega_rad_s
        t = h.t_s / T
        phi_unit = product_unit(law_class(spec.curves[0].law).factors)
        rows = (
            (axes[0], [(h.x1ddot_m_s2, r"$\ddot x_1$", "C0")], r"$\ddot x_1$  [m/s²]"),
            (axes[1], [(h.vr_m_s, r"$v_r = \dot x_1 - \dot x_2$", "C1")], r"$v_r$  [m/s]"),
            (axes[2], [(h.phi, r"$\Phi$", "C2")], rf"condition $\Phi$  [{phi_unit}]"),
            (axes[3], [(h.fd_N, r"$F_d$", "C3"), (h.fd_ref_N, r"$F_d^*$ (active reference)", "k"),
                       (h.rf_N, r"$R_f = m_1\ddot x_1 + K_1 z$", "C4")], "force  [N]"),
        )
        for ax, series, ylabel in rows:
            for y, lab, col in series:
                ls = "--" if col == "k" else "-"
                ax.plot(t, y, ls, color=col, lw=1.2 if col != "k" else 0.9, label=lab)
            ax.axhline(0.0, color="0.7", lw=0.6)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            # Lock-up intervals (vr held at 0 by the damper, §2.5)
            lk = np.asarray(h.locked, dtype=bool)
            if lk.any():
                edges = np.flatnonzero(np.diff(np.r_[0, lk.astype(int), 0]))
                for a, b in zip(edges[::2], edges[1::2]):
                    ax.axvspan(t[a], t[min(b, len(t) - 1)], color="orange", alpha=0.25, lw=0)
            if len(series) > 1 or ax is axes[0]:
                ax.legend(fontsize=7, loc="upper right")
        lock = float(np.mean(h.locked)) if len(h.locked) else 0.0
        axes[0].set_title(f"ω = {h.omega_rad_s:.3g} rad/s (ω/ω₁ = {spec.freq_ratio:g}), {spec.curves[0].label}; "
                          f"shaded: lock-up ({ss.lockup_fraction:.0%} of the period)", fontsize=8, loc="left")
        axes[-1].set_xlabel("time t / T  (one steady-state period)")
    fig.suptitle(_title(spec), fontsize=9)
    fig.tight_layout()
    out = save_figure_atomic(fig, path)
    plt.close(fig)
    return out


def plot_figure(data: FigureData, path: str | os.PathLike[str]) -> Path:
    """Draw ``data`` to the PNG ``path`` (written atomically)."""
    path = Path(path)
    spec = data.spec
    if spec.kind == "damper":
        from saq_sweep.thesis import damper_fit
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
        try:
            (png,) = damper_fit.plot_damper_characteristics(data.damper_result, tmp, modes=(spec.damper_mode,))
            os.replace(png, path)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return path
    if spec.kind == "history":
        return _plot_history(data, path)
    from saq_sweep.plots.transmissibility import plot_transmissibility

    return plot_transmissibility(list(data.runs), path, natural_frequencies_rad_s=data.natural_frequencies_rad_s,
                                 title=_title(spec), panels=(spec.panel,))
