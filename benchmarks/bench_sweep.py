#!/usr/bin/env python3
"""Like-for-like sweep benchmark: ``saq sweep --engine ideal`` against a competent
``solve_ivp`` reference, one core each, every frequency timed.

For each thesis law (passive, type 1, 2, 2*, 3, 4 at their registry defaults, the
Fig. 3.25 gains) on the chalasani preset (Table 3.1), A = 10 mm, 40 log-spaced
frequencies 1-150 rad/s (``--quick``: 10):

* **SAQ command**: the whole ``saq sweep --engine ideal --law L --preset chalasani
  --omega 1:150:40 --jobs 1 --out TMP`` in a subprocess (interpreter start-up, imports,
  outputs included), best of ``--repeat``; the parallel case ``--jobs 2`` separately.
* **SAQ Newton**: ``saq_plant.model.steady.steady_state`` in this process, summed over
  the frequencies (what the command spends solving).
* **SAQ plain**: the same with ``newton=False`` -- plain integration from rest, the
  engine's exact piecewise-linear periods without Newton shooting (the algorithmic
  split), stopping at ``--tol`` (its own test: successive periods' state and peaks).
* **Reference** (``tests/reference_ivp.py``, the one home of the independent reference
  the tests use): ``solve_ivp`` (DOP853, ``--rtol``) from rest, restarted at every
  event of the condition function's factors, Filippov lock-up at vr = 0 (§2.5), stopped
  when two successive period-boundary states agree within ``--tol`` (relative to A and
  A w), peaks computed once on that final period.  Timed on every frequency.
* **Passive closed form**: ``saq_sweep.analysis.ride.passive_transmissibility`` (the
  linear car's |H(jw)| / w), the competent baseline for a linear damper.

Ratios: total = reference / SAQ command; algorithmic = SAQ plain / SAQ Newton;
integrator = reference / SAQ plain.  Agreement: max |dT| / T over T_acc, T_susp,
T_tire and the compared frequencies.  A frequency where any of the four does not give
numbers (reference not settled within ``--max-periods`` or more than 400 restarts in a
period; SAQ ``chattering``/``not_converged``), and one where SAQ's Filippov solution
slides on x1' = 0 (type 2: the reference has no sliding mode, its restarts there are
no solution of it; it is not run there), is left out of both sides of every ratio and
counted; the command's time on the compared frequencies is its wall time times their
share of the in-process Newton time (said so in the output).

``--rtol`` is justified in the run: at ``--rtol-check`` frequencies the reference at
``--rtol`` against itself at rtol 1e-11 (same ``--tol``) is printed.

Usage (repository root): python benchmarks/bench_sweep.py [--laws passive,type1]
[--quick] [--repeat 3] [--rtol 1e-9] [--tol 1e-8] [--max-periods 1000]
(set PYTHONPATH=src/saq_plant:src/saq_controller:src/saq_sweep:tests to benchmark the
working tree; ``tests`` must be on the path for ``reference_ivp``).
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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reference_ivp import Reference, si_gains  # noqa: E402
from saq_controller.laws import make_law  # noqa: E402
from saq_plant.model.params import QuarterCarParams, preset  # noqa: E402
from saq_plant.model.steady import log_omegas, steady_state  # noqa: E402
from saq_sweep.analysis.ride import passive_transmissibility  # noqa: E402

THESIS_LAWS = ("passive", "type1", "type2", "type2star", "type3", "type4")
PRESET = "chalasani"
AMP = 0.01
T_NAMES = ("T_acc", "T_susp", "T_tire")


def saq_command() -> list[str]:
    exe = Path(sys.executable).parent / "saq"
    if exe.exists():
        return [str(exe)]
    found = shutil.which("saq")
    return [found] if found else [sys.executable, "-m", "saq_sweep.cli"]


def time_command(cmd: list[str], law: str, spec: str, jobs: int, repeat: int) -> tuple[float, list[dict[str, str]]]:
    """Best wall time of ``repeat`` runs of the whole command, and its CSV rows."""
    best, rows = math.inf, []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "out"
            args = cmd + ["sweep", "--engine", "ideal", "--law", law, "--preset", PRESET, "--omega", spec,
                          "--jobs", str(jobs), "--out", str(out)]
            t0 = time.perf_counter()
            proc = subprocess.run(args, capture_output=True, text=True)
            dt = time.perf_counter() - t0
            if proc.returncode != 0:
                raise SystemExit(f"saq failed: {proc.stderr.strip()}")
            best = min(best, dt)
            with (out / "transmissibility.csv").open(newline="") as fh:
                rows = list(csv.DictReader(fh))
    return best, rows


@dataclass
class Run:
    """One frequency: wall time, the three T values (NaN when none) and periods."""

    seconds: float
    T: np.ndarray
    periods: int
    ok: bool
    note: str = ""
    sliding: float = 0.0  # SAQ: share of the period on a Filippov sliding surface


def saq_runs(params: QuarterCarParams, law: object, omegas: np.ndarray, *, newton: bool, tol: float,
             max_periods: int) -> list[Run]:
    out = []
    for w in omegas:
        t0 = time.perf_counter()
        r = steady_state(params, law, float(w), AMP, newton=newton, tol=tol, max_periods=max_periods)
        dt = time.perf_counter() - t0
        out.append(Run(dt, np.array([r.T_acc, r.T_susp, r.T_tire]), r.periods, r.converged, r.status,
                       r.sliding_fraction))
    return out


def reference_runs(name: str, gains: dict[str, float], params: QuarterCarParams, omegas: np.ndarray, *,
                   rtol: float, tol: float, max_periods: int) -> list[Run]:
    out = []
    for w in omegas:
        t0 = time.perf_counter()
        r = Reference(name, gains, params.m1_kg, params.m2_kg, params.k1_N_m, params.k2_N_m, float(w), AMP,
                      rtol=rtol).steady(tol=tol, max_periods=max_periods)
        dt = time.perf_counter() - t0
        out.append(Run(dt, np.array([r.T_acc, r.T_susp, r.T_tire]), r.periods, r.settled, r.reason))
    return out


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a / b - 1.0)))


@dataclass
class Row:
    law: str
    n: int
    n_cmp: int
    settled: dict[str, int]
    cmd1: float
    cmd1_cmp: float
    cmd2: float
    newton: float
    plain: float
    ref: float
    agree_ref: float
    agree_plain: float
    periods_plain: int
    periods_ref: int
    closed_s: float = math.nan
    agree_closed: float = math.nan


def bench_law(name: str, args: argparse.Namespace, cmd: list[str], params: QuarterCarParams, omegas: np.ndarray,
              spec: str) -> Row:
    law = make_law(name, {}, omega1_rad_s=params.omega1_rad_s, m1_kg=params.m1_kg)
    gains = si_gains(law)
    cmd1, rows = time_command(cmd, name, spec, 1, args.repeat)
    cmd2, rows2 = time_command(cmd, name, spec, 2, args.repeat)
    saq_T = [np.array([float(r[k]) if r["status"] == "converged" else math.nan for k in T_NAMES]) for r in rows]
    saq_ok = [r["status"] == "converged" for r in rows]
    if [r["status"] for r in rows] != [r["status"] for r in rows2]:
        print(f"  {name}: --jobs 1 and --jobs 2 statuses differ")
    newton = saq_runs(params, law, omegas, newton=True, tol=1e-6, max_periods=400)
    plain = saq_runs(params, law, omegas, newton=False, tol=args.tol, max_periods=args.max_periods)
    # The reference has no sliding mode: where SAQ's Filippov solution slides (type 2 on
    # x1' = 0) its restarts are no solution of it (and run into the period cap at hundreds
    # of restarts a period), so it is not run there; those frequencies are left out.
    slides = [r.sliding > 0.0 for r in newton]
    ref_at = [i for i in range(len(omegas)) if not slides[i]]
    ref_some = reference_runs(name, gains, params, omegas[ref_at], rtol=args.rtol, tol=args.tol,
                              max_periods=args.max_periods)
    ref = [Run(0.0, np.full(3, math.nan), 0, False, "not run") for _ in omegas]
    for i, r in zip(ref_at, ref_some):
        ref[i] = r
    cmp = [i for i in range(len(omegas)) if saq_ok[i] and newton[i].ok and plain[i].ok and ref[i].ok]
    left = [i for i in range(len(omegas)) if i not in cmp]
    for i in left:
        why = [f"SAQ {rows[i]['status']}" if not saq_ok[i] else "",
               f"plain {plain[i].note}" if not plain[i].ok else "",
               f"reference: {ref[i].note}" if not ref[i].ok and not slides[i] else "",
               f"SAQ slides on x1' = 0 for {newton[i].sliding:.0%} of the period (reference not run: it has no "
               "sliding mode)" if slides[i] else ""]
        print(f"  {name} w = {omegas[i]:.4g} rad/s left out: " + "; ".join(w for w in why if w))
    s = lambda runs: sum(runs[i].seconds for i in cmp)  # noqa: E731
    # The command cannot be told to skip frequencies: its time on the compared ones is its
    # wall time times their share of the in-process Newton time (a share, so a load that
    # slows both alike cancels; subtracting the left-out ones' time did not).
    newton_all = sum(r.seconds for r in newton)
    share = sum(newton[i].seconds for i in cmp) / newton_all if newton_all > 0.0 else 1.0
    cmd1_cmp = cmd1 * share
    if left:
        print(f"  {name}: {len(left)} of {len(omegas)} frequencies left out; command --jobs 1 {cmd1:.3f} s, "
              f"--jobs 2 {cmd2:.3f} s over all, compared share of the Newton time {share:.3f}")
    row = Row(
        law=name, n=len(omegas), n_cmp=len(cmp),
        settled={"saq": sum(saq_ok), "plain": sum(r.ok for r in plain), "ref": sum(r.ok for r in ref)},
        cmd1=cmd1, cmd1_cmp=cmd1_cmp, cmd2=cmd2 * cmd1_cmp / cmd1,
        newton=s(newton), plain=s(plain), ref=s(ref),
        agree_ref=max((rel_diff(ref[i].T, saq_T[i]) for i in cmp), default=math.nan),
        agree_plain=max((rel_diff(plain[i].T, saq_T[i]) for i in cmp), default=math.nan),
        periods_plain=sum(plain[i].periods for i in cmp), periods_ref=sum(ref[i].periods for i in cmp),
    )
    if name == "passive":
        c = law.gains()["c_Ns_m"]
        t0 = time.perf_counter()
        cf = passive_transmissibility(params, c, omegas)
        row.closed_s = time.perf_counter() - t0
        row.agree_closed = max(rel_diff(saq_T[i], cf[i]) for i in range(len(omegas)) if saq_ok[i])
        print(f"  passive: reference vs closed form max |dT|/T = "
              f"{max(rel_diff(ref[i].T, cf[i]) for i in cmp):.2e}")
    worst = max(cmp, key=lambda i: rel_diff(ref[i].T, saq_T[i])) if cmp else None
    if worst is not None:
        print(f"  {name}: worst reference agreement at w = {omegas[worst]:.4g} rad/s "
              f"({ref[worst].periods} reference periods, {plain[worst].periods} plain, {newton[worst].periods} Newton)")
    return row


def table_row(r: Row) -> str:
    st = r.settled
    return (f"| {r.law} | {r.n_cmp}/{r.n} ({st['saq']}, {st['plain']}, {st['ref']}) | {r.cmd1_cmp:.3f}"
            f"{'*' if r.n_cmp < r.n else ''} | {r.newton:.3f} | {r.plain:.3f} | {r.ref:.2f} | "
            f"{r.ref / r.cmd1_cmp:.0f}× | {r.plain / r.newton:.1f}× | {r.ref / r.plain:.1f}× | "
            f"{r.agree_ref:.1e} | {r.agree_plain:.1e} | {r.cmd2:.3f} | {r.ref / r.cmd2:.0f}× |")


def rtol_check(names: list[str], params: QuarterCarParams, omegas: list[float], rtol: float, tol: float,
               max_periods: int) -> None:
    print(f"Reference rtol {rtol:g} against rtol 1e-11 (state tol {tol:g}), max |dT|/T:")
    for name in names:
        law = make_law(name, {}, omega1_rad_s=params.omega1_rad_s, m1_kg=params.m1_kg)
        gains = si_gains(law)
        parts = []
        for w in omegas:
            a, b = (reference_runs(name, gains, params, np.array([w]), rtol=r, tol=tol, max_periods=max_periods)[0]
                    for r in (rtol, 1e-11))
            parts.append(f"w {w:g}: {rel_diff(a.T, b.T):.1e}" if a.ok and b.ok else f"w {w:g}: not settled")
        print(f"  {name:9s} " + "  ".join(parts))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--laws", default=",".join(THESIS_LAWS), help="comma-separated subset of the thesis laws")
    ap.add_argument("--quick", action="store_true", help="10 frequencies, one repeat, one rtol-check frequency")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each command (best reported)")
    ap.add_argument("--rtol", type=float, default=1e-9,
                    help="the reference's DOP853 rtol (1e-8 leaves a period-to-period noise near --tol: "
                         "type 1 at 47 rad/s does not settle in 3000 periods)")
    ap.add_argument("--tol", type=float, default=1e-8,
                    help="state agreement of successive periods for the reference and SAQ plain")
    ap.add_argument("--max-periods", type=int, default=1000, help="cap of the reference and SAQ plain")
    ap.add_argument("--rtol-check", default="2,5,8.16", help="frequencies (rad/s) of the rtol check")
    ap.add_argument("--saq", default=None, help="command that runs saq (default: the console script next to python)")
    args = ap.parse_args()
    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    bad = [n for n in names if n not in THESIS_LAWS]
    if bad:
        ap.error(f"--laws: not thesis laws: {', '.join(bad)} (choose from {', '.join(THESIS_LAWS)})")
    n = 10 if args.quick else 40
    repeat = 1 if args.quick else args.repeat
    args.repeat = repeat
    spec = f"1:150:{n}"
    omegas = log_omegas(1.0, 150.0, n)
    params = preset(PRESET)
    cmd = args.saq.split() if args.saq else saq_command()
    print(f"SAQ: {' '.join(cmd)} sweep --engine ideal --law L --preset {PRESET} --omega {spec} --jobs 1|2 "
          f"--out TMP (best of {repeat})")
    print(f"python {sys.version.split()[0]}, cpus {os.cpu_count()}, load {os.getloadavg()[0]:.2f}, "
          f"PYTHONPATH={os.environ.get('PYTHONPATH', '')!r}")
    checks = [float(w) for w in args.rtol_check.split(",")][: 1 if args.quick else None]
    rtol_check(names, params, checks, args.rtol, args.tol, args.max_periods)
    rows = []
    for name in names:
        print(f"{name}:", flush=True)
        rows.append(bench_law(name, args, cmd, params, omegas, spec))
        print("  " + table_row(rows[-1]), flush=True)
    print(f"\nload at the end {os.getloadavg()[0]:.2f}. Times in s over the compared frequencies; "
          f"reference DOP853 rtol {args.rtol:g}, state tol {args.tol:g} (plain too), cap {args.max_periods} periods.")
    print("| law | compared / settled (SAQ, plain, ref) | SAQ command --jobs 1 | SAQ Newton | SAQ plain | reference "
          "| total ref/cmd | algorithmic plain/Newton | integrator ref/plain | max dT/T ref vs SAQ | plain vs SAQ "
          "| --jobs 2 | ref/cmd --jobs 2 |")
    print("|" + "---|" * 13)
    for r in rows:
        print(table_row(r))
    if any(r.n_cmp < r.n for r in rows):
        print("* command wall time times the compared frequencies' share of the in-process Newton time (--jobs 2 too)")
    print(f"Periods summed over the compared frequencies (plain / reference): "
          + ", ".join(f"{r.law} {r.periods_plain}/{r.periods_ref}" for r in rows))
    for r in rows:
        if r.law == "passive":
            print(f"passive closed form (saq_sweep.analysis.ride.passive_transmissibility): {r.closed_s * 1e3:.2f} ms "
                  f"for {r.n} frequencies, SAQ vs closed form max |dT|/T {r.agree_closed:.1e}; "
                  f"SAQ command / closed form {r.cmd1 / r.closed_s:.0f}×")
    from results import write_results

    def r3(x: float) -> float | None:
        return None if not math.isfinite(x) else float(f"{x:.3g}")

    write_results("bench_sweep", {
        "preset": PRESET, "amplitude_m": AMP, "omega": spec, "repeat": repeat, "rtol": args.rtol, "tol": args.tol,
        "max_periods": args.max_periods,
        "laws": [{"law": r.law, "compared": f"{r.n_cmp}/{r.n}",
                  "command_jobs1_s": round(r.cmd1_cmp, 4), "command_share_scaled": r.n_cmp < r.n,
                  "newton_s": round(r.newton, 4), "plain_s": round(r.plain, 4), "reference_s": round(r.ref, 3),
                  "total_ref_over_cmd": round(r.ref / r.cmd1_cmp, 1),
                  "algorithmic_plain_over_newton": round(r.plain / r.newton, 2),
                  "integrator_ref_over_plain": round(r.ref / r.plain, 2),
                  "max_dT_over_T_ref": r3(r.agree_ref), "max_dT_over_T_plain": r3(r.agree_plain),
                  "command_jobs2_s": round(r.cmd2, 4), "total_ref_over_cmd_jobs2": round(r.ref / r.cmd2, 1)}
                 for r in rows],
        "passive_closed_form": [{"frequencies": r.n, "closed_form_ms": round(r.closed_s * 1e3, 3),
                                 "max_dT_over_T_vs_SAQ": r3(r.agree_closed),
                                 "command_over_closed_form": round(r.cmd1 / r.closed_s)}
                                for r in rows if r.law == "passive"],
    }, script=__file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
