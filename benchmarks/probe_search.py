"""Issue 14, must-show 2: a search for coexisting stable orbits and jumps.

For every thesis law of Table 2.1 / §3.4.2 (passive, types 1, 2, 2*, 3, 4 at their
default gains) on each of the three presets (``chalasani``, Table 3.1; ``rig``,
Table 4.1; ``vehicle``, §4.5), A = 10 mm, it runs through the CLI

* ``saq sweep --probe N`` (from rest plus N deterministic starts per frequency,
  ``steady.probe_states``): every frequency where more than one distinct stable orbit
  was found, with each orbit's T_acc, period multiple m, Floquet radius and the starts
  that reached it (``run.yaml``'s ``orbits``);
* ``saq sweep --start up`` and ``--start down`` (a stepped sine each way): every
  frequency where the two converge to different responses (T_acc, T_susp or T_tire
  apart by more than 1e-6 relative, or different m) -- a jump.

Output: a markdown report on stdout; with ``--figure PATH`` the up/down pair with the
largest jump drawn (``saq_sweep.plots.transmissibility.plot_transmissibility``); ``--keep DIR`` keeps
the sweeps' folders (and a rerun with the same ``--keep`` reads the sweeps already
completed there instead of recomputing them).

    PYTHONPATH=... .venv/bin/python benchmarks/probe_search.py [--probe 2] [--omega 1:150:16]
        [--laws ...] [--presets ...] [--jobs 2] [--figure docs/jump.png] [--keep DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml

from saq_plant.model.params import PRESETS
from saq_plant.model.steady import Transmissibility
from saq_sweep.cli.common import omega_spec

from check_graph_band import THESIS_LAWS, Row, rel_diff, rows  # this folder: the script's own sys.path[0]

#: Two responses differ when any T differs by more than this (the steady test's tol).
RTOL = 1e-6
T_KEYS = ("T_acc", "T_susp", "T_tire")


def run_sweep(out: Path, law: str, preset: str, omega: str, *extra: str) -> tuple[Transmissibility, dict[str, Any]]:
    """One ``saq sweep`` (ideal engine) through the CLI: its CSV and run.yaml.  A folder
    that already holds a completed sweep (``--keep`` of an earlier run) is read, not
    recomputed."""
    done = out / "run.yaml"
    if not (done.is_file() and yaml.safe_load(done.read_text()).get("completed") is True):
        _run_cli(out, law, preset, omega, *extra)
    tr = Transmissibility.from_csv((out / "transmissibility.csv").read_text(), label=f"{law} {preset} {extra}")
    return tr, yaml.safe_load(done.read_text())


def _run_cli(out: Path, law: str, preset: str, omega: str, *extra: str) -> None:
    cmd = [sys.executable, "-m", "saq_sweep.cli", "sweep", "--law", law, "--preset", preset, "--omega", omega,
           "--out", str(out), *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[3:])}: {proc.stderr.strip()[-400:]}")


def jumps(up: Transmissibility, down: Transmissibility) -> list[tuple[float, Row, Row]]:
    """Frequencies where the ascending and descending stepped sines disagree:
    (omega, up row, down row) -- different status, period multiple, or a T apart by
    more than ``RTOL``."""
    down_at = rows(down)
    out = []
    for k, u in sorted(rows(up).items()):
        d = down_at[k]
        if u.status != d.status or (u.converged and (u.period_multiple != d.period_multiple or rel_diff(u, d) > RTOL)):
            out.append((u.omega_rad_s, u, d))
    return out


def _row(r: Row) -> str:
    if not r.converged:
        return f"`{r.status}`"
    return f"T_acc {r.T[0]:.4g}, T_susp {r.T[1]:.4g}, T_tire {r.T[2]:.4g} (m={r.period_multiple})"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--laws", default=",".join(THESIS_LAWS))
    ap.add_argument("--presets", default=",".join(PRESETS))
    ap.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 16), metavar="START:STOP:N",
                    help="as saq sweep --omega (default 1:150:16)")
    ap.add_argument("--probe", type=int, default=2, metavar="N", help="saq sweep --probe N (default 2)")
    ap.add_argument("--jobs", type=int, default=0, help="saq sweep --jobs for the probe sweeps")
    ap.add_argument("--figure", type=Path, default=None, help="draw the largest jump's up/down pair here")
    ap.add_argument("--keep", type=Path, default=None, metavar="DIR", help="keep the sweeps' folders here")
    a = ap.parse_args(argv)
    laws = [s for s in a.laws.split(",") if s]
    presets = [s for s in a.presets.split(",") if s]
    for flag, names, known in (("--laws", laws, THESIS_LAWS), ("--presets", presets, tuple(PRESETS))):
        bad = [s for s in names if s not in known]
        if bad:
            print(f"probe_search: error: {flag}: unknown: {bad[0]}", file=sys.stderr)
            return 2
    if a.probe < 1:
        print(f"probe_search: error: --probe: must be >= 1 (got {a.probe})", file=sys.stderr)
        return 2
    omega = f"{a.omega[0]!r}:{a.omega[1]!r}:{a.omega[2]}"
    multi_lines: list[str] = []
    jump_lines: list[str] = []
    multi_rows: list[dict[str, Any]] = []
    jump_rows: list[dict[str, Any]] = []
    best: tuple[float, str, str, Transmissibility, Transmissibility] | None = None
    with tempfile.TemporaryDirectory() as tmp:
        root = a.keep if a.keep is not None else Path(tmp)
        for preset in presets:
            for law in laws:
                base = root / f"{preset}_{law}"
                try:
                    _, rec = run_sweep(Path(f"{base}_probe"), law, preset, omega, "--probe", str(a.probe),
                                       "--jobs", str(a.jobs))
                    up, _ = run_sweep(Path(f"{base}_up"), law, preset, omega, "--start", "up")
                    down, _ = run_sweep(Path(f"{base}_down"), law, preset, omega, "--start", "down")
                except RuntimeError as exc:
                    print(f"probe_search: error: {preset} {law}: {exc}", file=sys.stderr)
                    return 1
                for row in rec.get("orbits", []):
                    if len(row["orbits"]) > 1:
                        desc = "; ".join(
                            f"T_acc {o['T_acc']:.4g}, m={o['period_multiple']}, |μ| {o['floquet_radius']:.3f} "
                            f"({', '.join(o['found_by'])})" for o in row["orbits"])
                        first = row["orbits"][0]
                        spread = max(abs(o[k] / first[k] - 1.0) for o in row["orbits"] for k in T_KEYS)
                        multi_lines.append(f"| {preset} | {law} | {row['omega_rad_s']:.4g} | {len(row['orbits'])} "
                                           f"| {spread:.2g} | {desc} |")
                        multi_rows.append({"preset": preset, "law": law, "omega_rad_s": round(row["omega_rad_s"], 4),
                                           "orbits": len(row["orbits"]), "max_rel_T_diff": float(f"{spread:.2g}"),
                                           "each orbit (found by)": desc})
                for w, u, d in jumps(up, down):
                    diff = f"{rel_diff(u, d):.2g}" if u.converged and d.converged else "-"
                    jump_lines.append(f"| {preset} | {law} | {w:.4g} | {_row(u)} | {_row(d)} | {diff} |")
                    jump_rows.append({"preset": preset, "law": law, "omega_rad_s": round(w, 4), "up": _row(u),
                                      "down": _row(d), "max_rel_T_diff": diff})
                    size = abs(math.log(u.T[0] / d.T[0])) if u.converged and d.converged else 0.0
                    if best is None or size > best[0]:
                        best = (size, preset, law, dataclasses.replace(up, label=f"{law} ({preset}) stepped up"),
                                dataclasses.replace(down, label=f"{law} ({preset}) stepped down"))
                print(f"# {preset} {law} done", file=sys.stderr, flush=True)
    print(f"Probe search: --probe {a.probe}, --omega {omega}, presets {', '.join(presets)}, "
          f"laws {', '.join(laws)}.\n")
    print("Frequencies with more than one stable orbit:\n")
    print("| preset | law | ω (rad/s) | orbits | max rel T diff | each orbit (found by) |\n|---|---|---|---|---|---|")
    print("\n".join(multi_lines) or "| (none) | | | | | |")
    print("\nStepped sine up vs down (a jump where they differ):\n")
    print("| preset | law | ω (rad/s) | up | down | max rel T diff |\n|---|---|---|---|---|---|")
    print("\n".join(jump_lines) or "| (none) | | | | | |")
    if a.figure is not None and best is not None:
        from saq_sweep.plots.transmissibility import plot_transmissibility

        _, preset, law, up, down = best
        plot_transmissibility([up, down], a.figure, natural_frequencies_rad_s=PRESETS[preset].natural_frequencies_rad_s(),
                              title=f"{law} on {preset}: stepped sine up vs down (A = 10 mm)")
        print(f"\nfigure: {a.figure} ({preset} {law})")
    from results import write_results
    write_results("probe_search", {"probe": a.probe, "omega": omega, "presets": presets, "laws": laws,
                                   "figure": None if a.figure is None else str(a.figure),
                                   "more than one stable orbit": multi_rows or [{"result": "none"}],
                                   "stepped sine up vs down differ": jump_rows or [{"result": "none"}]},
                  script=__file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
