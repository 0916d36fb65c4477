"""``saq design`` (issue 13): the gain space, the Pareto set, schedulers giving the same
rows, resume after kill -9, objectives recomputed by ``saq sweep`` and ``saq road``, and
bad input in one line."""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from saq_sweep.design.pareto import front_distance, non_dominated
from saq_sweep.design.problem import (DesignError, DesignSpace, parse_constraint, parse_grid, parse_metric,
                                      parse_sample)

#: A small, quick problem: type 4 on chalasani, a coarse band (each design ~0.1 s).
SMALL = ["--law", "type4", "--grid", "zeta_on=0.2:1.5:3", "--grid", "zeta_off=0.02:0.3:3:log",
         "--objectives", "acc_peak,tire_peak", "--omega", "1:150:8", "--reference", "0.1:1:3"]


def saq(*args: str, timeout: float = 300.0, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def read_csv(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(path.read_text())))


# ----------------------------------------------------------------------------- pure parts


def brute_force_front(points: np.ndarray) -> np.ndarray:
    """Dominance written out pair by pair (the independent reference)."""
    keep = []
    for i, p in enumerate(points):
        dominated = False
        for j, q in enumerate(points):
            if j != i and all(q[k] <= p[k] for k in range(len(p))) and any(q[k] < p[k] for k in range(len(p))):
                dominated = True
                break
        keep.append(not dominated)
    return np.array(keep)


@pytest.mark.parametrize("k", [2, 3])
def test_non_dominated_equals_the_pairwise_definition(k):
    rng = np.random.default_rng(7)
    pts = rng.random((300, k))
    pts[10] = pts[11]  # equal points do not dominate each other
    pts[20] = pts[21] + np.array([0.0] * (k - 1) + [1e-12])  # a tie in all but one
    assert np.array_equal(non_dominated(pts), brute_force_front(pts))
    # a front along x + y = 1 is all kept
    x = np.linspace(0.0, 1.0, 50)
    assert non_dominated(np.column_stack([x, 1.0 - x])).all()


def test_front_distance_is_the_common_improvement():
    front = [[1.0, 4.0], [2.0, 2.0], [4.0, 1.0]]
    d = front_distance([4.0, 4.0], front)
    assert d.best == 1 and math.isclose(d.improvement, 0.5) and d.gaps == (0.5, 0.5)
    on = front_distance([2.0, 2.0], front)
    assert on.on_front and on.improvement == 0.0
    beyond = front_distance([1.0, 1.0], front)
    assert beyond.improvement < 0.0
    with pytest.raises(ValueError, match="objectives must be > 0"):
        front_distance([0.0, 1.0], front)


def test_grid_spacing_and_order():
    a = parse_grid("zeta_on=0.1:0.5:5")
    assert a.grid() == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5], rel=0, abs=1e-15)
    b = parse_grid("zeta_off=0.01:1:3:log")
    assert b.grid() == pytest.approx([0.01, 0.1, 1.0], rel=1e-14)
    space = DesignSpace((a, b))
    designs = space.designs()
    assert len(designs) == 15 and designs[:3] == [(0.1, g) for g in b.grid()]  # first axis slowest


def test_latin_hypercube_is_seeded_and_stratified():
    axes = (parse_sample("zeta_on=0.1:2"), parse_sample("zeta_off=0.01:1:log"))
    one = DesignSpace(axes, n_sample=20, seed=3).designs()
    assert one == DesignSpace(axes, n_sample=20, seed=3).designs()
    assert one != DesignSpace(axes, n_sample=20, seed=4).designs()
    on = np.array([d[0] for d in one])
    off = np.array([d[1] for d in one])
    # Latin property: each of the n equal strata (linear; in log for the log axis) holds one design
    assert sorted(np.floor((on - 0.1) / 1.9 * 20).astype(int)) == list(range(20))
    assert sorted(np.floor(np.log(off / 0.01) / np.log(100.0) * 20).astype(int)) == list(range(20))


@pytest.mark.parametrize("text, needle", [
    ("zeta_on=0.1:1:0", "empty grid"),
    ("zeta_on=0.1:1", "expected GAIN=START:STOP:N"),
    ("zeta_on=1:0.1:3", "below START"),
    ("zeta_on=0:1:3:log", "log grid needs START > 0"),
    ("zeta_on=a:1:3", "not a number"),
])
def test_grid_errors_name_the_flag(text, needle):
    with pytest.raises(DesignError, match=needle) as exc:
        parse_grid(text)
    assert str(exc.value).startswith("--grid")


