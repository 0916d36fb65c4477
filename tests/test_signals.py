"""SIGINT/SIGTERM at random moments on every entry point: the CI-sized version of
``benchmarks/stress_signals.py`` (issues 15 and 30; ``tests/signal_stress.py``).

One seeded trial per entry point (``ros2 run`` of each node, ``saq sweep/road --engine
graph``, ``saq demo``, ``saq design --scheduler local``), the whole stop contract
checked; ``saq sweep`` stopped by SIGTERM while it starts; the one-process graph stopped
while it records; a sweep node stopped mid-schedule.  About 3 min.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(240)

BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def stress_fixtures(tmp_path_factory):
    from signal_stress import Fixtures, make_replay_bag

    if not (BIN / "saq").exists():
        pytest.skip("console script saq not installed")
    return Fixtures(replay_bag=make_replay_bag(tmp_path_factory.mktemp("replay"), int(os.environ["ROS_DOMAIN_ID"])))


@pytest.mark.parametrize("entry", ["plant", "controller", "sweep", "road", "replay", "live",
                                   "saq-sweep", "saq-road", "saq-demo", "saq-design"])
def test_a_stop_signal_at_a_random_moment_keeps_each_entry_points_contract(tmp_path, entry, stress_fixtures):
    """The CI-sized ``benchmarks/stress_signals.py``: one signal per entry point (SIGINT or
    SIGTERM, seeded, at a random moment of its run: start-up, discovery, the running
    lockstep or the natural end); the whole contract of ``signal_stress.TrialResult.ok``."""
    from signal_stress import ENTRY_POINTS, plan, run_trial

    index = list(ENTRY_POINTS).index(entry)
    trial = plan([entry], int(index % 2 == 0), int(index % 2 == 1), seed=30 + index)[0]
    r = run_trial(trial, tmp_path / "trial", int(os.environ["ROS_DOMAIN_ID"]), stress_fixtures)
    assert r.ok, r


@pytest.mark.parametrize("delay_s", [0.12, 0.3, 0.6])
def test_saq_sweep_stopped_by_sigterm_while_it_starts_says_interrupted(tmp_path, delay_s):
    """Issue 30: SIGTERM in ``saq``'s first second -- its modules importing, the run
    folder being made -- ended it by the default action (status 143, no line).  The
    console script defers the stop signals from its first line; ``saq.main`` handles
    SIGTERM as Ctrl-C."""
    from signal_stress import Trial, run_trial

    r = run_trial(Trial(0, "saq-sweep", int(signal.SIGTERM), delay_s), tmp_path / "trial",
                  int(os.environ["ROS_DOMAIN_ID"]))
    assert r.outcome == "stopped" and r.returncode == 130, r
    assert r.ok, r


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_one_process_graph_stops_quietly_and_finalizes_its_bag(tmp_path, signum):
    """``saq sweep --engine graph`` (the three nodes in one process, its own Context: rclpy
    installs no signal handlers there): a stop while it records ends with "interrupted"
    and status 130, no ``[FATAL]`` callback exception, and a finalized bag."""
    import subprocess
    import time

    from signal_stress import interruptible, node_env

    exe = BIN / "saq"
    if not exe.exists():
        pytest.skip("console script saq not installed")
    out = tmp_path / "run"
    proc = subprocess.Popen([str(exe), "sweep", "--engine", "graph", "--law", "type4", "--omega", "5:20:8",
                             "--max-periods", "100000", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=node_env(int(os.environ["ROS_DOMAIN_ID"])), start_new_session=True,
                            preexec_fn=interruptible)
    csv = out / "transmissibility.csv"

    def recording() -> bool:  # recording has begun once the first frequency's row is on disk
        return csv.exists() and len(csv.read_text().splitlines()) >= 2

    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and not recording():
            time.sleep(0.05)
        # the stop must land while the sweep records: still running, a frequency's row written
        assert proc.poll() is None, f"saq sweep exited ({proc.returncode}) before it was signalled"
        assert recording(), f"no frequency row in {csv} within 120 s: the signal would not test a recording sweep"
        proc.send_signal(signum)
        text, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 130, text[-2000:]
    assert "Traceback" not in text and "[FATAL]" not in text, text[-3000:]
    assert text.rstrip().splitlines()[-1] == "saq sweep: interrupted"
    from signal_stress import check_bag

    assert check_bag(out / "bag").startswith("ok"), check_bag(out / "bag")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (/proc/<pid>/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_sweep_node_releases_the_plant_and_keeps_what_it_finished(tmp_path, signum):
    """Issue 30: a sweep node stopped mid-schedule (``ros2 run saq_sweep sweep``, then
    SIGINT/SIGTERM to it alone) publishes the stop, as at the schedule's end, so the
    plant holds at idle CPU instead of running the lockstep on, and writes ``csv_path``
    with the frequencies it finished.  The first frequencies settle in seconds, the last
    never (tol 0), so the signal comes mid-schedule, after a row is written."""
    import subprocess
    import time

    from signal_stress import interruptible, node_env, stop_processes

    for exe in ("plant", "controller", "sweep"):
        if not (BIN / exe).exists():
            pytest.skip(f"console script {exe} not installed")
    env = node_env(int(os.environ["ROS_DOMAIN_ID"]))
    csv = tmp_path / "t.csv"
    logs = {n: (tmp_path / f"{n}.log").open("w") for n in ("plant", "controller", "sweep")}
    cmds = {"plant": [str(BIN / "plant")], "controller": [str(BIN / "controller"), "--ros-args", "-p", "law:=passive"],
            "sweep": [str(BIN / "sweep"), "--ros-args", "-p", "omegas:=30,40,50", "-p", f"csv_path:={csv}",
                      "-p", "bag_path:=" + str(tmp_path / "bag")]}
    procs = {n: subprocess.Popen(c, stdout=logs[n], stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                 preexec_fn=interruptible) for n, c in cmds.items()}
    try:
        bag_partial = tmp_path / ".bag.partial"
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and procs["sweep"].poll() is None:
            logs["sweep"].flush()
            if "frequencies" in (tmp_path / "sweep.log").read_text() and bag_partial.exists():
                break
            time.sleep(0.1)  # poll interval of a condition wait
        assert procs["sweep"].poll() is None, (tmp_path / "sweep.log").read_text()
        time.sleep(1.0)  # into the schedule (not a synchronisation: any moment after start-up must do)
        procs["sweep"].send_signal(signum)
        assert procs["sweep"].wait(timeout=20) == 1
        sweep_log = (tmp_path / "sweep.log").read_text()
        assert f"sweep: stopped by {signal.Signals(signum).name}" in sweep_log
        assert "Traceback" not in sweep_log and "[FATAL]" not in sweep_log
        assert csv.read_text().startswith("omega_rad_s,"), "the finished frequencies' CSV"
        # the plant holds: over 3 s it uses well under a tenth of a core (the lockstep ran it near one)
        plant = procs["plant"].pid
        time.sleep(0.5)
        c0, t0 = _cpu_s(plant), time.monotonic()
        time.sleep(3.0)
        share = (_cpu_s(plant) - c0) / (time.monotonic() - t0)
        assert procs["plant"].poll() is None and share < 0.1, (share, (tmp_path / "plant.log").read_text()[-2000:])
    finally:
        stop_processes(procs, 20.0)
        for f in logs.values():
            f.close()
