"""Issue 14, must-show 1 (graph half): the node graph against the ideal engine over the
whole band, for every thesis law of Table 2.1 / §3.4.2 -- passive, types 1, 2, 2*, 3, 4
at their default (Fig. 3.25 / Fig. 4.4) gains -- on ``chalasani`` (Table 3.1),
A = 10 mm, 40 log-spaced frequencies of 1-150 rad/s.

Both engines run through the CLI with its default options, exactly as a user would:
``saq sweep --engine graph`` (plant, controller and sweep nodes in lockstep, 1 kHz) and
``saq sweep`` (the ideal engine), each frequency from rest in both (``--start rest``,
the default).  Per law it prints the largest relative
difference |graph/ideal - 1| of T_acc, T_susp, T_tire over the frequencies where both
converge, how many those are, and the frequencies where any of the three exceeds the
2 % bar (``BAR``).  The CSVs stay in ``--keep DIR`` if given.

    FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/shm_loopback.xml ROS_DOMAIN_ID=<id> \\
        .venv/bin/python benchmarks/check_graph_band.py [--laws passive,type1,...] [--omega 1:150:40] [--keep DIR]

Exit status 1 if any frequency where both converge exceeds the bar, 2 on bad input.
The full run (6 laws x 40 frequencies through the graph) takes long on a loaded
machine; ``--laws`` / ``--omega`` run a subset.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from saq_plant.model.steady import Transmissibility
from saq_sweep.cli.common import omega_spec

from check_from_rest import THESIS_LAWS, thesis_laws  # this folder: the script's own sys.path[0]

#: Issue 14's acceptance bar for graph vs ideal (relative, each of the three T).
BAR = 0.02


def run_sweep(law: str, omega: str, out: Path, engine: str) -> Transmissibility:
    """One ``saq sweep`` through the CLI (a subprocess: the graph needs its own rclpy
    context, and the CLI's defaults are what is checked)."""
    cmd = [sys.executable, "-m", "saq_sweep.cli", "sweep", "--law", law, "--preset", "chalasani",
           "--omega", omega, "--engine", engine, "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()[-400:]}")
    return Transmissibility.from_csv((out / "transmissibility.csv").read_text(), label=f"{law} {engine}")


@dataclass(frozen=True)
class Row:
    """One CSV row of a sweep (``Transmissibility.from_csv`` keeps columns, not rows)."""

    omega_rad_s: float
    status: str
    T: tuple[float, float, float]  # T_acc, T_susp, T_tire (NaN where not converged)
    period_multiple: int

    @property
    def converged(self) -> bool:
        return self.status == "converged"


def rows(tr: Transmissibility) -> dict[float, Row]:
    """The sweep's rows by frequency (rounded to 1e-9 rad/s: a stepped or continuous
    sweep writes them in its own order)."""
    pm = tr.period_multiple if tr.period_multiple is not None else [1] * len(tr.status)
    return {round(float(w), 9): Row(float(w), s, (float(a), float(b), float(c)), int(m))
            for w, a, b, c, s, m in zip(tr.omega_rad_s, tr.T_acc, tr.T_susp, tr.T_tire, tr.status, pm)}


def rel_diff(a: Row, b: Row) -> float:
    """Largest |a/b - 1| over T_acc, T_susp, T_tire."""
    return max(abs(x / y - 1.0) for x, y in zip(a.T, b.T))


def compare(graph: Transmissibility, ideal: Transmissibility) -> tuple[float, int, list[tuple[float, float]]]:
    """(largest relative difference where both converge, how many such frequencies,
    [(omega, difference)] above ``BAR``)."""
    ideal_at = rows(ideal)
    diffs = [(g.omega_rad_s, rel_diff(g, ideal_at[k])) for k, g in rows(graph).items()
             if k in ideal_at and g.converged and ideal_at[k].converged]
    worst = max((d for _, d in diffs), default=math.nan)
    return worst, len(diffs), [(w, d) for w, d in diffs if d > BAR]


def multiples(graph: Transmissibility, ideal: Transmissibility, omega: float) -> str:
    """' (period multiple m ideal vs graph)' at ``omega`` where they differ: the two
    engines then settled on different orbits, which the bar cannot excuse."""
    k = round(omega, 9)
    mi, mg = rows(ideal)[k].period_multiple, rows(graph)[k].period_multiple
    return "" if mi == mg else f" (m {mi} ideal, {mg} graph)"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--laws", default=",".join(THESIS_LAWS))
    ap.add_argument("--omega", type=omega_spec, default=(1.0, 150.0, 40), metavar="START:STOP:N",
                    help="as saq sweep --omega (default 1:150:40)")
    ap.add_argument("--keep", type=Path, default=None, metavar="DIR", help="keep the sweeps' folders here")
    a = ap.parse_args(argv)
    laws = thesis_laws(a.laws, "check_graph_band")
    if laws is None:
        return 2
    omega = f"{a.omega[0]!r}:{a.omega[1]!r}:{a.omega[2]}"
    with tempfile.TemporaryDirectory() as tmp:
        root = a.keep if a.keep is not None else Path(tmp)
        failed = False
        print(f"| law | both converge | ideal converged, graph not | max rel diff | above {BAR:.0%} (ω rad/s: diff) |")
        print("|---|---|---|---|---|")
        for law in laws:
            try:
                ideal = run_sweep(law, omega, root / f"{law}_ideal", "ideal")
                graph = run_sweep(law, omega, root / f"{law}_graph", "graph")
            except RuntimeError as exc:  # the sweep's own one-line error, passed on
                print(f"check_graph_band: error: {law}: {exc}", file=sys.stderr)
                return 1
            worst, n, over = compare(graph, ideal)
            ideal_at = rows(ideal)
            g_miss = [r.omega_rad_s for k, r in rows(graph).items() if not r.converged and ideal_at[k].converged]
            failed |= bool(over)
            print(f"| {law} | {n} of {len(ideal_at)} | "
                  f"{', '.join(f'{w:.3g}' for w in g_miss) or '-'} | {worst:.2e} | "
                  f"{', '.join(f'{w:.3g}: {d:.1%}{multiples(graph, ideal, w)}' for w, d in over) or '-'} |", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