def test_metric_and_constraint_grammar():
    m = parse_metric("acc_wk_rms@iso8608:C:20")
    assert (m.name, m.road, m.speed_m_s) == ("acc_wk_rms", "iso8608:C", 20.0)
    assert parse_metric("susp_max@bump:0.05:0.5:10").road_case == ("bump:0.05:0.5", 10.0)
    c = parse_constraint("susp_max@iso8608:C:20<0.08")
    assert c.op == "<" and c.value == 0.08 and c.holds(0.07) and not c.holds(0.08)
    assert parse_constraint("tire_peak >= 1e-3").op == ">="
    for text, needle in [("comfort", "unknown objective"), ("acc_wk_rms", "name its road"),
                         ("acc_wk_rms@iso8608:Z:20", "class"), ("acc_wk_rms@iso8608:C:-3", "speed must be > 0")]:
        with pytest.raises(DesignError, match=needle):
            parse_metric(text)


# ----------------------------------------------------------------------------- the command


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("design") / "serial"
    r = saq("design", *SMALL, "--scheduler", "none", "--out", str(out))
    assert r.returncode == 0, r.stderr
    return out


def test_outputs_and_the_pareto_set_is_non_dominated(serial_run):
    for name in ("designs.csv", "pareto.csv", "marks.csv", "reference.csv", "run.yaml", "front.png",
                 "gain_map.png"):
        assert (serial_run / name).is_file(), name
    rows = read_csv(serial_run / "designs.csv")
    assert list(rows[0]) == ["design", "zeta_on", "zeta_off", "acc_peak", "tire_peak", "status", "reason"]
    assert [int(r["design"]) for r in rows] == list(range(9))
    ok = [r for r in rows if r["status"] == "ok"]
    pts = np.array([[float(r["acc_peak"]), float(r["tire_peak"])] for r in ok])
    front_ids = {r["design"] for r in read_csv(serial_run / "pareto.csv")}
    expected = {r["design"] for r, keep in zip(ok, brute_force_front(pts)) if keep}
    assert front_ids == expected and front_ids
    marks = read_csv(serial_run / "marks.csv")
    assert marks[0]["mark"] == "law default" and (float(marks[0]["zeta_on"]), float(marks[0]["zeta_off"])) == (0.707, 0.05)


def test_two_pareto_points_recomputed_by_saq_sweep(serial_run, tmp_path):
    front = read_csv(serial_run / "pareto.csv")
    for k, row in enumerate((front[0], front[-1])):
        out = tmp_path / f"sweep{k}"
        r = saq("sweep", "--law", "type4", "--zeta-on", row["zeta_on"], "--zeta-off", row["zeta_off"],
                "--omega", "1:150:8", "--preset", "chalasani", "--jobs", "1", "--out", str(out))
        assert r.returncode == 0, r.stderr
        sweep = read_csv(out / "transmissibility.csv")
        assert all(s["status"] == "converged" for s in sweep)
        assert max(float(s["T_acc"]) for s in sweep) == float(row["acc_peak"])
        assert max(float(s["T_tire"]) for s in sweep) == float(row["tire_peak"])


def test_local_cluster_gives_the_same_rows(serial_run, tmp_path):
    out = tmp_path / "local"
    r = saq("design", *SMALL, "--scheduler", "local", "--workers", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "designs.csv").read_bytes() == (serial_run / "designs.csv").read_bytes()
    assert (out / "pareto.csv").read_bytes() == (serial_run / "pareto.csv").read_bytes()


def test_a_scheduler_and_worker_started_by_hand_give_the_same_rows(serial_run, tmp_path):
    dask = Path(sys.executable).with_name("dask")
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60.0
        while not (sched_file.is_file() and sched_file.stat().st_size) and time.monotonic() < deadline:
            time.sleep(0.05)  # waiting for the file the scheduler writes when it listens
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / "tcp"
        r = saq("design", *SMALL, "--scheduler", address, "--workers", "1", "--out", str(out))  # waits for it
        assert r.returncode == 0, r.stderr
        assert (out / "designs.csv").read_bytes() == (serial_run / "designs.csv").read_bytes()
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait(timeout=30)


