#!/usr/bin/env python3
"""Speed benchmark: ``saq sweep --engine ideal`` against a straightforward reference.

For passive (zeta = 0.25) and SA type 1 (zeta = 0.707) on the chalasani preset
(Table 3.1) with 40 log-spaced frequencies 1-150 rad/s and A = 10 mm:

* SAQ: the WHOLE command ``saq sweep --engine ideal --law L --preset chalasani
  --omega 1:150:40 --out TMP`` in a subprocess (interpreter start-up, imports and
  writing the outputs included), best of 3.
* Reference: what one would write with scipy (the thesis' method with a modern
  integrator): ``solve_ivp`` (DOP853, rtol 1e-10, atol scaled to A) on the 4-state ODE
  Eqs. 2.7-2.8, integrated from rest; the condition-function factors x1' and
  x1' - x2' (Eq. 2.15) are event functions, the integration is restarted at every event
  with the new mode; lock-up (§2.5) is entered when vr = 0 and the holding force of
  Eq. 2.16 is within the law's range [0, c x1'], and the locked two-mass system is then
  integrated until a breakaway event (holding force reaches c x1' or 0).  Each
  frequency is integrated period after period until two successive periods' peaks
  (max |x1''|, |x1 - x2|, |x2 - x3|, from the dense output, refined) and the boundary
  states agree to 1e-6 (cap 3000 periods).

If the reference would take long for all 40 frequencies, it is timed on a subset (every
k-th frequency, ``--ref-every``) and extrapolated per frequency; the output says so.

Usage: python benchmarks/bench_sweep.py [--repeat 3] [--ref-every 1] [--saq CMD]
(run from the repository root; set PYTHONPATH=src/saq_plant:src/saq_controller:src/saq_sweep
to benchmark the working tree instead of the installed packages).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

M1, M2, K1, K2 = 240.0, 36.0, 16000.0, 160000.0  # Table 3.1
W1 = math.sqrt(K1 / M1)
AMP = 0.01
OMEGA = (1.0, 150.0, 40)
CASES = {"passive": 0.25, "type1": 0.707}


# ----------------------------------------------------------------------------- SAQ


def saq_command() -> list[str]:
    exe = Path(sys.executable).parent / "saq"
    if exe.exists():
        return [str(exe)]
    found = shutil.which("saq")
    return [found] if found else [sys.executable, "-m", "saq_sweep.cli"]


def time_saq(cmd: list[str], law: str, repeat: int) -> tuple[float, list[dict[str, str]]]:
    best = math.inf
    rows: list[dict[str, str]] = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "out"
            args = cmd + ["sweep", "--engine", "ideal", "--law", law, "--preset", "chalasani",
                          "--omega", f"{OMEGA[0]:g}:{OMEGA[1]:g}:{OMEGA[2]}", "--out", str(out)]
            t0 = time.perf_counter()
            proc = subprocess.run(args, capture_output=True, text=True)
            dt = time.perf_counter() - t0
            if proc.returncode != 0:
                raise SystemExit(f"saq failed: {proc.stderr.strip()}")
            best = min(best, dt)
            with (out / "transmissibility.csv").open(newline="") as fh:
                rows = list(csv.DictReader(fh))
    return best, rows


# ----------------------------------------------------------------------------- reference


class Reference:
    """Event-restart solve_ivp integration of Eqs. 2.7-2.8 with type 1 / passive damping."""

    def __init__(self, law: str, zeta: float, omega: float, amp: float = AMP) -> None:
        self.law = law
        self.c = 2.0 * zeta * W1 * M1
        self.w = omega
        self.A = amp
        self.T = 2.0 * math.pi / omega
        self.atol = 1e-12 * amp * np.array([1.0, omega, 1.0, omega])
        self.rtol = 1e-10

    # forces and right-hand sides --------------------------------------------------
    def x3(self, t):
        return self.A * np.sin(self.w * t)

    def fd(self, y, mode):
        if self.law == "passive":
            return self.c * (y[1] - y[3])
        return self.c * y[1] if mode == "on" else 0.0

    def rhs(self, t, y, mode):
        x1, v1, x2, v2 = y
        f = self.fd(y, mode)
        a1 = (-K1 * (x1 - x2) - f) / M1
        a2 = (-K2 * (x2 - self.x3(t)) + K1 * (x1 - x2) + f) / M2
        return np.array([v1, a1, v2, a2])

    def rhs_locked(self, t, y):
        # Masses move together (vr = 0, z frozen): x2'' = K2 (x3 - x2) / (m1 + m2).
        x1, v1, x2, v2 = y
        a = K2 * (self.x3(t) - x2) / (M1 + M2)
        return np.array([v1, a, v2, a])

    def holding_force(self, t, y):
        """F_d needed to keep vr = 0 (Eq. 2.16 with Eq. 2.7's sign: F_d = -H)."""
        a = K2 * (self.x3(t) - y[2]) / (M1 + M2)
        return -(M1 * a + K1 * (y[0] - y[2]))

    def accel1(self, t, y, mode):
        if mode == "locked":
            return self.rhs_locked(t, y)[1]
        return self.rhs(t, y, mode)[1]

    # mode selection ---------------------------------------------------------------
    def phi(self, y):
        return y[1] * (y[1] - y[3])

    def choose_mode(self, t, y):
        if self.law == "passive":
            return "on"
        vr = y[1] - y[3]
        if abs(vr) <= 1e-12 * self.A * self.w:
            feq = self.holding_force(t, y)
            lo, hi = sorted((0.0, self.c * y[1]))
            if lo < feq < hi:
                return "locked"
        # Sign of Phi just after t under each candidate mode (first-order look-ahead).
        dt = 1e-7 * self.T
        for mode in ("on", "off"):
            yn = y + dt * self.rhs(t, y, mode)
            if (self.phi(yn) > 0) == (mode == "on"):
                return mode
        return "on" if self.phi(y) > 0 else "off"

    def events(self, mode):
        if self.law == "passive":
            return []
        if mode == "locked":
            def ev_hi(t, y):
                return self.holding_force(t, y) - self.c * y[1]

            def ev_lo(t, y):
                return self.holding_force(t, y)
            ev_hi.bound = "on"  # the law cannot produce more than c x1': it saturates there
            ev_lo.bound = "off"  # the holding force would need the wrong sign: damper off
            evs = [ev_hi, ev_lo]
        else:
            def ev_v1(t, y):
                return y[1]

            def ev_vr(t, y):
                return y[1] - y[3]
            evs = [ev_v1, ev_vr]
        for e in evs:
            e.terminal = True
        return evs

    # one period -------------------------------------------------------------------
    def period(self, t0, y0, mode):
        """Integrate [t0, t0 + T]; returns end state, end mode and dense segments."""
        t, y = t0, np.array(y0, float)
        t_end = t0 + self.T
        segs = []
        guard = 0
        while t < t_end - 1e-15 * self.T:
            guard += 1
            if guard > 2000:
                raise RuntimeError("too many events in one period")
            fun = self.rhs_locked if mode == "locked" else (lambda tt, yy, m=mode: self.rhs(tt, yy, m))
            sol = solve_ivp(fun, (t, t_end), y, method="DOP853", rtol=self.rtol, atol=self.atol,
                            events=self.events(mode), dense_output=True)
            t_stop = sol.t[-1]
            # Skip an event found at the very start (we are sitting on the surface).
            if sol.status == 1 and t_stop - t <= 1e-12 * self.T:
                # Nudge: take a tiny step in the current mode, then retry.
                h = 1e-9 * self.T
                y = y + h * fun(t, y)
                t = t + h
                continue
            segs.append((t, t_stop, sol.sol, mode))
            y = sol.y[:, -1].copy()
            t = t_stop
            if sol.status == 1:
                if mode == "locked":
                    y[3] = y[1]  # leave exactly on vr = 0
                    # Breakaway (Filippov): the damper force saturates at the bound reached.
                    hit = [k for k, te in enumerate(sol.t_events) if len(te)]
                    mode = self.events("locked")[hit[0]].bound if hit else "on"
                else:
                    mode = self.choose_mode(t, y)
        return y, mode, segs

    def peaks(self, segs):
        out = np.zeros(3)
        for (a, b, dense, mode) in segs:
            if b <= a:
                continue
            n = 64
            ts = np.linspace(a, b, n)
            Y = dense(ts)
            q = [
                np.array([abs(self.accel1(tt, Y[:, i], mode)) for i, tt in enumerate(ts)]),
                np.abs(Y[0] - Y[2]),
                np.abs(Y[2] - self.x3(ts)),
            ]
            funcs = [
                lambda tt: -abs(self.accel1(tt, dense(tt), mode)),
                lambda tt: -abs(dense(tt)[0] - dense(tt)[2]),
                lambda tt: -abs(dense(tt)[2] - self.x3(tt)),
            ]
            for k in range(3):
                best = float(np.max(q[k]))
                # Refine around the three largest samples (a peak near a segment end can
                # show its largest sample at the other end of a periodic segment).
                for i in np.argsort(q[k])[-3:]:
                    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, n - 1)]
                    r = minimize_scalar(funcs[k], bounds=(lo, hi), method="bounded",
                                        options={"xatol": 1e-12 * self.T})
                    best = max(best, -r.fun)
                out[k] = max(out[k], best)
        return out

    def steady(self, tol=1e-6, max_periods=3000):
        y = np.zeros(4)
        mode = self.choose_mode(0.0, y) if self.law != "passive" else "on"
        if self.law != "passive" and mode == "locked":
            mode = "on"
        prev = None
        t = 0.0
        for k in range(1, max_periods + 1):
            y_new, mode, segs = self.period(t, y, mode)
            pk = self.peaks(segs)
            scale = np.max(np.abs(y_new)) + 1e-300
            if prev is not None:
                dp = np.max(np.abs(pk - prev) / prev)
                dy = np.max(np.abs(y_new - y)) / scale
                if dp < tol and dy < tol:
                    v = self.A * self.w
                    return pk / v, k
            prev = pk
            y = y_new
            t += self.T
        return np.full(3, np.nan), max_periods


