#!/usr/bin/env python3
"""The start-up floor of any Python command (issue 17, must-show 1): wall time of a bare
interpreter (``python -c pass``) and of ``import numpy``, best of ``--repeat`` fresh
processes each, beside 1/100 of each thesis law's reference time from the README's
like-for-like table (``bench_sweep.py``): a whole ``saq sweep`` command cannot be 100x
faster than the reference where the floor alone exceeds that budget.

``--python PY`` also times ``import numba`` and the first call of one small cached
``@njit`` function in PY's environment (numba is not a SAQ dependency: give it a venv
that has it), in a scratch folder, so the first run compiles and the later ones load
the cache.

    .venv/bin/python benchmarks/startup_floor.py [--repeat 5] [--python /tmp/nbv/bin/python]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time

#: Reference seconds of the README's like-for-like table (bench_sweep.py; rerun it for today's).
REFERENCE_S = {"passive": 8.90, "type1": 37.27, "type2": 3.84, "type2star": 10.09, "type3": 47.60, "type4": 11.12}

KERNEL = """
import numba
@numba.njit(cache=True)
def horner(c, x):
    acc = 0.0
    for k in range(len(c) - 1, -1, -1):
        acc = acc * x + c[k]
    return acc
"""


def best_wall_s(cmd: list[str], repeat: int, cwd: str | None = None) -> tuple[float, list[float]]:
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=cwd, capture_output=True)
        runs.append(time.perf_counter() - t0)
    return min(runs), runs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--python", default=None, help="an interpreter with numba, for its start-up")
    a = ap.parse_args()
    if a.repeat < 1:
        raise SystemExit("startup_floor: error: --repeat: must be >= 1")
    bare, bare_runs = best_wall_s([sys.executable, "-c", "pass"], a.repeat)
    numpy, numpy_runs = best_wall_s([sys.executable, "-c", "import numpy"], a.repeat)
    out: dict = {"repeat": a.repeat,
                 "floor": [{"command": "python -c pass", "best_ms": round(bare * 1e3, 1),
                            "runs_ms": [round(x * 1e3, 1) for x in bare_runs]},
                           {"command": "python -c 'import numpy'", "best_ms": round(numpy * 1e3, 1),
                            "runs_ms": [round(x * 1e3, 1) for x in numpy_runs]}],
                 "budgets (1/100 of REFERENCE_S, a constant of the script)": [
                     {"law": law, "reference_s": ref, "budget_ms": round(ref * 10), "floor_ms": round(numpy * 1e3),
                      "100x possible": ref * 10 > numpy * 1e3} for law, ref in REFERENCE_S.items()]}
    print(f"python -c pass: {bare * 1e3:.0f} ms; with import numpy: {numpy * 1e3:.0f} ms (best of {a.repeat})")
    print("| law | reference s | 1/100 of it, ms | floor, ms | 100x possible |")
    print("|---|---|---|---|---|")
    for law, ref in REFERENCE_S.items():
        print(f"| {law} | {ref:.2f} | {ref * 10:.0f} | {numpy * 1e3:.0f} | {'yes' if ref * 10 > numpy * 1e3 else 'no'} |")
    if a.python:
        with tempfile.TemporaryDirectory() as tmp:
            with open(f"{tmp}/kern.py", "w") as f:
                f.write(KERNEL)
            own_bare, _ = best_wall_s([a.python, "-c", "pass"], a.repeat)
            imp, _ = best_wall_s([a.python, "-c", "import numba"], a.repeat)
            call = "import numpy as np, kern; kern.horner(np.array([1.0, 2.0]), 0.5)"
            first, _ = best_wall_s([a.python, "-c", call], 1, cwd=tmp)
            cached, _ = best_wall_s([a.python, "-c", call], a.repeat, cwd=tmp)
            base, _ = best_wall_s([a.python, "-c", "import numpy"], a.repeat)
        print(f"{a.python}: import numba {(imp - own_bare) * 1e3:.0f} ms beyond its bare interpreter; one small @njit "
              f"function, first call beyond import numpy: {(first - base) * 1e3:.0f} ms (compiling), "
              f"{(cached - base) * 1e3:.0f} ms (cache loaded)")
        out["numba"] = {"python": a.python, "import_numba_beyond_bare_ms": round((imp - own_bare) * 1e3),
                        "first_call_compiling_beyond_numpy_ms": round((first - base) * 1e3),
                        "first_call_cached_beyond_numpy_ms": round((cached - base) * 1e3)}
    from results import write_results
    write_results("startup_floor", out, script=__file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