def test_kill_9_then_resume_equals_an_uninterrupted_run(serial_run, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "saq_sweep.cli", "design", *SMALL, "--scheduler", "none", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    csv_path = out / "designs.csv"
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline and proc.poll() is None:
        if csv_path.is_file() and csv_path.read_text().count("\n") >= 4:  # header + 3 designs
            break
        time.sleep(0.02)  # poll interval of the condition wait above (deadline 120 s)
    assert proc.poll() is None, "the search ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    kept = read_csv(csv_path)
    assert 3 <= len(kept) < 9
    assert "completed: false" in (out / "run.yaml").read_text()
    r = saq("design", *SMALL, "--scheduler", "none", "--out", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert csv_path.read_bytes() == (serial_run / "designs.csv").read_bytes()
    assert (out / "pareto.csv").read_bytes() == (serial_run / "pareto.csv").read_bytes()
    again = saq("design", *SMALL, "--scheduler", "none", "--out", str(out), "--resume")
    assert again.returncode == 0 and "nothing to resume" in again.stdout
    other = saq("design", *SMALL[:-1], "0.1:1:4", "--scheduler", "none", "--out", str(out), "--resume")
    assert other.returncode == 0 and "nothing to resume" in other.stdout  # a completed run is left as it is


def test_resume_refuses_other_options(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "run.yaml").write_text("command: saq design\ncompleted: false\nproblem: {law: type2}\n")
    r = saq("design", *SMALL, "--scheduler", "none", "--out", str(out), "--resume")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--resume: problem" in r.stderr


def test_no_number_for_a_design_that_did_not_converge(tmp_path):
    """Type 4 with zeta_off = 0 has frequencies with no steady state on the full band."""
    out = tmp_path / "nc"
    r = saq("design", "--law", "type4", "--grid", "zeta_on=0.1:0.1:1", "--grid", "zeta_off=0:0.05:2",
            "--objectives", "acc_peak,susp_peak", "--reference", "none", "--scheduler", "none", "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = read_csv(out / "designs.csv")
    assert rows[0]["status"] in ("not_converged", "diverged", "chattering")
    assert rows[0]["acc_peak"] == "" and rows[0]["susp_peak"] == "" and "omega" in rows[0]["reason"]
    assert rows[1]["status"] == "ok" and float(rows[1]["acc_peak"]) > 0
    assert [p["design"] for p in read_csv(out / "pareto.csv")] == ["1"]


def test_road_objectives_equal_saq_road_and_constraints_exclude(tmp_path):
    out = tmp_path / "road"
    obj = "acc_wk_rms@iso8608:C:20,tire_force_rms@iso8608:C:20"
    r = saq("design", "--law", "type1", "--grid", "zeta=0.2:1.2:3", "--objectives", obj,
            "--constraint", "susp_max@iso8608:C:20<0.06", "--road-duration", "10", "--reference", "none",
            "--scheduler", "none", "--out", str(out))
    assert r.returncode == 0, r.stderr
    rows = read_csv(out / "designs.csv")
    assert list(rows[0])[2:5] == ["acc_wk_rms@iso8608:C:20", "tire_force_rms@iso8608:C:20",
                                  "susp_max@iso8608:C:20"]
    for row in rows:
        ride = tmp_path / f"ride{row['design']}"
        rr = saq("road", "--law", "type1", "--zeta", row["zeta"], "--road", "iso8608:C", "--speed", "20",
                 "--duration", "10", "--out", str(ride))
        assert rr.returncode == 0, rr.stderr
        m = read_csv(ride / "metrics.csv")[0]
        assert float(row["acc_wk_rms@iso8608:C:20"]) == float(m["rms_acc_wk_m_s2"])
        assert float(row["tire_force_rms@iso8608:C:20"]) == float(m["rms_tire_force_N"])
        assert float(row["susp_max@iso8608:C:20"]) == float(m["max_susp_m"])
        want = "ok" if float(m["max_susp_m"]) < 0.06 else "infeasible"
        assert row["status"] == want
    assert {r["status"] for r in rows} == {"ok", "infeasible"}, "the constraint bound should split this grid"
    front = {p["design"] for p in read_csv(out / "pareto.csv")}
    assert front and all(next(r for r in rows if r["design"] == d)["status"] == "ok" for d in front)


@pytest.mark.parametrize("args, needle", [
    (["--grid", "zeta_x=0.1:1:3"], "--grid: zeta_x: not a gain of law type4"),
    (["--grid", "zeta_on=0.1:1:0"], "--grid zeta_on: empty grid"),
    (["--grid", "zeta_on=0.1:1:3", "--objectives", "acc_peak,comfort"], "--objectives: unknown objective 'comfort'"),
    (["--grid", "zeta_on=0.1:1:3", "--objectives", "acc_peak"], "--objectives: name two or three"),
    (["--grid", "zeta_on=0.1:1:3", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"],
     "--scheduler: no Dask scheduler answers at tcp://127.0.0.1:9"),
    (["--grid", "zeta_on=0.1:1:3", "--scheduler", "slurm"], "--scheduler: expected none, local or tcp://"),
    (["--grid", "zeta_on=0.1:200:3"], "--grid: zeta_on: must be <= 100"),
    (["--grid", "zeta_on=0.1:1:3", "--zeta-on", "0.5"], "--zeta-on: is also varied by --grid"),
    (["--sample", "zeta_on=0.1:1"], "--n: --sample needs"),
    (["--grid", "zeta_on=0.1:1:3", "--objectives", "acc_peak,susp_max@bump:0.05:50:10", "--road-duration", "1"],
     "longer than"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, needle):
    out = tmp_path / "bad"
    base = ["design", "--law", "type4", "--objectives", "acc_peak,tire_peak", "--out", str(out)]
    if "--objectives" in args:
        i = base.index("--objectives")
        del base[i:i + 2]
    r = saq(*base, *args, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in r.stderr, r.stderr
    assert not out.exists()


def test_the_local_cluster_binds_only_loopback():
    """Scheduler, nannies, workers and their HTTP servers: every socket on 127.0.0.1."""
    from sockets import process_sockets

    from saq_sweep.design.execute import open_executor

    with open_executor("local", 2) as ex:
        pids = [os.getpid(), *ex.client.run(os.getpid).values()]
        held = process_sockets(pids)
    assert len(pids) == 3 and held
    listening = [s for s in held if s[0].startswith("tcp") and s[2].endswith(":0")]
    assert len(listening) >= 5  # scheduler + its HTTP server, a worker (and its HTTP server) each
    for proto, local, remote in held:
        assert local.startswith("127.0.0.1:"), (proto, local, remote)
        assert remote.split(":")[0] in ("127.0.0.1", "0.0.0.0"), (proto, local, remote)


def test_each_task_s_rows_arrive_together_and_are_made_durable_with_one_fsync(tmp_path, monkeypatch):
    """``run_designs`` hands each finished chunk's rows over at once, and
    ``DesignSink.append_rows`` writes them with one fsync (per-row fsyncs would cap a
    1 000-worker search on a network file system; README, design).  Every row
    is on disk, readable by ``--resume``, when the call returns."""
    import saq_sweep.io.progress as progress
    from saq_plant.model.params import preset
    from saq_sweep.design.execute import Executor
    from saq_sweep.design.problem import DesignProblem
    from saq_sweep.design.search import run_designs
    from saq_sweep.design.table import DESIGNS_CSV, DesignSink, read_rows

    problem = DesignProblem(params=preset("chalasani"), law="type4", gain_names=("zeta_on", "zeta_off"),
                            fixed_gains=(), damper="viscous", capacity=1.0,
                            objectives=(parse_metric("acc_peak"), parse_metric("tire_peak")), omegas_rad_s=(2.0, 8.0))
    items = [(k, (0.3 + 0.2 * k, 0.05)) for k in range(5)]
    fsyncs: list[int] = []
    real_fsync = os.fsync
    monkeypatch.setattr(progress.os, "fsync", lambda fd: (fsyncs.append(fd), real_fsync(fd))[1])
    with DesignSink(tmp_path, problem) as sink:
        synced_before = len(fsyncs)
        batches: list[int] = []

        def on_rows(rows):
            sink.append_rows(rows)
            batches.append(len(rows))
            # durable and complete at once: --resume reads every row handed over so far
            assert [r.index for r in read_rows(tmp_path / DESIGNS_CSV, problem)] == [r.index for r in sink.rows]

        stats = run_designs(problem, items, Executor("none", 1), on_rows, chunk=2)
        assert batches == [2, 2, 1] and stats["tasks"] == 3
        assert len(fsyncs) - synced_before == 3  # one per task, not one per row
        sink.append_rows([])  # nothing to write: no fsync
        assert len(fsyncs) - synced_before == 3
        sink.append(sink.rows[0])  # one row: one fsync
        assert len(fsyncs) - synced_before == 4
    with pytest.raises(ValueError, match="after the search was closed"):
        sink.append_rows(sink.rows[:1])
