"""Every law on ISO 8608 roads: comfort against road holding, and the thesis laws'
ranking on roads against their ranking in the transmissibility sweeps.

``road_study`` rides each law of ``compare.COMPARE_CASES`` (semi-active laws, passive
zeta = 0.25, the active LQR bound) over one seeded profile per class at each speed with
the exact engine (``saq_plant.model.road.ride``) and condenses each ride with
``ride.ride_metrics``.

Why a road ranking can differ from a transmissibility ranking.  ISO 8608's
G_d(n) ~ n^-2 is a *white* base-velocity spectrum at any speed (G_v(f) = (2 pi)^2 G_d(n0)
n0^2 V, flat in f), and T_acc is defined per unit input velocity (A w).  For a linear
car the weighted road RMS is therefore exactly sqrt(G_v / (2 pi) x integral Wk^2 T^2 dw)
with T the harmonic transmissibility -- :func:`sweep_road_rms`, the sweep's prediction.
For a semi-active law superposition fails: the damper switches on the sum of all
harmonics at once, not on each one, so the road response is not the combination of
the harmonic responses, and the two rankings may disagree.  Classes only scale: every
law here is positively homogeneous (F* linear, ranges linear in vr), so a class up (x4
in G_d) doubles every RMS of a given seed exactly -- the ranking is the same on every
class (``tests/test_road_study.py`` checks the factor).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.analysis.compare import COMPARE_CASES, CompareCase
from saq_controller.laws import default_gains

__all__ = ["RoadRun", "RoadStudy", "road_study", "sweep_road_rms", "rankings", "road_study_csv",
           "road_study_markdown", "plot_road_study", "THESIS_CASES"]

#: The thesis laws ranked against their sweeps (their Fig. 3.25 / 4.4 settings).
THESIS_CASES: tuple[CompareCase, ...] = (
    CompareCase("passive", "passive ζ = 0.25", "passive", (("zeta", 0.25),), role="reference"),
    CompareCase("type1", "type 1", "type1", default_gains("type1"), family="continuous"),
    CompareCase("type2star", "type 2*", "type2star", default_gains("type2star"), family="two-state"),
    CompareCase("type3", "type 3", "type3", default_gains("type3"), family="continuous"),
    CompareCase("type4", "type 4", "type4", default_gains("type4"), family="two-state"),
)


@dataclass(frozen=True)
class RoadRun:
    case: str
    road_class: str
    speed_m_s: float
    metrics: dict[str, float] | None  # None: the ride failed (``status``)
    status: str = "ok"


@dataclass(frozen=True)
class RoadStudy:
    preset: str
    seed: int
    duration_s: float
    classes: tuple[str, ...]
    speeds_m_s: tuple[float, ...]
    cases: tuple[CompareCase, ...]
    runs: tuple[RoadRun, ...]
    sweep_rms: dict[tuple[str, float], float | None] = field(default_factory=dict)

    def metric(self, case: str, road_class: str, speed: float, name: str) -> float | None:
        for r in self.runs:
            if (r.case, r.road_class, r.speed_m_s) == (case, road_class, speed):
                return None if r.metrics is None else r.metrics[name]
        return None


def sweep_road_rms(params: Any, law: Any, road_class: str, speed_m_s: float, n_band: tuple[float, float],
                   n_omegas: int = 200) -> float | None:
    """The Wk-weighted x1'' RMS that superposition of harmonic steady states predicts on
    the road (module docstring); None if a frequency of the band did not converge."""
    from saq_plant.model.road import N0_CYCLES_M, ROAD_CLASSES
    from saq_plant.model.steady import steady_state

    from saq_sweep.analysis.ride import wk_response

    lo, hi = n_band
    w = 2.0 * math.pi * np.geomspace(lo * speed_m_s, hi * speed_m_s, n_omegas)
    t = []
    for wi in w:
        r = steady_state(params, law, float(wi), 0.01)
        if not r.converged:
            return None
        t.append(r.T_acc)
    # T_acc is the peak over a period per unit input velocity: for a linear car, the
    # harmonic amplitude ratio |H| (for a switched law, the quantity the sweeps rank by)
    g_v = (2.0 * math.pi) ** 2 * ROAD_CLASSES[road_class] * N0_CYCLES_M**2 * speed_m_s  # m^2/s^2 per Hz, flat
    integrand = np.abs(wk_response(w / (2.0 * math.pi))) ** 2 * np.asarray(t) ** 2
    trapz = getattr(np, "trapezoid", None) or np.trapz
    return float(math.sqrt(g_v / (2.0 * math.pi) * trapz(integrand, w)))


def road_study(params: Any, classes: Sequence[str], speeds: Sequence[float], duration_s: float, seed: int,
               cases: Sequence[CompareCase] = COMPARE_CASES,
               map_fn: Callable[[Callable[[Any], Any], Sequence[Any]], list[Any]] | None = None,
               with_sweep: Sequence[CompareCase] = THESIS_CASES) -> RoadStudy:
    """Ride every case on every (class, speed); the sweep predictions of ``with_sweep``."""
    from saq_plant.model.engine import ChatteringError
    from saq_plant.model.road import DEFAULT_N_BAND, iso8608_profile, ride

    from saq_sweep.analysis.ride import ride_metrics

    all_cases = list(cases) + [c for c in with_sweep if c.key not in {k.key for k in cases}]
    laws = {c.key: c.build(params) for c in all_cases}
    jobs = [("ride", c.key, rc, float(v)) for c in all_cases for rc in classes for v in speeds]
    jobs += [("sweep", c.key, "C", float(v)) for c in with_sweep for v in speeds]

    def work(job: tuple[str, str, str, float]) -> Any:
        kind, key, rc, v = job
        if kind == "sweep":
            return sweep_road_rms(params, laws[key], rc, v, DEFAULT_N_BAND)
        profile = iso8608_profile(rc, v * duration_s, seed)
        try:
            return RoadRun(key, rc, v, ride_metrics(ride(params, laws[key], profile, v), params).as_dict())
        except ChatteringError as exc:
            return RoadRun(key, rc, v, None, status=f"chattering: {exc}")

    results = (map_fn or (lambda f, xs: [f(x) for x in xs]))(work, jobs)
    runs = tuple(r for j, r in zip(jobs, results) if j[0] == "ride")
    sweep = {(j[1], j[3]): r for j, r in zip(jobs, results) if j[0] == "sweep"}
    return RoadStudy(params.name, int(seed), float(duration_s), tuple(classes), tuple(float(v) for v in speeds),
                     tuple(all_cases), runs, sweep)


def rankings(study: RoadStudy, speed: float, road_class: str = "C") -> tuple[list[str], list[str]]:
    """The thesis laws ordered by road a_w and by the sweep's prediction (best first)."""
    road = {c.key: study.metric(c.key, road_class, speed, "rms_acc_wk_m_s2") for c in THESIS_CASES}
    pred = {c.key: study.sweep_rms.get((c.key, speed)) for c in THESIS_CASES}
    keys = [k for k in road if road[k] is not None and pred[k] is not None]  # ranked on both
    by_road = sorted((k for k in keys if road[k] is not None), key=lambda k: road[k])  # type: ignore[arg-type,return-value]
    by_sweep = sorted((k for k in keys if pred[k] is not None), key=lambda k: pred[k])  # type: ignore[arg-type,return-value]
    return by_road, by_sweep