def time_reference(law: str, zeta: float, omegas: np.ndarray) -> tuple[float, dict[float, tuple[np.ndarray, int]]]:
    res = {}
    t0 = time.perf_counter()
    for w in omegas:
        res[float(w)] = Reference(law, zeta, float(w)).steady()
    return time.perf_counter() - t0, res


# ----------------------------------------------------------------------------- main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="SAQ runs per case (best is reported)")
    ap.add_argument("--ref-every", type=int, default=0,
                    help="time the reference on every k-th frequency and extrapolate (0: choose automatically)")
    ap.add_argument("--saq", default=None, help="command that runs saq (default: the console script next to python)")
    args = ap.parse_args()
    cmd = args.saq.split() if args.saq else saq_command()
    omegas = np.geomspace(*OMEGA[:2], OMEGA[2])
    print(f"SAQ command: {' '.join(cmd)} sweep --engine ideal --law L --preset chalasani "
          f"--omega {OMEGA[0]:g}:{OMEGA[1]:g}:{OMEGA[2]} --out TMP   (best of {args.repeat})")
    print(f"PYTHONPATH={os.environ.get('PYTHONPATH', '')!r}  python {sys.version.split()[0]}  cpus {os.cpu_count()}")
    table = []
    for law, zeta in CASES.items():
        saq_s, rows = time_saq(cmd, law, args.repeat)
        every = args.ref_every
        if every <= 0:
            # Probe the cost on three frequencies; use every 4th if the whole set looks slow.
            probe_t, _ = time_reference(law, zeta, omegas[[0, 20, 39]])
            every = 1 if probe_t / 3 * len(omegas) < 60.0 else 4
        idx = np.arange(0, len(omegas), every)
        ref_t, ref = time_reference(law, zeta, omegas[idx])
        extrapolated = every > 1
        ref_total = ref_t / len(idx) * len(omegas)
        # Accuracy: T values of the reference against SAQ's CSV.
        worst = 0.0
        worst_at = None
        n_cmp = 0
        for i in idx:
            r = rows[i]
            if r["status"] != "converged":
                continue
            T_ref, _ = ref[float(omegas[i])]
            for k, name in enumerate(("T_acc", "T_susp", "T_tire")):
                d = abs(float(r[name]) - T_ref[k]) / abs(float(r[name]))
                n_cmp += 1
                if not d <= worst:
                    worst, worst_at = d, (float(omegas[i]), name)
        periods = [ref[float(omegas[i])][1] for i in idx]
        ratio = ref_total / saq_s
        table.append((law, saq_s, ref_total, ratio, extrapolated, len(idx), worst, worst_at, n_cmp, periods))
    print()
    print(f"{'case':8s} {'SAQ wall s':>10s} {'ref wall s':>11s} {'ratio':>8s} {'SAQ<=1s':>8s} {'ratio>=100':>10s}  notes")
    for law, saq_s, ref_s, ratio, extrap, n_ref, worst, worst_at, n_cmp, periods in table:
        note = (f"reference timed on {n_ref}/40 frequencies, extrapolated per frequency" if extrap
                else "reference timed on all 40 frequencies")
        print(f"{law:8s} {saq_s:10.3f} {ref_s:11.2f} {ratio:8.0f} {str(saq_s <= 1.0):>8s} {str(ratio >= 100):>10s}  {note}")
    print()
    for law, saq_s, ref_s, ratio, extrap, n_ref, worst, worst_at, n_cmp, periods in table:
        where = f" (at w = {worst_at[0]:.4g} rad/s, {worst_at[1]})" if worst_at else ""
        print(f"{law}: max relative difference reference vs SAQ over {n_cmp} T values = {worst:.2e}{where}; "
              f"reference periods to 1e-6: min {min(periods)}, median {int(np.median(periods))}, max {max(periods)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
