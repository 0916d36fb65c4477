"""What the findings rest on: the named sweeps and steady states they need
(``required_inputs``) and how each is computed (``compute_inputs``)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any
import numpy as np
from saq_plant.model.params import hardware_profile
from saq_sweep.thesis.figures import CH3_A_M, CH3_GRID, RIG_A_M, RIG_GRID, VEHICLE_GRID, Curve, HistoryKey, SweepKey, grid, params_for, probe_omegas, sweep_key, zf_curve, zf_grid
from saq_controller.laws import default_gains, gains_text

__all__ = ["Finding", "required_inputs", "compute_inputs", "LongRunKey", "SWITCH_TIME_S"]

VERDICTS = ("agrees", "partly", "disagrees", "n/a", "pending")
#: Shutter switching time of the Nissan 300ZX damper motor, §4.2 (s): the rig's hardware.
SWITCH_TIME_S = hardware_profile("rig").switch_time_s
#: Frequencies of the §4.4 node-graph runs (Hz): around the 1.39 / 1.85 Hz limits.
GRAPH_RIG_HZ = (1.0, 1.25, 1.5, 1.8, 2.2)


@dataclass
class Finding:
    id: str
    section: str
    statement: str
    numbers: dict[str, Any]
    verdict: str
    rule: str
    reason: str = ""


# ----------------------------------------------------------------------------- inputs

_P = {z: Curve("passive", (("zeta", z),), label=f"passive ζ={z:g}") for z in (0.05, 0.25, 1.0)}
# The Fig. 3.25 settings: the registry's defaults (``default_gains``).
_T1 = Curve("type1", default_gains("type1"), label=f"SA type 1 {gains_text('type1')}")
_T2 = Curve("type2", default_gains("type2"), label=f"SA type 2 {gains_text('type2')}")
_T2S = Curve("type2star", default_gains("type2star"), label=f"SA type 2* {gains_text('type2star')}")
_T3 = Curve("type3", default_gains("type3"), label=f"SA type 3 {gains_text('type3')}")
_T3_15 = Curve("type3", (("alpha", 1.5),), opts=(("max_periods", 60),), label="SA type 3 α=1.5")
#: The type 3 alpha > 1 check over the band (issue 14): from rest plus 2 probe starts per
#: frequency (``steady.with_probes``), alpha = 1.5 against the thesis' alpha = 1.
T3_BAND = (1.0, 150.0, 20)
T3_15_BAND = Curve("type3", (("alpha", 1.5),), opts=(("probe", 2),), label="SA type 3 α=1.5, 2 probes")
T3_1_BAND = Curve("type3", default_gains("type3"), opts=(("probe", 2),), label=f"SA type 3 {gains_text('type3')}, 2 probes")
_CH3_LAWS = {"p025": _P[0.25], "t1": _T1, "t2s": _T2S, "t3": _T3}
def _rig_curve(mode: str, cap: float = 1.0) -> Curve:
    if mode == "type4":
        return Curve("type4", damper="firm/soft", capacity=cap, label=f"SA type 4 firm/soft @{cap:.0%}")
    return Curve("passive", damper=mode, capacity=cap, label=f"passive {mode} @{cap:.0%}")


@dataclass(frozen=True)
class GraphRigKey:
    """§4.4 with the node graph: rig type 4 (firm/soft), instant and 0.18 s damper.

    Runs plant, controller and sweep nodes in lockstep (1 kHz) in this process, with the
    loopback-only DDS profile; the two runs are sequential in one process (they share
    the ROS domain, so they must not overlap).  Returns
    {switch_time_s: {f_hz: (status, T_acc, switches per period)}}.
    """

    frequencies_hz: tuple[float, ...]
    switch_times_s: tuple[float, ...] = (0.0, SWITCH_TIME_S)

    def compute(self) -> dict[float, dict[float, tuple[str, float, float]]]:
        from saq_plant.model.params import preset

        from saq_sweep.nodes.graph import GraphOptions, run_graph

        p = preset("rig")
        law = _rig_curve("type4").choice()
        out = {}
        for ts in self.switch_times_s:
            run = run_graph(p, law, [2 * math.pi * f for f in self.frequencies_hz], RIG_A_M,
                            options=GraphOptions(switch_time_s=ts, max_periods=200))
            out[ts] = {f: (r.status, r.T_acc, r.switches_per_period) for f, r in zip(self.frequencies_hz, run.results)}
        return out

    def cost(self) -> float:
        return 50.0


@dataclass(frozen=True)
class LongRunKey:
    """Plain integration over many periods (no steady-state search): boundedness and power.

    Returns a dict: per-period max |x1 - x2| / A over the first and the last ``window``
    periods, min over all samples of F_d * vr (N m/s, < 0 would mean the damper supplies
    energy) and the max |F_d * vr|.
    """

    preset: str
    curve: Curve
    omega_rad_s: float
    amplitude_m: float
    periods: int = 100
    window: int = 10

    def compute(self) -> dict[str, Any]:
        from saq_plant.model.engine import V1, V2, X1, X2, ChatteringError, QuarterCarSystem, Simulator

        from saq_plant.model.steady import passive_guess

        p = params_for(self.preset, 0.0)
        system = QuarterCarSystem(p, self.curve.make(p), self.omega_rad_s, self.amplitude_m)
        sim = Simulator(system, "exact")
        y = passive_guess(system)
        signs = system.initial_signs(y)
        zmax: list[float] = []
        pmin, pmax = math.inf, 0.0
        status = "ok"
        for _ in range(self.periods):
            try:
                res = sim.run_period(y, signs, record=True, want_jacobian=False)
            except ChatteringError:
                status = "chattering"
                break
            zm = 0.0
            for seg in res.segments:
                Y = seg.states
                fd = Y @ seg.mode.forces[0]
                vr = Y[:, V1] - Y[:, V2]
                pw = fd * vr
                ok = np.isfinite(pw)
                if ok.any():
                    pmin = min(pmin, float(pw[ok].min()))
                    pmax = max(pmax, float(np.abs(pw[ok]).max()))
                zm = max(zm, float(np.nanmax(np.abs(Y[:, X1] - Y[:, X2]))))
            zmax.append(zm / self.amplitude_m)
            if not np.all(np.isfinite(res.y_end)) or zm > 1e6 * self.amplitude_m:
                status = "diverged"
                break
            y, signs = res.y_end, res.signs_end
        # Energy bound for a damper that only dissipates: dE/dt <= K2 |x2 - x3| A w, so
        # sqrt(E) grows at most linearly; |z| <= sqrt(2E/K1).  Bound after the run:
        t_end = len(zmax) * 2 * math.pi / self.omega_rad_s
        e0 = 0.5 * p.k2_N_m * self.amplitude_m ** 2 * 10.0  # generous start energy
        sqrt_e = math.sqrt(e0) + self.amplitude_m * self.omega_rad_s * math.sqrt(p.k2_N_m / 2.0) * t_end
        z_bound = math.sqrt(2.0) * sqrt_e / math.sqrt(p.k1_N_m) / self.amplitude_m
        w = min(self.window, max(1, len(zmax) // 3))
        return {
            "status": status,
            "periods": len(zmax),
            "z_first_over_A": float(max(zmax[:w])) if zmax else math.nan,
            "z_last_over_A": float(max(zmax[-w:])) if zmax else math.nan,
            "z_bound_over_A": z_bound,
            "min_power_W": pmin,
            "max_abs_power_W": pmax,
            "power_ratio": pmin / pmax if pmax > 0 else 0.0,
        }

    def cost(self) -> float:
        return self.periods / 4.0


def required_inputs(
    *,
    ch3_grid: tuple[float, float, int] = CH3_GRID,
    rig_grid: tuple[float, float, int] = RIG_GRID,
    vehicle_grid: tuple[float, float, int] = VEHICLE_GRID,
    only: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Name -> key (``SweepKey`` / ``HistoryKey`` / ``LongRunKey``) of every input."""
    K: dict[str, Any] = {}
    probes, _ = probe_omegas("chalasani")
    for name, c in list(_CH3_LAWS.items()) + [("t2", _T2), ("p005", _P[0.05]), ("p100", _P[1.0])]:
        K[f"probe_{name}"] = SweepKey("chalasani", c, probes, CH3_A_M)
    for name, base in (("t1", _T1), ("t3", _T3)):
        for zf in ("exact", "secant", "none"):
            # the very sweeps of Figs. 3.19-3.24 (cache shared)
            c = zf_curve(dataclasses.replace(base, label=base.label), zf)
            K[f"zf_{name}_{zf}"] = sweep_key("chalasani", c, zf_grid(), CH3_A_M)
    K["t2_full"] = SweepKey("chalasani", _T2, grid(ch3_grid), CH3_A_M)
    w1 = params_for("chalasani", 0.0).omega1_rad_s
    for name, c in (("t1", _T1), ("t3", _T3)):
        for r in (0.5, 1.0, 5.0):
            K[f"hist_{name}_{r:g}"] = HistoryKey("chalasani", c, r * w1, CH3_A_M)
    wn1, wn2 = params_for("chalasani", 0.0).natural_frequencies_rad_s()
    a15 = (0.5 * wn1, wn1, 2 * wn1, math.sqrt(wn1 * wn2), wn2, 2 * wn2)
    K["t3a15_probe"] = SweepKey("chalasani", _T3_15, tuple(float(w) for w in a15), CH3_A_M)
    K["t3a15_band"] = SweepKey("chalasani", T3_15_BAND, grid(T3_BAND), CH3_A_M)
    K["t3a1_band"] = SweepKey("chalasani", T3_1_BAND, grid(T3_BAND), CH3_A_M)
    for i, w in enumerate(a15):
        K[f"t3a15_long_{i}"] = LongRunKey("chalasani", _T3_15, float(w), CH3_A_M)
        K[f"t3a15_hist_{i}"] = HistoryKey("chalasani", _T3_15, float(w), CH3_A_M)
    rig_om = grid(rig_grid)
    for mode in ("firm", "normal", "soft", "type4"):
        for cap in (1.0, 0.75, 0.5, 0.25):
            K[f"rig_{mode}_{cap:g}"] = SweepKey("rig", _rig_curve(mode, cap), rig_om, RIG_A_M)
        K[f"rigf_{mode}"] = SweepKey("rig", _rig_curve(mode), rig_om, RIG_A_M, 8.6)
        K[f"veh_{mode}"] = SweepKey("vehicle", _rig_curve(mode), grid(vehicle_grid), RIG_A_M)
    rig_probe = (3.0, 4.0, 5.0, 8.03, 10.7, 11.3)
    for mode in ("soft", "type4"):
        K[f"rigf_probe_{mode}"] = SweepKey("rig", _rig_curve(mode), rig_probe, RIG_A_M, 8.6)
    for f_hz in (1.0, 1.5, 1.8):
        K[f"hist_rig_t4_{f_hz:g}"] = HistoryKey("rig", _rig_curve("type4"), 2 * math.pi * f_hz, RIG_A_M)
        K[f"hist_rigf_t4_{f_hz:g}"] = HistoryKey("rig", _rig_curve("type4"), 2 * math.pi * f_hz, RIG_A_M, 8.6)
    K["graph_rig_t4"] = GraphRigKey(GRAPH_RIG_HZ, (0.0, SWITCH_TIME_S))
    if only is not None:
        K = {k: v for k, v in K.items() if k in set(only)}
    return K


def compute_inputs(names: Sequence[str], **grids: Any) -> dict[str, Any]:
    """Compute the named inputs serially (tests, small runs)."""
    return {n: k.compute() for n, k in required_inputs(only=names, **grids).items()}