_CSV_METRICS = ("rms_acc_wk_m_s2", "vdv_m_s1_75", "rms_acc_m_s2", "max_susp_m", "rms_susp_m", "tire_force_ratio",
                "liftoff_fraction")


def road_study_csv(study: RoadStudy) -> str:
    lines = ["case,law,class,speed_m_s,seed,duration_s," + ",".join(_CSV_METRICS) + ",status"]
    law_of = {c.key: c.law for c in study.cases}
    for r in study.runs:
        vals = ",".join("" if r.metrics is None else repr(float(r.metrics[m])) for m in _CSV_METRICS)
        lines.append(f"{r.case},{law_of[r.case]},{r.road_class},{r.speed_m_s!r},{study.seed},{study.duration_s!r},"
                     f"{vals},{r.status.split(':')[0]}")
    return "\n".join(lines) + "\n"


def road_study_markdown(study: RoadStudy) -> str:
    label = {c.key: c.label for c in study.cases}
    out = [f"Preset {study.preset}, seed {study.seed}, {study.duration_s:g} s per ride. Comfort a_w (ISO 2631-1 Wk, "
           "m/s²) and road holding (RMS dynamic tire force / static load) on class C; every other class scales "
           "both by 2 per class (positive homogeneity).", ""]
    head = ["law"] + [f"{v:g} m/s: a_w / tire" for v in study.speeds_m_s]
    out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in study.cases:
        cells = []
        for v in study.speeds_m_s:
            a = study.metric(c.key, "C", v, "rms_acc_wk_m_s2")
            t = study.metric(c.key, "C", v, "tire_force_ratio")
            cells.append("n/a" if a is None or t is None else f"{a:.3g} / {t:.3g}")
        out.append("| " + " | ".join([label[c.key]] + cells) + " |")
    out += ["", "The thesis laws ranked by comfort (best first) on class C, and as the harmonic sweeps predict "
            "(superposition of the steady states over the road's band, weighted by Wk):", ""]
    for v in study.speeds_m_s:
        road, sweep = rankings(study, v)
        same = road == sweep
        out.append(f"- {v:g} m/s: road {' < '.join(label[k] for k in road)}; sweep "
                   f"{' < '.join(label[k] for k in sweep)} -- {'the same' if same else 'they differ'}")
    return "\n".join(out) + "\n"


def plot_road_study(study: RoadStudy, path: str | Path) -> Path:
    """Comfort (a_w) against road holding (tire-force ratio) on class C, one panel per
    speed, one marker per law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(study.speeds_m_s), figsize=(4.2 * len(study.speeds_m_s), 4.4), squeeze=False)
    cmap = plt.get_cmap("tab20")
    for ax, v in zip(axes[0], study.speeds_m_s):
        for i, c in enumerate(study.cases):
            a = study.metric(c.key, "C", v, "rms_acc_wk_m_s2")
            t = study.metric(c.key, "C", v, "tire_force_ratio")
            if a is None or t is None:
                continue
            marker = {"reference": "s", "bound": "*"}.get(c.role, "o")
            ax.scatter(t, a, color=cmap(i % 20), marker=marker, s=45, label=c.label)
        ax.set_title(f"class C, {v:g} m/s", fontsize=10)
        ax.set_xlabel("RMS tire force / static load")
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("a_w, ISO 2631-1 Wk (m/s²)")
    axes[0][-1].legend(fontsize=7, loc="best")
    fig.tight_layout()
    from saq_sweep.plots.transmissibility import save_figure_atomic

    out = save_figure_atomic(fig, Path(path), dpi=110)
    plt.close(fig)
    return out
