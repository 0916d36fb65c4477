"""Nothing finished is lost: ``saq sweep`` killed with SIGKILL keeps its finished rows,
``saq report`` reads the unfinalized bag, ``saq reindex`` finalizes it, and ``--resume``
completes the run.  Real processes and real signals; every wait is on a condition.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

HEADER = "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits"

# Graph engine: a passive car, 6 frequencies (about 0.4-1 s of wall time each here).
GRAPH = ["sweep", "--engine", "graph", "--law", "passive", "--preset", "chalasani", "--omega", "10:60:6"]
N_GRAPH = 6
# Ideal engine, slowed down by a fine grid so that a kill lands mid-sweep.
IDEAL = ["sweep", "--engine", "ideal", "--law", "type2", "--preset", "chalasani", "--omega", "1:150:24",
         "--steps-per-period", "6000"]
N_IDEAL = 24


def saq(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def data_rows(path: Path) -> list[str]:
    """The complete data lines of a CSV (a line without its newline is not complete)."""
    if not path.exists():
        return []
    text = path.read_text()
    return [ln for ln in text.split("\n")[:-1] if ln and ln != HEADER]


def wait_for(cond, timeout: float, what: str, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"process ended (rc {proc.returncode}) before {what}: {proc.stderr.read()[-2000:]}")
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.005)  # poll interval of a condition wait (deadline: timeout)


def kill_after_rows(args: list[str], out: Path, rows: int, timeout: float = 240.0,
                    workers: int = 0) -> list[str]:
    """Start ``saq ARGS --out OUT``, SIGKILL it once its CSV holds ``rows`` data rows;
    the rows on disk right after the kill.  ``workers``: the ``--jobs`` worker processes
    it has then, which must die with it (``saq_sweep.runs.forkmap``; before, they stayed
    blocked on the task queue for good)."""
    import psutil

    proc = subprocess.Popen([sys.executable, "-m", "saq_sweep.cli", *args, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    children: list = []
    try:
        wait_for(lambda: len(data_rows(out / "transmissibility.csv")) >= rows, timeout,
                 f"{rows} rows in {out}/transmissibility.csv", proc)
        children = psutil.Process(proc.pid).children(recursive=True)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        _gone, alive = psutil.wait_procs(children, timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for child in children:  # never leave one behind, whatever the assertions say
            if child.is_running():
                child.kill()
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    assert len(children) == workers, children
    assert not alive, f"workers still running after their sweep was killed: {alive}"
    return data_rows(out / "transmissibility.csv")


@pytest.fixture(scope="module")
def graph_runs(tmp_path_factory):
    """An uninterrupted graph sweep and one killed after its second frequency."""
    base = tmp_path_factory.mktemp("graph")
    full = saq(*GRAPH, "--out", str(base / "full"))
    assert full.returncode == 0, full.stderr
    killed = kill_after_rows(GRAPH, base / "killed", 2)
    return base / "full", base / "killed", killed


def test_killed_graph_sweep_keeps_its_finished_rows(graph_runs):
    full, killed, rows = graph_runs
    assert 2 <= len(rows) < N_GRAPH, f"the kill came too late to test anything ({len(rows)} rows)"
    text = (killed / "transmissibility.csv").read_text()
    assert text.startswith(HEADER + "\n")
    # lockstep: the rows an interrupted run finished are the uninterrupted run's rows
    assert rows == data_rows(full / "transmissibility.csv")[:len(rows)]
    run = yaml.safe_load((killed / "run.yaml").read_text())
    assert run["completed"] is False
    assert yaml.safe_load((full / "run.yaml").read_text())["completed"] is True
    assert not (full / "progress.jsonl").exists()
    journal = [json.loads(ln) for ln in (killed / "progress.jsonl").read_text().splitlines()]
    assert len(journal) >= len(rows)
    assert (killed / ".bag.partial" / "bag_0" / "bag_0.mcap").exists()
    assert not (killed / "bag").exists()


@pytest.mark.parametrize("which", ["out", "partial", "inner"])
def test_report_recovers_the_finished_segments_of_the_killed_bag(graph_runs, tmp_path, which):
    _full, killed, rows = graph_runs
    bag = {"out": killed, "partial": killed / ".bag.partial", "inner": killed / ".bag.partial" / "bag_0"}[which]
    proc = saq("report", str(bag), "--out", str(tmp_path / "r"))
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    warn = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(warn) == 1 and warn[0].startswith("saq report: warning:") and "truncated" in warn[0], warn
    got = list(csv.DictReader((tmp_path / "r" / "transmissibility.csv").open()))
    assert len(got) >= len(rows)  # the bag was flushed at each segment end, before each row
    for line, g in zip(rows, got):
        w, t_acc, t_susp, t_tire, status, periods = line.split(",")[:6]  # + period_multiple, orbits
        assert float(g["omega_rad_s"]) == pytest.approx(float(w), rel=1e-12)
        assert g["status"] == status
        # the report judges the recorded windows by the sweep's own rule: the same numbers
        for k, v in (("T_acc", t_acc), ("T_susp", t_susp), ("T_tire", t_tire)):
            assert float(g[k]) == pytest.approx(float(v), rel=1e-12), k
        assert g["periods"] == periods


def test_reindex_makes_the_killed_bag_readable_by_rosbags_and_mcap(graph_runs, tmp_path):
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    _full, killed, rows = graph_runs
    out = tmp_path / "copy"
    shutil.copytree(killed, out)
    inner = out / ".bag.partial" / "bag_0"
    proc = saq("reindex", str(inner))
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    bag = out / "bag"  # where the recorder would have finalized it
    assert (bag / "metadata.yaml").exists()
    assert inner.exists()  # the source is kept
    with Reader(bag) as reader:
        n_rosbags = reader.message_count
        topics = {c.topic for c in reader.connections}
        assert sum(1 for _ in reader.messages()) == n_rosbags
    assert "/saq/segment" in topics and "/saq/period_peaks" in topics and n_rosbags > 1000
    mcaps = list(bag.glob("*.mcap"))
    assert len(mcaps) == 1
    with mcaps[0].open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == n_rosbags
        assert sum(1 for _ in reader.iter_messages()) == n_rosbags
    # the stream of the unfinalized file holds exactly these messages
    from saq_sweep.io.bags import BagReader

    with pytest.warns(Warning):
        src = BagReader(inner)
    with src:
        assert src.count() == n_rosbags
    # never overwritten: a second reindex to the same place is one error line
    again = saq("reindex", str(inner))
    assert again.returncode == 2 and "Traceback" not in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1 and "exists" in again.stderr
    # ... and so is a second reindex of the output folder (it finds the finalized bag): nothing written
    before = sorted(p.name for p in out.iterdir())
    twice = saq("reindex", str(out))
    assert twice.returncode == 2 and "Traceback" not in twice.stderr, twice.stderr
    assert len(twice.stderr.strip().splitlines()) == 1 and "already reindexed" in twice.stderr, twice.stderr
    assert sorted(p.name for p in out.iterdir()) == before
    # the report of the output folder now reads the finalized bag, not the partial one too,
    # and gives the killed recording's rows and its truncation warning (the reindexed bag
    # says in its metadata that its source was cut: the cut segment is left out in both)
    rep = saq("report", str(out), "--out", str(tmp_path / "r"))
    assert rep.returncode == 0, rep.stderr
    assert len(data_rows(tmp_path / "r" / "transmissibility.csv")) >= len(rows)
    assert not (tmp_path / "r" / "bag_0").exists()
    original = saq("report", str(killed), "--out", str(tmp_path / "r0"))
    assert original.returncode == 0, original.stderr
    assert (tmp_path / "r" / "transmissibility.csv").read_text() == (tmp_path / "r0" / "transmissibility.csv").read_text()
    warnings_of = [[ln.split("is truncated", 1)[1] for ln in p.stderr.splitlines() if "is truncated" in ln]
                   for p in (rep, original)]
    assert len(warnings_of[0]) == 1 and warnings_of[0] == warnings_of[1], (rep.stderr, original.stderr)


def test_resume_completes_the_killed_graph_sweep(graph_runs, tmp_path):
    full, killed, rows = graph_runs
    out = tmp_path / "resumed"
    shutil.copytree(killed, out)
    proc = saq(*GRAPH, "--out", str(out), "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    run = yaml.safe_load((out / "run.yaml").read_text())
    assert run["completed"] is True
    assert not (out / "progress.jsonl").exists()
    kept = run["resumed"][0]["from_frequency"]
    assert kept >= len(rows)
    assert run["resumed"][0]["bag"] == "bag_2" and (out / "bag_2" / "metadata.yaml").exists()
    got = data_rows(out / "transmissibility.csv")
    want = data_rows(full / "transmissibility.csv")
    assert len(got) == N_GRAPH
    assert got[:kept] == want[:kept]  # the finished rows are kept byte for byte
    # every graph frequency starts from rest (--start rest, the default): the continued
    # rows are the uninterrupted run's, byte for byte, too
    assert got[kept:] == want[kept:]
    assert len(run["graph"]["segments"]) == N_GRAPH
    # the report of the folder reads both parts
    rep = saq("report", str(out), "--out", str(tmp_path / "r"))
    assert rep.returncode == 0, rep.stderr
    assert (tmp_path / "r" / "bag_0" / "transmissibility.csv").exists()
    assert len(data_rows(tmp_path / "r" / "bag_2" / "transmissibility.csv")) == N_GRAPH - kept


def test_resume_refuses_other_options_in_one_line(graph_runs, tmp_path):
    _full, killed, _rows = graph_runs
    out = tmp_path / "other"
    shutil.copytree(killed, out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    args = [a if a != "passive" else "type1" for a in GRAPH]
    proc = saq(*args, "--out", str(out), "--resume")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("saq sweep: error: --law: differs"), lines
    proc = saq(*GRAPH[:-1], "10:60:7", "--out", str(out), "--resume")
    assert proc.returncode == 2 and proc.stderr.startswith("saq sweep: error: --omega: differs")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    # without --resume an existing non-empty --out is never touched
    proc = saq(*GRAPH, "--out", str(out))
    assert proc.returncode == 2 and "not empty" in proc.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_ideal_sweep_killed_and_resumed_ends_byte_identical(tmp_path):
    full = saq(*IDEAL, "--out", str(tmp_path / "full"))
    assert full.returncode == 0, full.stderr
    out = tmp_path / "killed"
    rows = kill_after_rows([*IDEAL, "--jobs", "2"], out, 2, workers=2)
    assert 2 <= len(rows) < N_IDEAL, f"the kill came too late to test anything ({len(rows)} rows)"
    assert rows == data_rows(tmp_path / "full" / "transmissibility.csv")[:len(rows)]  # in frequency order
    assert yaml.safe_load((out / "run.yaml").read_text())["completed"] is False
    proc = saq(*IDEAL, "--jobs", "2", "--out", str(out), "--resume")
    assert proc.returncode == 0, proc.stderr
    assert (out / "transmissibility.csv").read_bytes() == (tmp_path / "full" / "transmissibility.csv").read_bytes()
    a = yaml.safe_load((out / "run.yaml").read_text())
    b = yaml.safe_load((tmp_path / "full" / "run.yaml").read_text())
    assert a.pop("resumed")[0]["from_frequency"] >= len(rows)
    assert a == b  # reasons of the non-converged rows included (from the journal)
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in (tmp_path / "full").iterdir())
    again = saq(*IDEAL, "--out", str(out), "--resume")
    assert again.returncode == 0 and "nothing to resume" in again.stdout


def test_resume_needs_an_interrupted_run(tmp_path):
    proc = saq(*IDEAL, "--out", str(tmp_path / "none"), "--resume")
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"saq sweep: error: --resume: {tmp_path / 'none'} holds no run.yaml of an " \
                                  "interrupted saq sweep"


def _one_line(proc: subprocess.CompletedProcess, kind: str) -> str:
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"saq report: {kind}:"), lines
    return lines[0]


def test_report_of_a_bag_without_messages_writes_the_header_and_one_warning(tmp_path):
    from saq_plant.shared.protocol import GRAPH_TOPICS
    from saq_sweep.io.bags import BagWriter

    with BagWriter(tmp_path / "empty") as bag:
        for topic, msgtype in GRAPH_TOPICS.items():
            bag.add_topic(topic, msgtype)
    proc = saq("report", str(tmp_path / "empty"), "--out", str(tmp_path / "r"))
    assert proc.returncode == 0
    assert "no complete segment" in _one_line(proc, "warning")
    assert (tmp_path / "r" / "transmissibility.csv").read_text() == HEADER + "\n"
    assert (tmp_path / "r" / "transmissibility.png").exists()


def test_report_of_a_bag_killed_before_its_first_segment_ended(tmp_path):
    """A recording whose writer dies inside its first segment: the MCAP on disk (copied
    while the writer is open, as a kill leaves it) has schemas, channels and a start
    marker in complete chunks, no summary and no end marker -- zero complete segments."""
    from saq_plant.shared.protocol import GRAPH_TOPICS, TOPIC_SEGMENT
    from saq_sweep.io.bags import BagWriter
    from saq_sweep.io.encoding import encode_segment

    bag = BagWriter(tmp_path / "rec" / "bag")
    handles = {topic: bag.add_topic(topic, msgtype) for topic, msgtype in GRAPH_TOPICS.items()}
    bag.write(handles[TOPIC_SEGMENT], 0, encode_segment("start", 0, 10.0, 0.01))
    bag.flush()
    shutil.copytree(tmp_path / "rec", tmp_path / "killed")  # what SIGKILL would leave
    bag.abort()
    assert not (tmp_path / "rec" / "bag").exists() and not (tmp_path / "rec" / ".bag.partial").exists()
    proc = saq("report", str(tmp_path / "killed"), "--out", str(tmp_path / "r"))
    assert proc.returncode == 0, proc.stderr
    line = _one_line(proc, "warning")
    assert "truncated" in line and "no complete segment" in line
    assert (tmp_path / "r" / "transmissibility.csv").read_text() == HEADER + "\n"


@pytest.mark.parametrize("case", ["empty folder", "empty mcap", "no bag in folder"])
def test_report_of_empty_input_is_one_error_line(tmp_path, case):
    src = tmp_path / "in"
    if case == "empty folder":
        src.mkdir()
    elif case == "empty mcap":  # the recorder killed before it wrote a byte
        (src / ".bag.partial" / "bag_0").mkdir(parents=True)
        (src / ".bag.partial" / "bag_0" / "bag_0.mcap").write_bytes(b"")
    else:
        src.mkdir()
        (src / "run.yaml").write_text("completed: false\n")
    proc = saq("report", str(src), "--out", str(tmp_path / "r"))
    assert proc.returncode == 2
    _one_line(proc, "error")
    assert not (tmp_path / "r").exists()
    proc = saq("reindex", str(src))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and proc.stderr.startswith("saq reindex: error: BAG:")
