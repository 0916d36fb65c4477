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


def _plant_share(pid: int, seconds: float) -> float:
    """Share of one core process ``pid`` used over the next ``seconds``."""
    import time

    from signal_stress import cpu_seconds

    c0, t0 = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return (cpu_seconds(pid) - c0) / (time.monotonic() - t0)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_a_stopped_sweep_node_releases_the_plant_and_keeps_what_it_finished(tmp_path, signum):
    """Issue 30: a sweep node stopped mid-schedule (``ros2 run saq_sweep sweep``, then
    SIGINT/SIGTERM to it alone) publishes the stop, as at the schedule's end, so the
    plant holds at idle CPU instead of running the lockstep on, and writes ``csv_path``
    with the frequencies it finished.  Killed (SIGKILL: it can tell nobody), the plant
    holds by itself once DDS no longer matches the sweep (the participant's lease).  The
    signal comes a second after the recording began, mid-schedule."""
    import subprocess
    import time

    from signal_stress import IDLE_SHARE, interruptible, node_env, ros2_run, stop_processes

    env = node_env(int(os.environ["ROS_DOMAIN_ID"]))
    csv = tmp_path / "t.csv"
    logs = {n: (tmp_path / f"{n}.log").open("w") for n in ("plant", "controller", "sweep")}
    cmds = {"plant": ros2_run("saq_plant", "plant"), "controller": ros2_run("saq_controller", "controller", "law:=passive"),
            "sweep": ros2_run("saq_sweep", "sweep", "omegas:=30,40,50", f"csv_path:={csv}", f"bag_path:={tmp_path / 'bag'}")}
    for cmd in cmds.values():
        if not Path(cmd[0]).exists():
            pytest.skip(f"launcher {cmd[0]} not installed")
    procs = {n: subprocess.Popen(c, stdout=logs[n], stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                 preexec_fn=interruptible) for n, c in cmds.items()}

    def log(name: str) -> str:
        logs[name].flush()
        return (tmp_path / f"{name}.log").read_text()

    try:
        bag_partial = tmp_path / ".bag.partial"
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and procs["sweep"].poll() is None:
            if "frequencies" in log("sweep") and bag_partial.exists():
                break
            time.sleep(0.1)  # poll interval of a condition wait
        assert procs["sweep"].poll() is None, log("sweep")
        time.sleep(1.0)  # into the schedule (not a synchronisation: any moment after start-up must do)
        # the lockstep runs the plant (else the idle check is void): well above the idle bar
        assert _plant_share(procs["plant"].pid, 1.0) > 2 * IDLE_SHARE
        procs["sweep"].send_signal(signum)
        if signum == signal.SIGKILL:
            assert procs["sweep"].wait(timeout=20) == -signal.SIGKILL
            deadline = time.monotonic() + 60.0  # the lease (20 s) and a window's time-out
            while time.monotonic() < deadline and "without stopping its schedule" not in log("plant"):
                time.sleep(0.2)  # poll interval of a condition wait
            assert "without stopping its schedule" in log("plant"), log("plant")[-2000:]
        else:
            assert procs["sweep"].wait(timeout=20) == 1
            sweep_log = log("sweep")
            assert f"sweep: stopped by {signal.Signals(signum).name}" in sweep_log
            assert "Traceback" not in sweep_log and "[FATAL]" not in sweep_log
            assert csv.read_text().startswith("omega_rad_s,"), "the finished frequencies' CSV"
        # the plant holds: over 3 s it uses well under a tenth of a core (the lockstep ran it near one)
        time.sleep(0.5)
        share = _plant_share(procs["plant"].pid, 3.0)
        assert procs["plant"].poll() is None and share < IDLE_SHARE, (share, log("plant")[-2000:])
    finally:
        stop_processes(procs, 20.0)
        for f in logs.values():
            f.close()


def test_a_stop_that_a_finalizer_swallowed_is_delivered_again(monkeypatch, capsys):
    """A signal's KeyboardInterrupt raised inside a ``__del__`` (rclpy's loggers, seen in
    the stress run: "Exception ignored in: RcutilsLogger.__del__" and ``saq road`` ran on
    to status 0) cannot propagate; ``saq``'s unraisable hook sends the stop again, so
    the command still ends "interrupted" with status 130 and no traceback."""
    import time

    from saq_sweep import cli

    class Finalizer:
        def __del__(self) -> None:
            raise KeyboardInterrupt  # as a stop signal arriving inside a finalizer does

    def command(_args) -> int:
        Finalizer()
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:  # the redelivered stop ends this
            time.sleep(0.01)
        return 0

    real = cli.build_parser

    def parser(only=None):
        p = real(only)
        for action in p._subparsers._group_actions:
            for sub in action.choices.values():
                sub.set_defaults(func=command)
        return p

    monkeypatch.setattr(cli, "build_parser", parser)
    assert cli.main(["laws"]) == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == "saq laws: interrupted" and "Traceback" not in err, err
