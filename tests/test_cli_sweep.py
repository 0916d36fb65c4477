"""``saq sweep --engine ideal``: outputs and bad-input handling, through a subprocess.

The command is run as ``python -m saq_sweep.cli`` with the interpreter running the
tests (PYTHONPATH inherited), in pytest's ``tmp_path``.
"""

from __future__ import annotations

import csv
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from saq_plant.model.params import preset

HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits"


def saq(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args],
                          capture_output=True, text=True, timeout=timeout)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_sweep_writes_csv_and_run_yaml(tmp_path):
    """transmissibility.csv: exactly the header, N rows, w log-spaced START..STOP;
    run.yaml: every parameter (law, gains, options, quarter-car parameters, derived
    frequencies) and the package versions."""
    out = tmp_path / "out"
    proc = saq("sweep", "--engine", "ideal", "--law", "type1", "--zeta", "0.5", "--preset", "chalasani",
               "--omega", "2:120:7", "--amplitude", "0.02", "--out", str(out), "--history", "4")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    text = (out / "transmissibility.csv").read_text()
    assert text.splitlines()[0] == HEADER
    rows = _rows(out / "transmissibility.csv")
    assert len(rows) == 7
    omegas = np.array([float(r["omega_rad_s"]) for r in rows])
    np.testing.assert_allclose(omegas, np.geomspace(2.0, 120.0, 7), rtol=1e-12)
    assert omegas[0] == 2.0 and omegas[-1] == pytest.approx(120.0, rel=1e-14)
    for r in rows:
        assert r["status"] in ("converged", "not_converged", "diverged", "chattering")
        assert int(r["periods"]) >= 1
        if r["status"] == "converged":
            assert all(float(r[k]) > 0 and math.isfinite(float(r[k])) for k in ("T_acc", "T_susp", "T_tire"))
    assert sum(r["status"] == "converged" for r in rows) == 7

    run = yaml.safe_load((out / "run.yaml").read_text())
    assert run["engine"] == "ideal" and run["law"] == "type1"
    p = preset("chalasani")
    assert run["law_gains"]["c_Ns_m"] == pytest.approx(2 * 0.5 * p.omega1_rad_s * p.m1_kg, rel=1e-12)
    opts = run["options"]
    for key in ("zeta", "zeta0", "alpha", "zeta_on", "zeta_off", "damper", "capacity", "zero_finder",
                "steps_per_period", "max_periods", "amplitude_m", "omega"):
        assert key in opts, key
    assert opts["zeta"] == 0.5 and opts["amplitude_m"] == 0.02 and opts["zero_finder"] == "exact"
    assert opts["omega"]["start_rad_s"] == 2.0 and opts["omega"]["stop_rad_s"] == 120.0 and opts["omega"]["n"] == 7
    assert run["params"]["m1_kg"] == 240.0 and run["params"]["m2_kg"] == 36.0
    assert run["params"]["k1_N_m"] == 16000.0 and run["params"]["k2_N_m"] == 160000.0
    assert run["omega1_rad_s"] == pytest.approx(p.omega1_rad_s)
    # Versions of what the run used: the ideal engine imports no scipy (start-up time).
    for dist in ("python", "numpy", "saq_plant", "saq_controller", "saq_sweep"):
        assert dist in run["versions"] and run["versions"][dist], dist
    import numpy

    assert run["versions"]["numpy"] == numpy.__version__

    hist_files = sorted(out.glob("history*.csv"))
    assert len(hist_files) == 1
    hist = _rows(hist_files[0])
    assert len(hist) > 50
    for col in ("t_s", "x1ddot_m_s2", "z_m", "vr_m_s", "fd_N", "locked"):
        assert col in hist[0], col
    t = np.array([float(r["t_s"]) for r in hist])
    period = 2 * math.pi / 4.0
    # Non-decreasing up to round-off (segment end points and grid times are computed
    # separately; SAQ at the time of writing steps back by 1 ulp, 1.1e-16 s, once).
    assert np.all(np.diff(t) >= -1e-12 * period)
    assert t[0] == 0.0 and t[-1] == pytest.approx(period, rel=1e-9)


