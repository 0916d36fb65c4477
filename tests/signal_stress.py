"""SIGINT / SIGTERM at random moments on the three-process graph (issue 15, must-show 4).

One *trial* starts the plant, controller and sweep console scripts (each with its own
log; the sweep records a bag), waits a random time (seeded), sends one signal to one
randomly chosen node, then stops the other two with SIGINT (the README's ``kill -INT``)
and checks:

* no process printed ``Traceback`` or ``[FATAL]`` (stdout and stderr, every process);
* the signalled node exited within ``exit_timeout_s`` (never killed);
* the signalled node printed one line ``<node>: stopped by <SIGNAL>`` after the signal
  (``ros2 run`` users see one line) and nothing else but, when the signal came while
  it started, its own start-up log line;
* the bag: either none was begun (the sweep was stopped before it opened one) or it is
  finalized -- no ``.<name>.partial`` directory left, ``metadata.yaml`` present, and
  ``rosbags`` (``rosbags.rosbag2.Reader``) opens it and reads every message.

Used by ``benchmarks/stress_signals.py`` (40 signals, the table) and
``tests/test_signals.py`` (a few, in CI).  The random moment spans start-up (imports,
``rclpy.init``, node construction), DDS discovery and the running lockstep.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["NODES", "Trial", "TrialResult", "plan", "run_trial", "node_env", "check_bag", "stop_processes"]

NODES = ("plant", "controller", "sweep")
BIN = Path(sys.executable).parent
_MARKERS = ("Traceback", "[FATAL]")


@dataclass(frozen=True)
class Trial:
    index: int
    node: str          # which of NODES is signalled
    signum: int        # signal.SIGINT or signal.SIGTERM
    delay_s: float     # after the three processes were started


@dataclass
class TrialResult:
    trial: Trial
    exited: bool                 # the signalled node exited within the timeout
    returncode: int | None
    lines_after: int             # lines the signalled node printed after the signal
    stop_lines: int              # of which "<node>: stopped by <SIGNAL>"
    markers: list[str]           # "<node>: <line>" for each Traceback / [FATAL] line
    bag: str                     # "none" (never begun), "ok (<n> msgs)" or the failure
    killed: list[str]            # nodes that had to be SIGKILLed at the end

    @property
    def ok(self) -> bool:
        return (self.exited and not self.markers and self.stop_lines == 1 and self.lines_after <= 2 and not self.killed
                and (self.bag == "none" or self.bag.startswith("ok")))


def plan(n_int: int, n_term: int, seed: int, max_delay_s: float) -> list[Trial]:
    """``n_int`` SIGINTs and ``n_term`` SIGTERMs in a seeded random order, each to a
    random node at a random moment in [0.05, ``max_delay_s``] s."""
    rng = random.Random(seed)
    sigs = [signal.SIGINT] * n_int + [signal.SIGTERM] * n_term
    rng.shuffle(sigs)
    return [Trial(i, rng.choice(NODES), int(s), round(rng.uniform(0.05, max_delay_s), 3))
            for i, s in enumerate(sigs)]


def interruptible() -> None:
    """``preexec_fn`` of a child that is to be stopped with SIGINT: SIGINT back to its
    default disposition.  A shell starts background jobs with SIGINT ignored, a child
    inherits that, and ``saq sweep`` rightly leaves an ignored SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def node_env(domain_id: int) -> dict[str, str]:
    """The DDS environment of every SAQ process (SAQ's default loopback-only profile
    unless one is set, the given domain)."""
    from saq_sweep.dds import ensure_loopback_dds

    env = dict(os.environ)
    ensure_loopback_dds(env)
    env["RMW_IMPLEMENTATION"] = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _commands(bag: Path) -> dict[str, list[str]]:
    # a sweep that cannot finish within a trial: never steady (tol 0), many windows
    return {
        "plant": [str(BIN / "plant")],
        "controller": [str(BIN / "controller"), "--ros-args", "-p", "law:=type4"],
        "sweep": [str(BIN / "sweep"), "--ros-args", "-p", "omegas:=8,9,10,11,12,13,14,15", "-p", "max_periods:=100000",
                  "-p", "tol:=0.0", "-p", "block_tol:=1e-12", "-p", f"bag_path:={bag}"],
    }


def check_bag(bag: Path) -> str:
    partial = [p.name for p in bag.parent.glob(f".{bag.name}.partial*")]
    if partial:
        return f"FAIL: left unfinalized ({', '.join(partial)})"
    if not bag.exists():
        return "none"
    if not (bag / "metadata.yaml").exists():
        return "FAIL: no metadata.yaml"
    from rosbags.rosbag2 import Reader, ReaderError

    try:
        with Reader(bag) as reader:
            n = sum(1 for _ in reader.messages())
            declared = reader.message_count
    except (ReaderError, OSError) as exc:  # the finding, reported as a row
        return f"FAIL: rosbags: {type(exc).__name__}: {exc}"
    if n != declared:
        return f"FAIL: {n} messages read, metadata says {declared}"
    return f"ok ({n} msgs)"


def stop_processes(procs: dict[str, subprocess.Popen], timeout_s: float) -> list[str]:
    """SIGINT every running process, wait; SIGKILL (and name) what does not exit."""
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    killed = []
    deadline = time.monotonic() + timeout_s
    for name, p in procs.items():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)
            killed.append(name)
    return killed


def run_trial(trial: Trial, work: Path, domain_id: int, exit_timeout_s: float = 15.0) -> TrialResult:
    """Run one trial in ``work`` (a fresh directory); see the module docstring."""
    work.mkdir(parents=True, exist_ok=True)
    bag = work / "bag"
    env = node_env(domain_id)
    logs = {n: open(work / f"{n}.log", "wb") for n in NODES}
    procs: dict[str, subprocess.Popen] = {}
    try:
        for name, cmd in _commands(bag).items():
            procs[name] = subprocess.Popen(cmd, stdout=logs[name], stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True)  # no terminal signals from the runner
        t0 = time.monotonic()
        time.sleep(max(0.0, trial.delay_s - (time.monotonic() - t0)))  # the random moment (not a synchronisation)
        target = procs[trial.node]
        logs[trial.node].flush()
        before = (work / f"{trial.node}.log").read_bytes().count(b"\n")
        if target.poll() is None:
            target.send_signal(trial.signum)
        try:
            target.wait(timeout=exit_timeout_s)
            exited = True
        except subprocess.TimeoutExpired:
            exited = False
        rc = target.returncode
        killed = stop_processes(procs, exit_timeout_s)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
        for f in logs.values():
            f.close()
    markers = []
    for name in NODES:
        for line in (work / f"{name}.log").read_text(errors="replace").splitlines():
            if any(m in line for m in _MARKERS):
                markers.append(f"{name}: {line.strip()}")
    lines = (work / f"{trial.node}.log").read_text(errors="replace").splitlines()[before:]
    stop = f"{trial.node}: stopped by {signal.Signals(trial.signum).name}"
    return TrialResult(trial, exited, rc, len(lines), sum(ln == stop for ln in lines), markers, check_bag(bag),
                       killed)
