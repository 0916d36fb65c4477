"""SIGINT / SIGTERM at random moments on every SAQ entry point (issues 15 and 30).

An *entry point* is what a user starts: ``ros2 run`` of each node (the launcher
``<prefix>/lib/<pkg>/<exe>`` that ``ros2 run`` execs, with the graph it needs around
it), ``saq sweep --engine graph``, ``saq road --engine graph``, ``saq demo`` and
``saq design --scheduler local`` (``ENTRY_POINTS``).  One *trial* starts the entry
point's processes (each in a session of its own, with its own log), waits a random,
seeded moment from 0 -- the interpreter's start-up included -- to the end of the run,
sends one signal to the entry point's process, and checks the stop contract:

* **its own stop:** it exits by itself within ``exit_timeout_s`` (never killed); a node
  prints one line ``<node>: stopped by <SIGNAL>`` (nothing else after the signal but its
  normal output: INFO log lines, a sweep's finished rows; no warning or error); a
  ``saq`` command ends with ``saq <cmd>: interrupted`` and status 130.  One that had finished before the signal exits 0.
* **no traceback:** no process printed ``Traceback`` or ``[FATAL]``.
* **bags:** every bag the trial began is readable -- finalized, or made readable by
  ``saq reindex`` (reported as such) -- and every message it declares is read
  (``rosbags``).
* **finished work on disk:** a sweep's CSV (the sweep node's ``csv_path``, ``saq sweep``'s
  ``transmissibility.csv``) has one row per frequency whose end marker is in the bag;
  ``saq design``'s ``designs.csv`` has only whole rows.
* **the others told:** after a stop of the sweep or road node -- signalled, or stopped
  next with SIGINT when the plant or controller was the one signalled -- the plant, when
  it still runs, holds: under ``IDLE_SHARE`` of a core over ``IDLE_WINDOW_S``
  (``/proc/<pid>/stat``; the lockstep runs it near a whole core).
* **nothing left behind:** once every process was stopped, no process of any trial
  session is alive (Dask's workers, DDS helpers).

A signal that lands before the interpreter has run SAQ's first line is handled by
CPython itself (death by the signal, or its ``init_import_site`` error for SIGINT):
such a trial is classed ``interpreter`` when, as the signal was sent, the process had
neither the stop signals blocked nor a SIGTERM handler (:func:`before_entry_point`),
it ended so, and it wrote nothing.  :func:`interpreter_floor_s` says how long that
start-up takes on an idle machine.

Used by ``benchmarks/stress_signals.py`` (40 signals per entry point, the table and a
results file) and ``tests/test_signals.py`` (a few, in CI).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["ENTRY_POINTS", "EntryPoint", "Trial", "TrialResult", "plan", "run_trial", "node_env", "check_bag",
           "stop_processes", "interruptible", "make_replay_bag", "interpreter_floor_s", "cpu_seconds",
           "IDLE_SHARE", "IDLE_WINDOW_S"]

BIN = Path(sys.executable).parent
#: ``ros2 run <pkg> <exe>`` execs ``<prefix>/lib/<pkg>/<exe>`` (setup.py data_files).
LIB = Path(sys.prefix) / "lib"
_MARKERS = ("Traceback", "[FATAL]")
#: A plant that holds uses less than this share of one core ...
IDLE_SHARE = 0.05
#: ... over this long, measured after ``IDLE_SETTLE_S``.
IDLE_WINDOW_S = 1.5
IDLE_SETTLE_S = 0.3
#: Windows tried before the plant counts as not holding (it must settle within them).
IDLE_WINDOWS = 3
#: The plant's start-up line (``saq_plant.node.PlantNode``): it is built, its timers run.
PLANT_UP = "[saq_plant]: plant "
#: How long a controller trial waits for the plant's fail-safe line (its time-out is 0.5 s).
FAILSAFE_WAIT_S = 3.0


def ros2_run(package: str, exe: str, *params: str) -> list[str]:
    """What ``ros2 run package exe --ros-args -p P...`` executes."""
    cmd = [str(LIB / package / exe)]
    if params:
        cmd.append("--ros-args")
        for p in params:
            cmd += ["-p", p]
    return cmd


def saq(*args: str) -> list[str]:
    return [str(BIN / "saq"), *args]


@dataclass(frozen=True)
class Fixtures:
    """What some entry points need besides their work directory."""

    replay_bag: Path | None = None


# A schedule that cannot finish within a trial: never steady (tol 0), many windows.
_ENDLESS_SWEEP = ("omegas:=8,9,10,11,12,13,14,15", "max_periods:=100000", "tol:=0.0", "block_tol:=1e-12")
# A schedule that ends within a trial (default criteria): signals after its end too.
_SHORT_SWEEP = ("omegas:=8,12,20,30",)


def _graph(driver: list[str]) -> dict[str, list[str]]:
    return {"plant": ros2_run("saq_plant", "plant"),
            "controller": ros2_run("saq_controller", "controller", "law:=type4"),
            "driver": driver}


def _sweep_node(work: Path, schedule: tuple[str, ...]) -> list[str]:
    return ros2_run("saq_sweep", "sweep", *schedule, f"bag_path:={work / 'bag'}", f"csv_path:={work / 't.csv'}")


@dataclass(frozen=True)
class EntryPoint:
    """One way a user starts SAQ: the processes of a trial (role -> argv, ``target``
    the one signalled) and ``horizon_s``, the latest signal moment: for one that ends by
    itself about its run on the 2-core machine (the benchmark measures it instead), for
    the plant, controller and live nodes, which run until stopped, start-up, discovery
    and seconds of the lockstep."""

    name: str
    how: str
    target: str
    kind: str                     # "node" (stop line "<label>: stopped by ...") or "command" (saq)
    label: str                    # the node's stop-line label, or the saq sub-command
    horizon_s: float
    build: Callable[[Path, Fixtures], dict[str, list[str]]]
    outputs: tuple[str, ...] = ()  # what the target itself writes, relative to the trial's directory
    finite: bool = True           # it ends by itself (the plant, controller and live nodes run until stopped)

    def commands(self, work: Path, fixtures: Fixtures) -> dict[str, list[str]]:
        return self.build(work, fixtures)


def _replay_build(work: Path, fx: Fixtures) -> dict[str, list[str]]:
    if fx.replay_bag is None:
        raise ValueError("replay: needs Fixtures.replay_bag (make_replay_bag)")
    return {"controller": ros2_run("saq_controller", "controller", "law:=type4"),
            "target": ros2_run("saq_sweep", "replay", f"bag:={fx.replay_bag}", "only:=/saq/measurements",
                               "clock:=false", "step_topic:=/saq/measurements", "answer_topic:=/saq/damper_cmd",
                               "rate:=1.0")}


ENTRY_POINTS: dict[str, EntryPoint] = {e.name: e for e in (
    EntryPoint("plant", "ros2 run saq_plant plant", "plant", "node", "plant", 6.0,
               lambda w, fx: _graph(_sweep_node(w, _ENDLESS_SWEEP)), finite=False),
    EntryPoint("controller", "ros2 run saq_controller controller", "controller", "node", "controller", 6.0,
               lambda w, fx: _graph(_sweep_node(w, _ENDLESS_SWEEP)), finite=False),
    EntryPoint("sweep", "ros2 run saq_sweep sweep", "driver", "node", "sweep", 11.0,
               lambda w, fx: _graph(_sweep_node(w, _SHORT_SWEEP)), outputs=("bag", ".bag.partial", "t.csv")),
    EntryPoint("road", "ros2 run saq_sweep road", "driver", "node", "road", 4.0,
               lambda w, fx: _graph(ros2_run("saq_sweep", "road", "road:=iso8608:C", "length_m:=120",
                                             f"bag_path:={w / 'bag'}")), outputs=("bag", ".bag.partial")),
    EntryPoint("replay", "ros2 run saq_sweep replay", "target", "node", "replay", 18.0, _replay_build),
    EntryPoint("live", "ros2 run saq_sweep live", "live", "node", "live", 6.0,
               lambda w, fx: {**_graph(_sweep_node(w, _ENDLESS_SWEEP)),
                              "live": ros2_run("saq_sweep", "live", "port:=0")}, finite=False),
    EntryPoint("saq-sweep", "saq sweep --engine graph", "target", "command", "sweep", 5.5,
               lambda w, fx: {"target": saq("sweep", "--engine", "graph", "--law", "type4", "--omega", "6:30:6",
                                            "--out", str(w / "out"))}, outputs=("out",)),
    EntryPoint("saq-road", "saq road --engine graph", "target", "command", "road", 4.0,
               lambda w, fx: {"target": saq("road", "--engine", "graph", "--law", "type1", "--road", "iso8608:C",
                                            "--speed", "20", "--length", "100", "--out", str(w / "out"))},
               outputs=("out",)),
    EntryPoint("saq-demo", "saq demo", "target", "command", "demo", 30.0,
               lambda w, fx: {"target": saq("demo", "--omega", "15:25:2", "--out", str(w / "out"))}, outputs=("out",)),
    EntryPoint("saq-design", "saq design --scheduler local", "target", "command", "design", 5.0,
               lambda w, fx: {"target": saq("design", "--law", "type1", "--grid", "zeta=0.2:1.0:6", "--objectives",
                                            "acc_peak,susp_peak", "--omega", "2:20:8", "--reference", "none",
                                            "--scheduler", "local", "--workers", "1", "--out", str(w / "out"))},
               outputs=("out",)),
)}


@dataclass(frozen=True)
class Trial:
    index: int
    entry: str         # a key of ENTRY_POINTS
    signum: int        # signal.SIGINT or signal.SIGTERM
    delay_s: float     # after the processes were started


@dataclass
class TrialResult:
    trial: Trial
    outcome: str                  # "stopped", "ended first", "interpreter", or what failed
    returncode: int | None
    lines_after: int              # lines the target printed after the signal
    markers: list[str]            # "<role>: <line>" for each Traceback / [FATAL] line
    bags: list[str]               # one verdict per bag begun: "ok (<n> msgs)", "reindexed ok (...)", "FAIL: ..."
    work: str                     # "" or the finished-work check's failure
    plant_idle_share: float | None  # after the sweep/road node's stop (None: no plant or not measured)
    leftovers: list[str] = field(default_factory=list)  # roles killed at the end, or sessions left alive
    target_s: float | None = None  # from its start to its exit
    plant_failsafe: bool | None = None  # controller trials: the plant was in fail-safe when the driver stopped

    @property
    def ok(self) -> bool:
        return (self.outcome in ("stopped", "ended first", "interpreter") and not self.markers and not self.work
                and all(not b.startswith("FAIL") for b in self.bags) and not self.leftovers
                and (self.plant_idle_share is None or self.plant_idle_share < IDLE_SHARE))


def plan(entries: list[str], n_int: int, n_term: int, seed: int,
         horizons: dict[str, float] | None = None) -> list[Trial]:
    """For each entry point ``n_int`` SIGINTs and ``n_term`` SIGTERMs in a seeded random
    order, each at a random moment in [0, horizon] s (``horizons`` or the entry's own)."""
    rng = random.Random(seed)
    trials: list[Trial] = []
    for name in entries:
        horizon = (horizons or {}).get(name, ENTRY_POINTS[name].horizon_s)
        sigs = [signal.SIGINT] * n_int + [signal.SIGTERM] * n_term
        rng.shuffle(sigs)
        trials += [Trial(len(trials) + i, name, int(s), round(rng.uniform(0.0, horizon), 3))
                   for i, s in enumerate(sigs)]
    return trials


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


def _signal_mask(status: str, field_name: str) -> int:
    for line in status.splitlines():
        if line.startswith(field_name + ":"):
            return int(line.split()[1], 16)
    return 0


def before_entry_point(pid: int) -> bool:
    """Whether process ``pid`` has not yet reached SAQ's entry point: neither are the stop
    signals blocked (``entry_points``: from the entry's first line until the node is
    built, and again once it is done) nor is a handler of SIGTERM installed (the nodes'
    and ``saq``'s, while they run) -- the interpreter is still starting (``/proc/<pid>/status``
    ``SigBlk`` and ``SigCgt``: bit ``n - 1`` for signal ``n``)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False
    both = (1 << (signal.SIGINT - 1)) | (1 << (signal.SIGTERM - 1))
    blocked = _signal_mask(status, "SigBlk") & both == both
    term_caught = bool(_signal_mask(status, "SigCgt") & (1 << (signal.SIGTERM - 1)))
    return not blocked and not term_caught


def _wait_entered(proc: subprocess.Popen, timeout_s: float) -> None:
    """Until ``proc`` has reached SAQ's entry point (or exited): the harness's own stop
    signals to the other roles must not land in their interpreter's start-up, which
    only the trial's signal is there to probe."""
    deadline = time.monotonic() + timeout_s
    while proc.poll() is None and before_entry_point(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.01)  # poll interval of a condition wait


def interpreter_floor_s(repeats: int = 5) -> float:
    """The shortest time this interpreter takes to start and exit (``python -c pass``,
    site and the ROS wheels' ``.pth`` included): a signal before SAQ's first line lands
    within about this long of the process' start."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.monotonic()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        best = min(best, time.monotonic() - t0)
    return best


def make_replay_bag(work: Path, domain_id: int) -> Path:
    """A short recorded sweep (``saq sweep --engine graph``) for the replay node to play."""
    out = work / "replay_source"
    proc = subprocess.run(saq("sweep", "--engine", "graph", "--law", "type4", "--omega", "8:12:2", "--out", str(out)),
                          env=node_env(domain_id), capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"replay fixture: saq sweep exited {proc.returncode}: {proc.stderr[-2000:]}")
    return out / "bag"


def _bag_messages(bag: Path) -> tuple[int, int, int]:
    """(messages read, messages the metadata declares, /saq/segment end markers)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    n = ends = 0
    with Reader(bag) as reader:
        declared = reader.message_count
        for conn, _t, raw in reader.messages():
            n += 1
            if conn.topic == "/saq/segment":
                marker = json.loads(store.deserialize_cdr(raw, conn.msgtype).data)
                ends += marker.get("event") == "end"
    return n, declared, ends


def check_bag(bag: Path, *, reindex_env: dict[str, str] | None = None) -> str:
    """``none`` (never begun), ``ok (<n> msgs, <e> ends)``, ``reindexed ok (...)`` (left
    unfinalized and made readable by ``saq reindex``: only when ``reindex_env`` is
    given) or ``FAIL: ...``."""
    from rosbags.rosbag2 import ReaderError

    partial = bag.with_name(f".{bag.name}.partial")
    prefix = ""
    if partial.exists():
        if reindex_env is None:
            return f"FAIL: left unfinalized ({partial.name})"
        fixed = bag.with_name(f"{bag.name}_reindexed")
        proc = subprocess.run(saq("reindex", str(partial), "--out", str(fixed)), env=reindex_env,
                              capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            return f"FAIL: left unfinalized, saq reindex exited {proc.returncode}: {proc.stderr.strip()[-300:]}"
        bag, prefix = fixed, "reindexed "
    if not bag.exists():
        return "none"
    if not (bag / "metadata.yaml").exists():
        return "FAIL: no metadata.yaml"
    try:
        n, declared, ends = _bag_messages(bag)
    except (ReaderError, OSError, ValueError) as exc:  # the finding, reported as a row
        return f"FAIL: rosbags: {type(exc).__name__}: {exc}"
    if n != declared:
        return f"FAIL: {n} messages read, metadata says {declared}"
    return f"{prefix}ok ({n} msgs, {ends} ends)"


def _csv_rows(path: Path) -> list[list[str]] | None:
    if not path.exists():
        return None
    return list(csv.reader(io.StringIO(path.read_text())))


def _ends(verdict: str) -> int | None:
    if "ok (" not in verdict:
        return None
    return int(verdict.rsplit(", ", 1)[1].split()[0])


def _finished_work(entry: EntryPoint, work: Path, bag_verdicts: dict[Path, str]) -> str:
    """'' when what the entry point finished is on disk (module docstring), else why not."""
    if entry.name in ("sweep", "saq-sweep"):
        bag = work / "bag" if entry.name == "sweep" else work / "out" / "bag"
        table = work / "t.csv" if entry.name == "sweep" else work / "out" / "transmissibility.csv"
        ends = _ends(bag_verdicts.get(bag, "none"))
        rows = _csv_rows(table)
        if ends is None:
            return "" if rows is None or len(rows) <= 1 else f"{table.name}: rows but no bag"
        if rows is None:
            return f"{table.name}: missing, the bag has {ends} finished frequencies"
        if len(rows) - 1 != ends:
            return f"{table.name}: {len(rows) - 1} rows, the bag has {ends} finished frequencies"
    if entry.name == "saq-design":
        rows = _csv_rows(work / "out" / "designs.csv")
        if rows and any(len(r) != len(rows[0]) for r in rows[1:]):
            return "designs.csv: a partial row"
    return ""


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (/proc/<pid>/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _idle_share(pid: int) -> float | None:
    """The plant's share of a core over ``IDLE_WINDOW_S``, after ``IDLE_SETTLE_S``: the
    first window under ``IDLE_SHARE`` of up to ``IDLE_WINDOWS`` (a plant just up may
    still be discovering its peers on a loaded machine), else the last."""
    time.sleep(IDLE_SETTLE_S)
    share = None
    try:
        for _ in range(IDLE_WINDOWS):
            c0, t0 = cpu_seconds(pid), time.monotonic()
            time.sleep(IDLE_WINDOW_S)
            share = (cpu_seconds(pid) - c0) / (time.monotonic() - t0)
            if share < IDLE_SHARE:
                break
    except (FileNotFoundError, ProcessLookupError):
        return None  # it exited meanwhile
    return share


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


def _sessions_left(procs: dict[str, subprocess.Popen], timeout_s: float) -> list[str]:
    """Roles whose session (each was started in its own) still has a live process after
    ``timeout_s``; those are killed."""
    left = []
    deadline = time.monotonic() + timeout_s
    for name, p in procs.items():
        while True:
            try:
                os.killpg(p.pid, 0)
            except ProcessLookupError:
                break
            if time.monotonic() > deadline:
                left.append(f"{name}: a process of its session outlived it")
                os.killpg(p.pid, signal.SIGKILL)
                break
            time.sleep(0.05)  # poll interval of a condition wait
    return left


def _wait_for_line(path: Path, log: io.BufferedWriter, text: str, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        log.flush()
        if text in path.read_text(errors="replace"):
            return True
        time.sleep(0.05)  # poll interval of a condition wait
    return False


_LOG_STAMP = re.compile(r"^\[(?:DEBUG|INFO|WARN|ERROR|FATAL)\] \[(\d+\.\d+)\]")


def _log_stamp(line: str) -> float:
    """The wall-clock stamp of a ROS log line (``[WARN] [1798119258.0015] [node]: ...``);
    +inf for any other line (counted as after the signal)."""
    m = _LOG_STAMP.match(line)
    return float(m.group(1)) if m else math.inf


def _log_lines(path: Path) -> list[str]:
    return path.read_text(errors="replace").splitlines()


#: A node's normal output: an INFO log line, what the sweep node prints of each finished
#: frequency (``saq_sweep.nodes.sweep``), a ``# `` summary line (the sweep's lockstep
#: rate, the road's ride).
#: Warnings of the run itself, which a loaded machine can raise in the moment of the
#: signal: the plant's fail-safe when its controller answers late (not the stop's output).
RUN_WARNINGS = ("FAIL-SAFE damper",)
_NORMAL_OUTPUT = re.compile(r"^(\[INFO\] |[0-9][0-9.eE+-]*,|# )")


def _own_stop(entry: EntryPoint, trial: Trial, rc: int | None, lines: list[str], wrote: bool,
              signalled: bool, pre_entry: bool) -> str:
    """The target's own outcome: "stopped", "ended first", "interpreter" or the failure."""
    name = signal.Signals(trial.signum).name
    if not signalled:
        return "ended first" if rc == 0 else f"FAIL: ended first with status {rc}"
    if rc is None:
        return "FAIL: did not exit"
    pre_site = rc == -trial.signum or (trial.signum == signal.SIGINT and any("init_import_site" in ln for ln in lines))
    if pre_site and not wrote and pre_entry:
        return "interpreter"
    if entry.kind == "node":
        stop = f"{entry.label}: stopped by {name}"
        if rc == 0 and stop not in lines and entry.finite:
            return "ended first"  # done as the signal came: run_main defers it while the interpreter exits
        # besides the stop line only the node's own normal output: INFO log lines (its
        # start-up line, a run completing as the signal came), a sweep's finished rows and
        # summary lines on stdout -- no warning, no error
        extra = [ln for ln in lines if ln != stop and not _NORMAL_OUTPUT.match(ln)
                 and not any(w in ln for w in RUN_WARNINGS)]
        stops = lines.count(stop)
        if stops != 1 or extra:
            return f"FAIL: {stops} stop lines, other lines after the signal: {extra[:2]} (status {rc})"
        return "stopped" if rc in (0, 1) else f"FAIL: status {rc}"
    last = lines[-1] if lines else ""
    if rc == 0:
        return "ended first"  # done as the signal came: the launcher defers it while the interpreter exits
    if rc != 130 or last != f"saq {entry.label}: interrupted":
        return f"FAIL: status {rc}, last line {last!r}"
    return "stopped"


def _wrote_anything(entry: EntryPoint, work: Path) -> bool:
    """Whether the target has written any of its outputs (another role's do not count)."""
    return any((work / name).exists() for name in entry.outputs)


def run_trial(trial: Trial, work: Path, domain_id: int, fixtures: Fixtures = Fixtures(), *,
              exit_timeout_s: float = 20.0) -> TrialResult:
    """Run one trial in ``work`` (a fresh directory); see the module docstring."""
    entry = ENTRY_POINTS[trial.entry]
    work.mkdir(parents=True, exist_ok=True)
    env = node_env(domain_id)
    cmds = entry.commands(work, fixtures)
    log_paths = {r: work / f"{r}.log" for r in cmds}
    logs = {r: log_paths[r].open("wb") for r in cmds}
    procs: dict[str, subprocess.Popen] = {}
    signalled = False
    pre_entry = False
    signal_wall_s = math.inf
    idle: float | None = None
    failsafe: bool | None = None
    before = 0
    try:
        for role, cmd in cmds.items():
            procs[role] = subprocess.Popen(cmd, stdout=logs[role], stderr=subprocess.STDOUT, env=env,
                                           start_new_session=True,  # no terminal signals from the runner
                                           preexec_fn=interruptible)
        target = procs[entry.target]
        t_target = time.monotonic()
        try:  # the moment, or the target's own end if that comes first
            target.wait(timeout=max(0.0, trial.delay_s - (time.monotonic() - t_target)))
        except subprocess.TimeoutExpired:
            logs[entry.target].flush()
            before = len(_log_lines(log_paths[entry.target]))
            pre_entry = before_entry_point(target.pid)
            signal_wall_s = time.time()
            target.send_signal(trial.signum)
            signalled = True
        try:
            target.wait(timeout=exit_timeout_s)
        except subprocess.TimeoutExpired:
            pass
        rc = target.returncode
        target_s = time.monotonic() - t_target if rc is not None else None
        driver = procs.get("driver")
        if "plant" in procs and driver is not None:
            if entry.target == "controller" and signalled:
                # the car without its controller: the plant's fail-safe, then the schedule's stop
                failsafe = _wait_for_line(log_paths["plant"], logs["plant"], "FAIL-SAFE", FAILSAFE_WAIT_S)
            if driver is not target and driver.poll() is None:
                _wait_entered(driver, exit_timeout_s)  # (not the trial's signal: past its interpreter start-up)
                driver.send_signal(signal.SIGINT)  # the sweep or road node stopped next
            try:
                driver.wait(timeout=exit_timeout_s)
            except subprocess.TimeoutExpired:
                pass
            # (measured once the plant is up: its own start-up is not idling)
            if (procs["plant"].poll() is None and driver.poll() is not None
                    and _wait_for_line(log_paths["plant"], logs["plant"], PLANT_UP, exit_timeout_s)):
                idle = _idle_share(procs["plant"].pid)
        for p in procs.values():
            _wait_entered(p, exit_timeout_s)
        killed = stop_processes(procs, exit_timeout_s)
        leftovers = [f"{r}: killed" for r in killed] + _sessions_left(procs, 10.0)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
        for f in logs.values():
            f.close()
    markers = [f"{r}: {ln.strip()}" for r in cmds for ln in _log_lines(log_paths[r]) if any(m in ln for m in _MARKERS)]
    # after the signal: the lines counted then on, less log lines stamped before it (a
    # node writes its log itself; a line can reach the file after the count)
    lines = [ln for ln in _log_lines(log_paths[entry.target])[before:] if _log_stamp(ln) >= signal_wall_s - 1e-3]
    wrote = _wrote_anything(entry, work)
    outcome = _own_stop(entry, trial, rc, lines, wrote, signalled, pre_entry)
    if outcome == "interpreter":
        markers = [m for m in markers if not m.startswith(f"{entry.target}: ")]
    verdicts = {b: check_bag(b, reindex_env=env) for b in _bags_begun(work)}
    return TrialResult(trial, outcome, rc, len(lines), markers, [f"{b.relative_to(work)}: {v}" for b, v in verdicts.items()],
                       _finished_work(entry, work, verdicts), idle, leftovers, target_s,
                       failsafe)


def _bags_begun(work: Path) -> list[Path]:
    """Every bag a trial began under ``work``, by its final name: finalized ones (a
    ``metadata.yaml`` outside any dot folder) and those left as ``DIR/.NAME.partial``."""
    final = {p.parent for p in work.rglob("metadata.yaml")
             if not any(part.startswith(".") for part in p.relative_to(work).parts)}
    partial = {p.parent / p.name[1:-len(".partial")] for p in work.rglob(".*.partial") if p.is_dir()}
    return sorted(final | partial)
