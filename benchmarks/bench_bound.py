#!/usr/bin/env python3
"""The semi-active bound on the issue's roads (issue 28, must-shows 2-5): every registry
law's efficiency, the solver's time on one core, the receding horizon's cost per km and
the periodic limit -- measured in one run, written to ``benchmarks/results/bench_bound.json``
and drawn into ``docs/`` (the figures the bound page shows).

Cases, on the chalasani car (Table 3.1), c(t) in [zeta 0.05, zeta 2] (``saq bound``'s
defaults), every registry law at its default gains ridden by the exact engine and used as
a warm start:

* ``road``: an ISO 8608 class-C road (seed 0), 200 m at 20 m/s -- 10 s at the 1 kHz grid
  (dx 0.02 m), 10 000 intervals;
* ``bump``: a 0.05 m, 2 m long bump (``bump:0.05:2``) followed by flat road, 40 m at 20 m/s;

each comfort-weighted and road-holding-weighted (``saq_sweep.bound.objectives``).  Per
case: the bracket (active optimum, the bound re-simulated exactly, the best passive
damper), each law's J, efficiency and whether its force and stroke are in the set, and
each warm-started solve's status, iterations and wall time.  Convergence (must-show 2):
``saq bound``'s own grid check (the best schedule re-solved on the halved grid, ≤ 1 %);
where it fails the case is solved again with twice the intervals per sample, as the
command advises, and every attempt is recorded.

Time (must-show 5): one process, one BLAS thread (``OPENBLAS_NUM_THREADS=1``, set here
before numpy loads), the solves one after the other (``executor`` none): the wall time of
each solve and of the whole bracket.  The receding horizon: ``--rh-length`` m of the
class-C road (seed 0) at 20 m/s, 1 s windows with 1 s preview, the bound and the active
optimum, its cost per km.  The periodic limit (must-show 4): ``saq bound --omega`` on
``--omega`` (default 24 frequencies, 2-100 rad/s) under passive, type 1, type 2* and type 4.

Usage: .venv/bin/python benchmarks/bench_bound.py [--rh-length 2000] [--omega 2:100:24]
(from the repository root, on an otherwise idle machine; ~25 min here).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: before numpy is imported

import argparse  # noqa: E402
import csv  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"

from saq_controller.laws import LAWS, LawChoice  # noqa: E402
from saq_plant.model.params import preset  # noqa: E402
from saq_plant.model.road import make_profile, parse_road  # noqa: E402
from saq_sweep.bound.nlp import bound_on_road  # noqa: E402
from saq_sweep.bound.problem import BoundProblem  # noqa: E402
from saq_sweep.bound.receding import bound_receding  # noqa: E402
from saq_sweep.bound.objectives import OBJECTIVES  # noqa: E402
from saq_sweep.plots.bound import plot_bound  # noqa: E402
from saq_sweep.cli import main as saq_main  # noqa: E402  (imported before the run: a run uses one version of the code)

sys.path.insert(0, str(ROOT / "benchmarks"))
from results import write_results  # noqa: E402

CAR = "chalasani"
SPEED_M_S = 20.0
DX_M = 0.02
ROADS = {"road": ("iso8608:C", 200.0), "bump": ("bump:0.05:2", 40.0)}
CASE_OBJECTIVES = ("comfort", "road-holding")
#: must-show 5's bar: one solve of the 10 s road at 1 kHz on one core.
SOLVE_TARGET_S = 120.0
#: The finest transcription a case is tried on (intervals per road sample).
MAX_SUBSTEPS = 2
#: The figures this run draws into docs/ (the bound page shows them).
FIGURE = "bound_{case}.png"
LIMIT_FIGURE = "bound_limit_chalasani.png"


def _problem(params, road: str, length_m: float, objective: str, substeps: int = 1) -> BoundProblem:
    o = OBJECTIVES[objective]
    return BoundProblem(params, make_profile(parse_road(road), length_m, 0, dx_m=DX_M), SPEED_M_S,
                        params.c_from_zeta(0.05), params.c_from_zeta(2.0), rho_a=o.rho_a, rho_t=o.rho_t,
                        rho_z=o.rho_z, substeps=substeps)


def _case(params, name: str, road: str, length_m: float, objective: str, laws) -> tuple[dict, object]:
    """The bound with its grid check at one interval per road sample; where the check
    fails, again with the intervals doubled (what ``saq bound`` tells its user to do),
    until it holds or ``MAX_SUBSTEPS`` is passed.  Every attempt is recorded."""
    attempts = []
    substeps = 1
    while True:
        out, res = _attempt(params, name, road, length_m, objective, laws, substeps)
        attempts.append(out)
        if res.status != "grid_not_converged" or 2 * substeps > MAX_SUBSTEPS:
            break
        substeps *= 2
    final = dict(attempts[-1])
    final["earlier_attempts"] = [{k: a[k] for k in ("substeps", "status", "J_bound", "grid_check", "wall_s_bracket")}
                                 for a in attempts[:-1]]
    # the 1 kHz grid's times (must-show 5): the first attempt, one interval per road sample
    final["at_1kHz"] = {"wall_s_bracket": attempts[0]["wall_s_bracket"],
                        "solve_wall_s": [x["wall_s"] for x in attempts[0]["solves"]]}
    return final, res


def _attempt(params, name: str, road: str, length_m: float, objective: str, laws, substeps: int
             ) -> tuple[dict, object]:
    problem = _problem(params, road, length_m, objective, substeps=substeps)
    t0 = time.perf_counter()
    res = bound_on_road(problem, laws, progress=lambda m: print(f"{name} {objective} x{substeps}: {m}", flush=True))
    wall = time.perf_counter() - t0
    solve_walls = [s.wall_s for s in res.solves]
    out = {
        "road": road, "length_m": length_m, "duration_s": problem.duration_s, "substeps": substeps,
        "n_intervals": problem.n_intervals, "objective": objective, "status": res.status,
        "J_active": res.active.J, "J_bound": res.J_bound,
        "J_bound_transcription": res.best.J if res.best else None,
        "bound_from": res.best.label if res.best else None, "J_passive_optimal": res.J_passive,
        "c_passive_optimal_N_s_m": res.passive_c_N_s_m,
        "laws": [{"law": r.law, "J": r.J, "efficiency": res.efficiency(r.J), "in_set": r.in_set,
                  "force_outside_share": r.outside_share} for r in res.laws],
        "solves": [{"warm_start": s.label, "status": s.status, "iterations": s.iterations,
                    "wall_s": round(s.wall_s, 2), "J": s.J_exact} for s in res.solves],
        "all_converged": all(s.converged for s in res.solves) and res.active.converged and res.status == "converged",
        # the local optima the starts reach (the problem is nonconvex): their spread above the best
        "J_starts_spread": (max(s.J_exact for s in res.solves if s.J_exact is not None) - res.best.J_exact)
        / res.best.J_exact if res.best else None,
        "wall_s_bracket": round(wall, 1), "wall_s_solves_sum": round(sum(solve_walls), 1),
        "wall_s_solve_max": round(max(solve_walls), 1), "wall_s_solve_median": round(float(np.median(solve_walls)), 1),
    }
    g = res.grid
    out["grid_check"] = None if g is None else {
        "substeps": g.substeps, "J_grid": g.J_grid, "J_halved_grid": g.J_halved, "relative_change": g.relative_change,
        "converged": g.converged, "status": g.status, "iterations": g.iterations, "wall_s": round(g.wall_s, 1)}
    return out, res


def _periodic(omega: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "limit"
        t0 = time.perf_counter()
        rc = saq_main(["bound", "--omega", omega, "--preset", CAR, "--out", str(out)])
        wall = time.perf_counter() - t0
        with open(out / "limit.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        curves = {}
        for law in ("passive", "type1", "type2star", "type4"):
            with open(out / f"{law}_transmissibility.csv", newline="") as fh:
                curves[law] = [(float(r["omega_rad_s"]), float(r["T_acc"]) if r["T_acc"] else None, r["status"])
                               for r in csv.DictReader(fh)]
        shutil.copyfile(out / "limit.png", DOCS / LIMIT_FIGURE)
    table = []
    for k, r in enumerate(rows):
        row = {"omega_rad_s": round(float(r["omega_rad_s"]), 3),
               "T_acc_limit": float(r["T_acc_limit"]) if r["T_acc_limit"] else None,
               "T_acc_best_constant_c": float(r["T_acc_passive_best"]), "status": r["status"]}
        for law, pts in curves.items():
            w, T, status = pts[k]
            row[f"T_acc_{law}"] = T if status == "converged" else status
        table.append(row)
    return {"command": f"saq bound --omega {omega} --preset {CAR}", "exit_status": rc, "wall_s": round(wall, 1),
            "frequencies": table}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rh-length", type=float, default=2000.0, help="receding-horizon road length, m")
    ap.add_argument("--omega", default="2:100:24", help="the periodic limit's frequencies START:STOP:N")
    ap.add_argument("--quick", action="store_true",
                    help="a smoke run of this script: short roads, 3 frequencies; results as bench_bound_quick, "
                         "figures in a temporary folder")
    args = ap.parse_args()
    global DOCS
    name = "bench_bound"
    if args.quick:
        for key, (road, _) in ROADS.items():
            ROADS[key] = (road, 10.0)
        args.rh_length, args.omega, name = 20.0, "2:100:3", "bench_bound_quick"
        DOCS = Path(tempfile.mkdtemp(prefix="bench_bound_"))
    params = preset(CAR)
    laws = [LawChoice.of(n) for n in LAWS]
    cases, table = {}, {law: {"law": law} for law in LAWS}
    for road_name, (road, length) in ROADS.items():
        for objective in CASE_OBJECTIVES:
            key = f"{road_name}_{objective}"
            record, res = _case(params, road_name, road, length, objective, laws)
            cases[key] = record
            plot_bound(res, DOCS / FIGURE.format(case=key),
                       title=f"{road}, {length:g} m at {SPEED_M_S:g} m/s, {objective}: J against the bracket")
            for r in record["laws"]:
                e = r["efficiency"]
                table[r["law"]][key] = ("—" if e is None else f"{e:.3f}") + ("" if r["in_set"] else " †")
    def record(stage: str, receding: dict | None = None, periodic: dict | None = None) -> None:
        """The results so far, rewritten after each stage (a late failure loses nothing)."""
        road = [c["at_1kHz"] for k, c in cases.items() if k.startswith("road_")]
        walls = [w for c in road for w in c["solve_wall_s"]]
        timing = {"target_solve_s": SOLVE_TARGET_S, "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
                  "road_1kHz_solve_max_s": max(walls, default=None),
                  "road_1kHz_solve_median_s": float(np.median(walls)) if walls else None,
                  "road_1kHz_solves": len(walls),
                  "road_1kHz_bracket_wall_s": [c["wall_s_bracket"] for c in road]}
        timing["met"] = bool(walls) and max(walls) <= SOLVE_TARGET_S
        write_results(name, {
            "completed": stage, "car": CAR, "speed_m_s": SPEED_M_S, "dx_m": DX_M, "c_range": "zeta 0.05 to 2",
            "efficiency_table": list(table.values()),
            "efficiency_note": "(J_passive − J_law)/(J_passive − J_bound): 1 at the bound, 0 at the best passive "
                               "damper, negative below it; † the law's force leaves [c_min, c_max], so the bound does "
                               "not bound it (its efficiency may exceed 1)",
            "timing_one_core": timing, "cases": cases, "receding_horizon": receding, "periodic_limit": periodic},
            script=__file__)

    record("cases")
    rh_problem = _problem(params, "iso8608:C", args.rh_length, "lqr")
    t0 = time.perf_counter()
    rh = bound_receding(rh_problem, [], 1.0, 1.0)
    rh_wall = time.perf_counter() - t0
    receding = {"road": "iso8608:C", "length_m": args.rh_length, "objective": "lqr", "window_s": 1.0, "preview_s": 1.0,
                "converged": rh.best is not None, "iterations": rh.solves[0].iterations,
                "J_bound": rh.J_bound, "J_active": rh.active.J, "J_passive_optimal": rh.J_passive,
                "wall_s_bound": round(rh.solves[0].wall_s, 1), "wall_s_active": round(rh.active.wall_s, 1),
                "wall_s_total": round(rh_wall, 1),
                "bound_wall_s_per_km": round(rh.solves[0].wall_s / (args.rh_length / 1000.0), 1)}
    record("cases, receding horizon", receding)
    periodic = _periodic(args.omega)
    record("all", receding, periodic)
    ok = all(c["all_converged"] for c in cases.values()) and receding["converged"] and periodic["exit_status"] == 0
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
