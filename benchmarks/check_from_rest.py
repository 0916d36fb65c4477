"""Issue 14, must-show 1: the ideal engine's default result (from rest, Newton shooting
only accelerating the from-rest transient) against long plain integration from rest
(no Newton at all), for every thesis law of Table 2.1 / §3.4.2 -- passive, types 1, 2,
2*, 3, 4 at their Fig. 3.25 / Fig. 4.4 gains -- on ``chalasani`` (Table 3.1),
A = 10 mm, 40 log-spaced frequencies of 1-150 rad/s (240 points).

The plain reference integrates period after period from rest until the response
repeats after m <= 8 periods within 1e-11 (state and sampled peaks), at most
``--max-periods`` (default 20 000) periods.  A point agrees when both have the same
status and, where both converged, the same period multiple and T_acc, T_susp, T_tire
within 1e-6 (relative).  Where the reference does not settle within its budget the
default must not report numbers either.

    python benchmarks/check_from_rest.py [--laws passive,type1,...] [--max-periods N] [--every K]

Prints one line per point and a summary; exit status 1 if any point disagrees.
``tests/test_from_rest.py`` runs a subset of the same check in CI.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from saq_controller.laws import make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import SteadyState, log_omegas, steady_state

THESIS_LAWS = ("passive", "type1", "type2", "type2star", "type3", "type4")


def thesis_laws(text: str, prog: str) -> list[str] | None:
    """The comma-separated ``--laws`` of a check script; None (after one error line on
    stderr, ``<prog>: error: --laws: ...``) if one is not a thesis law."""
    laws = [s for s in text.split(",") if s]
    bad = [s for s in laws if s not in THESIS_LAWS]
    if bad:
        print(f"{prog}: error: --laws: not a thesis law: {bad[0]}", file=sys.stderr)
        return None
    return laws
T_NAMES = ("T_acc", "T_susp", "T_tire")
RTOL = 1e-6


def compare(default: SteadyState, plain: SteadyState) -> tuple[bool, float]:
    """(agree, max relative T difference; NaN unless both converged)."""
    if default.status != plain.status:
        return False, math.nan
    if not default.converged:
        return True, math.nan
    d = max(abs(getattr(default, k) / getattr(plain, k) - 1.0) for k in T_NAMES)
    return d <= RTOL and default.period_multiple == plain.period_multiple, d


def check_point(law_name: str, omega: float, max_periods: int) -> tuple[bool, str]:
    p = preset("chalasani")
    law = make_law(law_name, {}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    t0 = time.perf_counter()
    a = steady_state(p, law, omega, 0.01)
    t1 = time.perf_counter()
    b = steady_state(p, law, omega, 0.01, newton=False, tol=1e-11, max_periods=max_periods)
    t2 = time.perf_counter()
    ok, d = compare(a, b)
    if a.converged != b.converged and not b.converged and b.periods >= max_periods:
        ok = False  # the default reports numbers where long integration does not settle
    line = (f"{law_name:9s} {omega:8.3f}  default {a.status:13s} m={a.period_multiple} {a.periods:4d} periods "
            f"{t1 - t0:6.3f} s | plain {b.status:13s} m={b.period_multiple} {b.periods:5d} periods {t2 - t1:6.2f} s"
            f" | max rel diff {d:.1e} {'ok' if ok else 'DIFFERS'}")
    return ok, line


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--laws", default=",".join(THESIS_LAWS))
    ap.add_argument("--max-periods", type=int, default=20000)
    ap.add_argument("--every", type=int, default=1, help="every K-th of the 40 frequencies")
    a = ap.parse_args(argv)
    laws = thesis_laws(a.laws, "check_from_rest")
    if laws is None:
        return 2
    n_ok = n = 0
    t0 = time.perf_counter()
    for name in laws:
        for w in log_omegas(1.0, 150.0, 40)[:: a.every]:
            ok, line = check_point(name, float(w), a.max_periods)
            print(line, flush=True)
            n += 1
            n_ok += ok
    print(f"{n_ok}/{n} points agree within {RTOL:g} ({time.perf_counter() - t0:.0f} s)")
    return 0 if n_ok == n else 1


if __name__ == "__main__":
    sys.exit(main())