def test_sweep_same_numbers_as_library(tmp_path):
    """The CSV carries the library's numbers (repr round-trip), e.g. passive zeta = 0.25."""
    from saq_controller.laws import make_law
    from saq_plant.model.steady import steady_state

    out = tmp_path / "o"
    proc = saq("sweep", "--law", "passive", "--zeta", "0.25", "--preset", "chalasani",
               "--omega", "5:50:3", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    p = preset("chalasani")
    lw = make_law("passive", {"zeta": 0.25}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    for r in _rows(out / "transmissibility.csv"):
        ref = steady_state(p, lw, float(r["omega_rad_s"]), 0.01)
        assert float(r["T_acc"]) == ref.T_acc and float(r["T_tire"]) == ref.T_tire


def test_stepped_sine_and_probe_outputs(tmp_path):
    """``--start down --probe 2``: rows in descending frequency order, each from the
    previous one's final state (the library's ``sweep_iter``, same numbers); the
    ``period_multiple`` and ``orbits`` columns; run.yaml's options, ``orbits`` (each
    distinct stable orbit, which start found it) and ``subharmonics`` (type 3 at
    3.5 rad/s: m = 2)."""
    from saq_controller.laws import make_law
    from saq_plant.model.steady import sweep_iter

    out = tmp_path / "o"
    proc = saq("sweep", "--law", "type3", "--preset", "chalasani", "--omega", "3.5:5:3", "--start", "down",
               "--probe", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    rows = _rows(out / "transmissibility.csv")
    ws = [float(r["omega_rad_s"]) for r in rows]
    assert ws == sorted(ws, reverse=True) and ws[-1] == 3.5
    p = preset("chalasani")
    lw = make_law("type3", {}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    lib = list(sweep_iter(p, lw, np.geomspace(3.5, 5.0, 3), 0.01, start="down", probe=2))
    for r, q in zip(rows, lib):
        assert r["status"] == q.status and int(r["orbits"]) == q.n_orbits
        if q.converged:
            assert float(r["T_acc"]) == q.T_acc and int(r["period_multiple"]) == q.period_multiple
        else:
            assert r["T_acc"] == "" and r["period_multiple"] == ""
    run = yaml.safe_load((out / "run.yaml").read_text())
    assert run["options"]["start"] == "down" and run["options"]["probe"] == 2
    assert [o["omega_rad_s"] for o in run["orbits"]] == ws
    for entry, r in zip(run["orbits"], rows):
        assert len(entry["orbits"]) == int(r["orbits"])
        for o in entry["orbits"]:
            assert o["found_by"] and 0.0 < o["floquet_radius"] < 1.0 and o["period_multiple"] >= 1
    sub = {s["omega_rad_s"]: s["period_multiple"] for s in run.get("subharmonics", [])}
    assert all(sub[float(r["omega_rad_s"])] == int(r["period_multiple"])
               for r in rows if r["period_multiple"] not in ("", "1"))


def test_sweep_help_mentions_units():
    proc = saq("sweep", "--help")
    assert proc.returncode == 0
    assert "rad/s" in proc.stdout and " m" in proc.stdout
    assert "A_m" in proc.stdout or "in m" in proc.stdout


# ------------------------------------------------------------------ bad input

BASE = ["sweep", "--engine", "ideal", "--law", "type1", "--preset", "chalasani", "--omega", "1:10:3"]


def _replace(args: list[str], flag: str, value: str) -> list[str]:
    out = list(args)
    out[out.index(flag) + 1] = value
    return out


def _yaml(tmp_path: Path, text: str) -> str:
    f = tmp_path / "params.yaml"
    f.write_text(text)
    return str(f)


BAD_CASES = {
    # id: (argument builder(tmp_path) -> args, word the error line must name)
    "negative-mass": (lambda t: BASE + ["--params", _yaml(t, "preset: chalasani\nm1_kg: -240\n")], "m1_kg"),
    "negative-stiffness": (lambda t: BASE + ["--params", _yaml(t, "m1_kg: 240\nm2_kg: 36\nk1_N_m: 16000\nk2_N_m: -1\n")], "k2_N_m"),
    "zeta-negative": (lambda t: BASE + ["--zeta", "-0.1"], "zeta"),
    "alpha-negative": (lambda t: _replace(BASE, "--law", "type3") + ["--alpha", "-1"], "alpha"),
    "omega-start-zero": (lambda t: _replace(BASE, "--omega", "0:10:3"), "omega"),
    "omega-stop-negative": (lambda t: _replace(BASE, "--omega", "1:-1:3"), "omega"),
    "omega-descending": (lambda t: _replace(BASE, "--omega", "10:1:5"), "--start down"),
    "omega-repeated": (lambda t: _replace(BASE, "--omega", "5:5:3"), "START = STOP"),
    "type4-on-softer-than-off": (lambda t: _replace(BASE, "--law", "type4") + ["--zeta-on", "2", "--zeta-off", "3"],
                                 "zeta_off: must be <= zeta_on"),
    "add-firm-softer-than-soft": (lambda t: _replace(BASE, "--law", "add") + ["--zeta", "0.1", "--zeta-min", "0.5"],
                                  "zeta_min: must be <= zeta"),
    "type4-on-below-default-off": (lambda t: _replace(BASE, "--law", "type4") + ["--zeta-on", "0.01"],
                                   "zeta_on: must be >= zeta_off"),
    "amplitude-zero": (lambda t: BASE + ["--amplitude", "0"], "amplitude"),
    "amplitude-negative": (lambda t: BASE + ["--amplitude", "-0.01"], "amplitude"),
    "unknown-law": (lambda t: _replace(BASE, "--law", "type9"), "law"),
    "unknown-preset": (lambda t: _replace(BASE, "--preset", "tesla"), "preset"),
    "malformed-yaml": (lambda t: BASE + ["--params", _yaml(t, "m1_kg: [1,\n")], "params"),
    "yaml-unknown-key": (lambda t: BASE + ["--params", _yaml(t, "preset: rig\nmass_kg: 3\n")], "mass_kg"),
    "jobs-negative": (lambda t: BASE + ["--jobs", "-1"], "--jobs"),
    "unknown-switch-timing": (lambda t: BASE + ["--switch-timing", "late"], "switch-timing"),
    "probe-negative": (lambda t: BASE + ["--probe", "-1"], "--probe"),
    "unknown-start": (lambda t: BASE + ["--start", "sideways"], "start"),
    "resume-graph-stepped-sine": (lambda t: _replace(BASE, "--engine", "graph") + ["--start", "up", "--resume"],
                                  "--resume"),
    "probe-with-graph": (lambda t: _replace(BASE, "--engine", "graph") + ["--probe", "2"], "--probe"),
}


def saq_in_process(*args: str) -> subprocess.CompletedProcess:
    """``saq`` run by its ``main`` in this process: the exit status and the stdout/stderr
    the console script would give (``python -m saq_sweep.cli`` is ``SystemExit(main())``),
    without an interpreter start per case; an exception main does not turn into its one
    line fails the test here.  The real process' exit status 2 is checked by
    test_existing_nonempty_out_is_refused_and_untouched."""
    import contextlib
    import io

    from saq_sweep.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(list(args))
        except SystemExit as exc:  # argparse's own exit, if any
            rc = exc.code if isinstance(exc.code, int) else 1
    return subprocess.CompletedProcess(["saq", *args], rc, out.getvalue(), err.getvalue())


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_bad_input_one_line_error_nothing_written(tmp_path, case):
    """Bad input: one line on stderr naming the parameter, exit status 2 (the contract of
    ``saq <cmd>: error: <param>: <problem>``), no traceback, and nothing written (the
    --out folder is not created).  In process (saq_in_process)."""
    build, word = BAD_CASES[case]
    out = tmp_path / "out"
    proc = saq_in_process(*build(tmp_path), "--out", str(out))
    assert proc.returncode == 2, (case, proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, (case, proc.stderr)
    assert word in lines[0], (case, lines[0])
    assert re.match(r"saq sweep: error: [^ ]+( [^ ]+)?: \S", lines[0]), ("not <parameter>: <problem>", lines[0])
    assert not out.exists() or not any(out.iterdir()), (case, list(out.iterdir()))


def test_existing_nonempty_out_is_refused_and_untouched(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    keep = out / "transmissibility.csv"
    keep.write_text("precious results\n")
    before = sorted(p.name for p in out.iterdir())
    proc = saq(*BASE, "--out", str(out))
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--out" in lines[0], proc.stderr
    assert keep.read_text() == "precious results\n"
    assert sorted(p.name for p in out.iterdir()) == before


def test_empty_existing_out_is_accepted(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    proc = saq("sweep", "--law", "passive", "--omega", "5:6:2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert (out / "transmissibility.csv").exists() and (out / "run.yaml").exists()
