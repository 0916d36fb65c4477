#!/usr/bin/env python3
"""Speed benchmark: the ideal engine's ride over a road against an event-restarting
``scipy.integrate.solve_ivp`` run of the same case, in the same process.

Case (issue: roads): 100 s of an ISO 8608 class-C road (seed 1, the default band and
sample spacing) at 20 m/s on the chalasani car (Table 3.1), for passive (zeta = 0.25)
and type 4 (zeta_on 0.707, zeta_off 0.05).

* SAQ: ``saq_plant.model.road.ride`` (exact: piecewise-linear base, events located
  exactly), best of ``--repeat``; the profile is generated once outside the timing
  (0.02 s).
* Reference: ``tests/road_reference.py`` -- DOP853 on the 4-state ODE with the base
  ``np.interp``-olated, ``max_step`` = the sample spacing, the type-4 factors z and vr
  as terminal events with a restart in the new stage; rtol ``--rtol`` (default 1e-10,
  tight enough for the 1e-6 agreement), one run.

Printed: both wall times, their ratio, and the agreement: the largest difference of
x1, x2, x1' over the ride relative to the largest |value|, and of x1''.

Usage: .venv/bin/python benchmarks/bench_road.py [--repeat 3] [--rtol 1e-10]
(from the repository root; PYTHONPATH=src/saq_plant:src/saq_controller:src/saq_sweep
times the working tree).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from road_reference import ride_reference  # noqa: E402

from saq_controller.laws import LawChoice  # noqa: E402
from saq_plant.model.params import preset  # noqa: E402
from saq_plant.model.road import iso8608_profile, ride  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--duration", type=float, default=100.0)
    args = ap.parse_args()
    p = preset("chalasani")
    speed = 20.0
    profile = iso8608_profile("C", speed * args.duration, 1)
    print(f"ISO 8608 class C, {profile.length_m:g} m at {speed:g} m/s ({args.duration:g} s), "
          f"{len(profile.z_m)} samples, {profile.n_harmonics} harmonics")
    print(f"{'law':<8} {'SAQ s':>8} {'solve_ivp s':>12} {'ratio':>7} {'events':>7} {'state diff':>11} {'x1dd diff':>10}")
    table = []
    for name in ("passive", "type4"):
        law = LawChoice.of(name).build(p)
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            h = ride(p, law, profile, speed)
            best = min(best, time.perf_counter() - t0)
        kw = {"c": law.c_Ns_m} if name == "passive" else {"c_on": law.c_on_Ns_m, "c_off": law.c_off_Ns_m}
        t0 = time.perf_counter()
        ref, acc = ride_reference(p.m1_kg, p.m2_kg, p.k1_N_m, p.k2_N_m, h.t_s, profile.z_m, rtol=args.rtol, **kw)
        t_ref = time.perf_counter() - t0
        n = len(ref)
        state = max(float(np.max(np.abs(a[:n] - b) / np.max(np.abs(b))))
                    for a, b in ((h.x1_m, ref[:, 0]), (h.x2_m, ref[:, 2]), (h.x1dot_m_s, ref[:, 1])))
        acc_d = float(np.max(np.abs(h.x1ddot_m_s2[:n] - acc)) / np.max(np.abs(acc)))
        print(f"{name:<8} {best:8.3f} {t_ref:12.2f} {t_ref / best:7.0f} {h.n_events:7d} {state:11.2e} {acc_d:10.2e}")
        table.append({"law": name, "SAQ_s (best)": round(best, 4), "solve_ivp_s": round(t_ref, 3),
                      "ratio": round(t_ref / best, 1), "events": h.n_events, "state_diff": float(f"{state:.3g}"),
                      "x1dd_diff": float(f"{acc_d:.3g}")})
    from results import write_results
    write_results("bench_road", {"road": "ISO 8608 class C, seed 1", "speed_m_s": speed, "duration_s": args.duration,
                                 "samples": len(profile.z_m), "repeat": args.repeat, "rtol": args.rtol,
                                 "rides": table}, script=__file__)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
