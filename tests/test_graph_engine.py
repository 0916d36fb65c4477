"""The node graph as an engine: accuracy against the ideal engine, three processes,
the rig's 180 ms actuator (§4.4), fail-safe and signals with real subprocesses.

In-process tests compose the three nodes in one EventsExecutor on a fresh Context
(``ros_context``); subprocess tests run the console scripts with the DDS environment
of ``conftest.py`` (loopback profile, per-run ROS_DOMAIN_ID).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(600)

BIN = Path(sys.executable).parent
SRC = Path(__file__).resolve().parents[1] / "src"


def _law(name, **gains):
    """The law as the graph takes it (``LawChoice``); ``.build(...)`` for the ideal engine."""
    from saq_controller.laws import LawChoice

    return LawChoice.of(name, gains)


def _built(choice, params):
    return choice.build(params)


def _rig_type4():
    from saq_controller.laws import LawChoice

    return LawChoice.of("type4", damper="firm")  # Table A.4: firm on, soft off


def _rel(g, i):
    return abs(g / i - 1.0)


# --------------------------------------------------------------------- accuracy (§3.2)

@pytest.mark.parametrize("law_name, omegas", [
    # passive at 8.16 and 30 rad/s: test_nodes.py::test_graph_sweep_matches_ideal_and_bag_is_complete
    ("type1", (8.16, 30.0)),
    ("type2", (8.16, 30.0)),      # 30 rad/s: not_converged in both engines (the no-number branch)
    ("type2star", (8.16, 30.0)),  # with predicted switch timing (the default); see below
    # 20 rad/s, not 30: at 30 type 3 does not converge in either engine (573 periods of
    # graph time for the branch type 2 at 30 already checks)
    ("type3", (8.16, 20.0)),
    ("type4", (8.16, 30.0)),
])
def test_graph_reproduces_ideal_engine_at_1kHz(ros_context, law_name, omegas):
    """1 kHz, instant actuator: within 0.05 % of the ideal engine where it converges
    (observed at most 7.4e-5, type 2* at 30 rad/s, and 7.3e-5, type 3 at 20; types 1-4
    otherwise <= 3.4e-5); where
    it does not (chattering / not_converged) the graph reports no converged number."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import run_graph
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    law = _law(law_name)
    run = run_graph(p, law, list(omegas), 0.01, context=ros_context, timeout_s=400)
    assert len(run.results) == len(omegas)
    for g in run.results:
        ideal = steady_state(p, _built(law, p), g.omega_rad_s, 0.01)
        if ideal.converged:
            assert g.status == "converged", (law_name, g.omega_rad_s, g.status)
            for gv, iv in ((g.T_acc, ideal.T_acc), (g.T_susp, ideal.T_susp), (g.T_tire, ideal.T_tire)):
                assert _rel(gv, iv) < 5e-4, (law_name, g.omega_rad_s, gv, iv)
        else:
            assert g.status != "converged", (law_name, g.omega_rad_s, ideal.status, g.T_acc)
            assert math.isnan(g.T_acc)


@pytest.mark.parametrize("law_name, v1_source, steady_bar", [
    ("passive", None, 1e-4),  # the window rule's tol 1e-4 between windows: observed 2.8e-6
    # the integrated accelerometer never forgets its offset (pure integration), and the
    # offset depends on the history: observed 2.7e-3 after 16 rad/s (1.1e-4 after 8.16)
    ("type1", "accelerometer", 5e-3),
])
def test_start_rest_repeats_a_lone_frequency_and_continuous_carries_the_state(ros_context, law_name, v1_source,
                                                                              steady_bar):
    """Issue 14: with ``start`` "rest" (the default) the plant starts every frequency at
    x = x' = 0 (``/saq/excitation``'s ``from_rest``), and the first command there answers
    that state (the window's last measurement goes out after the sweep's decision), with
    the controller's estimates restarted (``/saq/measurements``' ``from_rest``: type 1
    with x1' integrated from the accelerometer would otherwise carry the last
    frequency's x1' on, and its finite-difference rates).  So the second frequency of a
    sweep gives the row of a sweep of it alone, to the bit (the lockstep is
    deterministic); "continuous" starts it from the state the first one left: another
    transient, so not the same bits, the same steady state (for type 1 on the integrated
    accelerometer, the same up to the offset its integral carries).  The first frequency
    is 16 rad/s, not the body resonance: its transient from rest is 59 periods of 0.39 s
    against 171 of 0.77 s at 8.16 rad/s, and the point is the same."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph

    p = preset("chalasani")
    law = _law(law_name)
    rest_opts, carry_opts = GraphOptions(v1_source=v1_source), GraphOptions(v1_source=v1_source, start="continuous")

    def row(r):
        return (r.status, r.periods, r.T_acc, r.T_susp, r.T_tire)

    lone = run_graph(p, law, [30.0], 0.01, options=rest_opts, context=ros_context, timeout_s=300).results[0]
    rest = run_graph(p, law, [16.0, 30.0], 0.01, options=rest_opts, context=ros_context, timeout_s=300).results[1]
    carried = run_graph(p, law, [16.0, 30.0], 0.01, options=carry_opts, context=ros_context, timeout_s=300).results[1]
    assert lone.converged and row(rest) == row(lone)
    assert carried.converged and row(carried) != row(lone)
    assert _rel(carried.T_acc, lone.T_acc) < steady_bar


def test_graph_stepped_sine_shows_the_type4_jump_as_the_ideal_engine(ros_context):
    """Issue 14: the graph's stepped sine (``start`` "continuous", the ``--start up|down``
    of ``saq sweep --engine graph``) reaches both coexisting orbits of type 4 on
    ``chalasani`` at 22.58 rad/s (README, "Coexisting orbits and jumps"): from 18 rad/s
    the low-deflection one, from 27 rad/s the high-deflection one (T_susp about 2x
    apart), each equal to the ideal engine's stepped sine within the 1 kHz graph's
    agreement (observed 8.0e-5, T_acc stepping up)."""
    from saq_plant.model.params import preset
    from saq_plant.model.steady import steady_state
    from saq_sweep.nodes.graph import GraphOptions, run_graph

    p = preset("chalasani")
    law = _law("type4")
    stepped = GraphOptions(start="continuous")
    branch = {}
    for name, before in (("up", 18.0), ("down", 27.0)):
        g = run_graph(p, law, [before, 22.58], 0.01, options=stepped, context=ros_context, timeout_s=300).results[1]
        first = steady_state(p, _built(law, p), before, 0.01)
        ideal = steady_state(p, _built(law, p), 22.58, 0.01, start=first.final_state)
        assert g.converged and ideal.converged, (name, g.status, ideal.status)
        for gv, iv in ((g.T_acc, ideal.T_acc), (g.T_susp, ideal.T_susp), (g.T_tire, ideal.T_tire)):
            assert _rel(gv, iv) < 5e-4, (name, gv, iv)
        branch[name] = g
    assert branch["down"].T_susp > 1.8 * branch["up"].T_susp  # the jump


def test_sweep_start_parameter_is_checked_and_says_which_segments_start_from_rest():
    from saq_sweep.nodes.sweep import SWEEP_STARTS, SweepConfig

    with pytest.raises(ValueError, match=r"^start: must be one of rest, continuous \(got 'sideways'\)$"):
        SweepConfig.from_values({"omegas": "8,9", "start": "sideways"})
    assert list(SWEEP_STARTS) == ["rest", "continuous"]
    rest, carried = (SweepConfig.from_values({"omegas": "8,9,10", "start": v}) for v in SWEEP_STARTS)
    assert [rest.from_rest(i) for i in range(3)] == [True, True, True]
    assert [carried.from_rest(i) for i in range(3)] == [True, False, False]  # a reused plant starts at rest too
    assert SweepConfig.from_values(carried.ros_parameters()) == carried


def test_sampling_error_shrinks_with_control_rate_and_predicted_switching_removes_it(ros_context):
    """Type 2* at 30 rad/s.  ``sampled`` switch timing (zero-order hold): the difference
    to the ideal engine is the delay of the sampled on-off law, O(dt) -- at 4 kHz less
    than half the 1 kHz error.  ``predicted`` (the default with an instant actuator): the
    switch falls at the extrapolated zero of Phi inside the period and the velocity
    estimate knows the commanded force steps -- at 1 kHz a quarter of the sampled 4 kHz
    error at most, and within 0.05 % (observed: sampled 3.4e-2 at 1 kHz, 8.8e-3 at 4 kHz;
    predicted 9.3e-5 at 1 kHz)."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    law = _law("type2star")
    ideal = steady_state(p, _built(law, p), 30.0, 0.01)
    assert ideal.converged

    def worst(rate: float, timing: str) -> float:
        g = run_graph(p, law, [30.0], 0.01, options=GraphOptions(control_rate_hz=rate, switch_timing=timing),
                      context=ros_context, timeout_s=400).results[0]
        assert g.status == "converged", (rate, timing, g.status)
        return max(_rel(g.T_acc, ideal.T_acc), _rel(g.T_susp, ideal.T_susp), _rel(g.T_tire, ideal.T_tire))

    sampled_1k, sampled_4k = worst(1000.0, "sampled"), worst(4000.0, "sampled")
    predicted_1k = worst(1000.0, "predicted")
    assert sampled_4k < 0.5 * sampled_1k
    assert predicted_1k < 0.25 * sampled_4k and predicted_1k < 5e-4, (predicted_1k, sampled_1k, sampled_4k)


# ------------------------------------------------------------- rig actuator (§4.2, §4.4)

def test_rig_switching_time_loses_the_sa_benefit_at_high_frequency(ros_context):
    """Type 4 on the rig (Table A.4 firm/soft, A = 6.35 mm): the 180 ms shutter changes
    little at 0.5-1 Hz and costs a lot above the switching limit; completed switches per
    period can never exceed T / 0.18 s."""
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import GraphOptions, run_graph

    p = preset("rig")
    law = _rig_type4()
    hz = (0.5, 1.0, 2.0, 3.0)
    omegas = [2 * math.pi * f for f in hz]
    kw = dict(context=ros_context, timeout_s=400)
    instant = run_graph(p, law, omegas, 0.00635, options=GraphOptions(switch_time_s=0.0, max_periods=120), **kw).results
    slow = run_graph(p, law, omegas, 0.00635, options=GraphOptions(switch_time_s=0.18, max_periods=120), **kw).results
    for f, a, b in zip(hz, instant, slow):
        assert a.status == "converged" and b.status == "converged", (f, a.status, b.status)
        assert math.isfinite(b.switches_per_period)
        assert b.switches_per_period <= 1.0 / (f * 0.18) + 1e-9  # each switch needs 180 ms
        if f <= 1.0:
            assert _rel(b.T_acc, a.T_acc) < 0.15, (f, a.T_acc, b.T_acc)
    by_f = dict(zip(hz, zip(instant, slow)))
    assert by_f[2.0][1].T_acc > 1.2 * by_f[2.0][0].T_acc  # the loss above ~1.8 Hz
    assert by_f[2.0][1].switches_per_period < by_f[2.0][0].switches_per_period


# ------------------------------------------------------------------- three processes

def _env():
    env = dict(os.environ)
    # the console scripts import the packages; a source checkout on PYTHONPATH wins
    env["PYTHONPATH"] = os.pathsep.join([str(SRC / "saq_plant"), str(SRC / "saq_controller"), str(SRC / "saq_sweep")]
                                        + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def _exe(name):
    exe = BIN / name
    if not exe.exists():
        pytest.skip(f"console script {name} not installed")
    return str(exe)


def _start(args, log):
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=_env(), start_new_session=True)


def _stop(procs):
    for pr in procs:
        if pr.poll() is None:
            pr.send_signal(signal.SIGINT)
    for pr in procs:
        try:
            pr.wait(timeout=20)
        except subprocess.TimeoutExpired:
            pr.kill()
            pr.wait(timeout=10)


def _run_sweep(params, timeout_s):
    """Run the sweep console script to the end; on timeout Ctrl-C it and keep its output."""
    args = [_exe("sweep"), "--ros-args"]
    for p in params:
        args += ["-p", p]
    sweep = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=_env())
    try:
        out, _ = sweep.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        sweep.send_signal(signal.SIGINT)
        out, _ = sweep.communicate(timeout=30)
        return -999, out
    return sweep.returncode, out


def _check_bag(bag_dir):
    """Finalized: rosbags AnyReader (BagReader) and mcap + mcap-ros2-support decode all."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from saq_sweep.io.bags import BagReader

    assert (bag_dir / "metadata.yaml").exists()
    with BagReader(bag_dir) as bag:
        n = sum(1 for _ in bag.messages())
    mcap_file = next(bag_dir.glob("*.mcap"))
    with open(mcap_file, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_summary() is not None  # summary section written: finalized
        m = sum(1 for _ in reader.iter_decoded_messages())
    assert n == m and n > 0
    return n


def test_three_processes_write_the_same_csv_as_one(ros_context, tmp_path):
    from saq_plant.model.params import preset
    from saq_sweep.nodes.graph import run_graph
    from saq_plant.model.steady import Transmissibility

    p = preset("chalasani")
    omegas = (8.16, 40.0)  # the body resonance and above it (20 rad/s took a third of the test's time)
    one = run_graph(p, _law("type3"), list(omegas), 0.01, context=ros_context, timeout_s=300)
    csv_one = Transmissibility.from_results(one.results).to_csv()
    assert all(r.converged for r in one.results)

    logs = [open(tmp_path / f"{n}.log", "w") for n in ("plant", "controller")]
    # Lockstep determinism is the claim, not the wall-clock watchdogs: with the 0.5 s
    # default a process stalled by a loaded machine makes the plant go on without the
    # sweep's answer (once seen on 2 shared cores) and the rows differ.  30 s keeps the
    # watchdog out of it; test_nodes checks the watchdog itself.
    procs = [_start([_exe("plant"), "--ros-args", "-p", "failsafe_timeout_s:=30.0"], logs[0]),
             _start([_exe("controller"), "--ros-args", "-p", "law:=type3"], logs[1])]
    try:
        rc, out = _run_sweep(["omegas:=" + ",".join(map(str, omegas)), f"bag_path:={tmp_path / 'bag'}",
                              f"csv_path:={tmp_path / 't.csv'}"], timeout_s=240)
    finally:
        _stop(procs)
        for f in logs:
            f.close()
    assert rc == 0, out[-3000:] + (tmp_path / "plant.log").read_text()[-2000:]
    assert (tmp_path / "t.csv").read_text() == csv_one  # byte-identical: lockstep determinism
    _check_bag(tmp_path / "bag")


def _wait_for_messages(context, topic: str, cls, n: int, accept=lambda msg: True, timeout_s: float = 120.0) -> int:
    """Block until ``n`` messages of ``topic`` that ``accept`` have arrived, or the
    timeout; returns how many were seen."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    seen = []
    probe = rclpy.create_node("graph_probe", context=context)
    probe.create_subscription(cls, topic, lambda m: seen.append(m) if accept(m) else None,
                              QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(probe)
    try:
        deadline = time.monotonic() + timeout_s
        while len(seen) < n and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
    finally:
        ex.shutdown(timeout_sec=1.0)
        probe.destroy_node()
    return len(seen)


def _wait_for_windows(context, n: int, timeout_s: float = 120.0) -> int:
    """Block until the plant has reported ``n`` windows on /saq/period_peaks (the graph
    is past discovery and in lockstep), or the timeout; returns how many were seen."""
    from std_msgs.msg import Float64MultiArray

    from saq_plant.shared.protocol import TOPIC_PERIOD_PEAKS

    return _wait_for_messages(context, TOPIC_PERIOD_PEAKS, Float64MultiArray, n, timeout_s=timeout_s)


def test_sigint_on_the_sweep_leaves_a_finalized_bag(tmp_path, ros_context):
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("plant", "controller")]
    procs = [_start([_exe("plant")], logs[0]),
             _start([_exe("controller"), "--ros-args", "-p", "law:=type4"], logs[1])]
    bag = tmp_path / "bag"
    try:
        sweep = subprocess.Popen([_exe("sweep"), "--ros-args", "-p", "omegas:=8,9,10,11,12,13,14,15",
                                  "-p", "max_periods:=100000", "-p", "tol:=1e-12", "-p", "block_tol:=1e-12",
                                  "-p", f"bag_path:={bag}"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=_env())
        assert _wait_for_windows(ros_context, 10) >= 10  # discovery done, the sweep is recording
        assert sweep.poll() is None
        sweep.send_signal(signal.SIGINT)
        out, _ = sweep.communicate(timeout=60)
    finally:
        _stop(procs)
        for f in logs:
            f.close()
    assert sweep.returncode in (0, 1), out[-2000:]
    assert "Traceback" not in out
    n = _check_bag(bag)
    assert n > 100


def test_killing_the_controller_mid_sweep_enters_failsafe_and_the_bag_stays_complete(tmp_path, ros_context):
    from saq_plant.shared.protocol import PERIOD_PEAKS_FIELDS, TOPIC_PERIOD_PEAKS
    from saq_sweep.io.bags import BagReader

    # long enough that a loaded 2-core CI machine never stalls the controller past it in
    # lockstep (0.3 s once tripped there at t = 4.4 s and resumed 27 ms later)
    timeout_s = 2.0
    plant_log = tmp_path / "plant.log"
    logs = [open(plant_log, "w"), open(tmp_path / "controller.log", "w")]
    plant = _start([_exe("plant"), "--ros-args", "-p", f"failsafe_timeout_s:={timeout_s}"], logs[0])
    ctl = _start([_exe("controller"), "--ros-args", "-p", "law:=type4"], logs[1])
    bag = tmp_path / "bag"
    try:
        # 30 rad/s: 100 windows of 210 ms (21 s simulated); after the kill the plant runs
        # on the fail-safe damper in about real time
        sweep = subprocess.Popen([_exe("sweep"), "--ros-args", "-p", "omegas:=30", "-p", "max_periods:=100",
                                  "-p", "min_segment_s:=0.0", "-p", "tol:=1e-12", "-p", "block:=1000", "-p", f"bag_path:={bag}"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=_env())
        assert _wait_for_windows(ros_context, 30) >= 30  # in lockstep: 30 of the 100 windows done
        assert sweep.poll() is None and "FAIL-SAFE" not in plant_log.read_text()
        ctl.send_signal(signal.SIGKILL)
        ctl.wait(timeout=10)
        out, _ = sweep.communicate(timeout=300)  # the last windows run on the fail-safe damper
    finally:
        _stop([plant, ctl])
        for f in logs:
            f.close()
    text = plant_log.read_text()
    lines = [ln for ln in text.splitlines() if "FAIL-SAFE" in ln]
    assert len(lines) == 1, text[-2000:]  # logged once
    # not early: the plant had no command for longer than the timeout (how soon after it:
    # test_nodes.py checks the watchdog rule on a controlled clock; no wall-clock bound here)
    idle = float(lines[0].split("no damper command for ")[1].split(" s")[0])
    assert idle >= timeout_s, lines[0]
    assert sweep.returncode == 0, out[-2000:]
    _check_bag(bag)
    with BagReader(bag) as rd:
        i_fs = PERIOD_PEAKS_FIELDS.index("failsafe_steps")
        fs = [msg.data[i_fs] for topic, _t, msg in rd.messages() if topic == TOPIC_PERIOD_PEAKS]
    assert len(fs) == 100 and fs[0] == 0 and fs[-1] > 0  # the last windows ran on the fail-safe damper


def test_losing_the_plant_mid_sweep_is_reported_and_keeps_the_finished_rows(tmp_path, ros_context):
    """Issue 15: the sweep says which node was lost.  The controller stopped, the sweep
    warns once and goes on (the plant's fail-safe damper); the plant stopped after two
    frequencies have finished, the sweep says so in one line, exits 1, writes the CSV of
    the finished frequencies and leaves a finalized bag.  (A ``kill -9``'d node is found
    the same way once DDS drops its participant: Fast DDS's 20 s lease.)"""
    import json

    from std_msgs.msg import String

    from saq_plant.model.steady import Transmissibility
    from saq_plant.shared.protocol import TOPIC_SEGMENT

    logs = [open(tmp_path / f"{n}.log", "w") for n in ("plant", "controller")]
    plant = _start([_exe("plant"), "--ros-args", "-p", "failsafe_timeout_s:=0.3"], logs[0])
    ctl = _start([_exe("controller"), "--ros-args", "-p", "law:=type4"], logs[1])
    omegas = [30.0, 40.0] + [8.0 + 0.25 * k for k in range(12)]
    csv = tmp_path / "t.csv"
    sweep = None
    try:
        sweep = subprocess.Popen([_exe("sweep"), "--ros-args", "-p", "omegas:=" + ",".join(map(str, omegas)),
                                  "-p", f"bag_path:={tmp_path / 'bag'}", "-p", f"csv_path:={csv}"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())

        def is_end(m) -> bool:
            return json.loads(m.data)["event"] == "end"

        assert _wait_for_messages(ros_context, TOPIC_SEGMENT, String, 1, is_end) >= 1
        ctl.send_signal(signal.SIGTERM)
        ctl.wait(timeout=30)
        assert _wait_for_messages(ros_context, TOPIC_SEGMENT, String, 1, is_end) >= 1  # goes on
        plant.send_signal(signal.SIGTERM)
        plant.wait(timeout=30)
        out, err = sweep.communicate(timeout=120)
    finally:
        _stop([plant, ctl] + ([sweep] if sweep is not None else []))  # a sweep that hung is stopped too
        for f in logs:
            f.close()
    assert sweep.returncode == 1, err[-2000:]
    assert "Traceback" not in out + err and "[FATAL]" not in err
    assert sum("lost the controller" in ln for ln in err.splitlines()) == 1, err[-2000:]
    assert sum("lost the plant (" in ln for ln in err.splitlines()) == 1, err[-2000:]
    last = err.strip().splitlines()[-1]
    assert last.startswith("sweep: error: lost the plant after "), last
    done = int(last.split(" after ")[1].split()[0])
    tr = Transmissibility.from_csv(csv.read_text())
    assert 2 <= done < len(omegas) and len(tr.status) == done
    assert [round(w, 9) for w in tr.omega_rad_s] == [round(w, 9) for w in omegas[:done]]
    _check_bag(tmp_path / "bag")


def _inet_sockets(pid: int) -> list:
    """Every IPv4/IPv6 socket of ``pid`` (``psutil``: local and remote address)."""
    import psutil

    return psutil.Process(pid).net_connections(kind="inet")


def _maps_fastdds_shm(pid: int) -> bool:
    """Whether ``pid`` has a Fast DDS shared-memory segment (``/dev/shm/fastrtps_*``) mapped."""
    import psutil

    return any("/dev/shm/fastrtps_" in m.path for m in psutil.Process(pid).memory_maps(grouped=True))


def _udp_datagrams_received() -> int:
    """The host's UDP ``InDatagrams`` counter (``/proc/net/snmp``)."""
    lines = [ln.split() for ln in Path("/proc/net/snmp").read_text().splitlines() if ln.startswith("Udp:")]
    return int(lines[1][lines[0].index("InDatagrams")])


@pytest.mark.host_exclusive  # the host's datagram counter: nothing else may run beside it
@pytest.mark.parametrize("choice", ["shm", "udp"])
def test_three_processes_bind_only_loopback_sockets(tmp_path, ros_context, choice):
    """Issue 16, must-show 4: with either shipped profile, while the three processes are
    in lockstep (data flowing between them), every IP socket each of them holds is bound
    to 127.0.0.1 with no remote address off it -- a socket bound to 127.0.0.1 cannot
    send to another host -- and the shared-memory profile maps Fast DDS's segments,
    the UDP-only one none.  Where the data goes: over 10 windows of lockstep (8 rad/s:
    about 7 800 periods, each at least two messages between the processes) the host
    receives fewer UDP datagrams than a tenth of the periods with shared memory
    (discovery only), more than the periods with UDP."""
    from saq_sweep.dds import profile_path

    env = dict(_env(), FASTRTPS_DEFAULT_PROFILES_FILE=str(profile_path(choice)))
    logs = [open(tmp_path / f"{n}.log", "w") for n in ("plant", "controller")]
    start = [[_exe("plant")], [_exe("controller"), "--ros-args", "-p", "law:=type4"]]
    procs = [subprocess.Popen(a, stdout=f, stderr=subprocess.STDOUT, env=env, start_new_session=True)
             for a, f in zip(start, logs)]
    try:
        sweep = subprocess.Popen([_exe("sweep"), "--ros-args", "-p", "omegas:=8,9,10", "-p", "max_periods:=100000",
                                  "-p", "tol:=1e-12", "-p", "block_tol:=1e-12", "-p", f"bag_path:={tmp_path / 'bag'}"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        procs.append(sweep)
        assert _wait_for_windows(ros_context, 5) >= 5  # discovered, matched and in lockstep
        for pr in procs:
            assert pr.poll() is None
            socks = _inet_sockets(pr.pid)
            assert socks  # discovery is UDP in both profiles
            for s in socks:
                assert s.laddr.ip == "127.0.0.1", (pr.args[0], s)
                assert not s.raddr or s.raddr.ip == "127.0.0.1", (pr.args[0], s)
            assert _maps_fastdds_shm(pr.pid) == (choice == "shm"), pr.args[0]
        before = _udp_datagrams_received()
        assert _wait_for_windows(ros_context, 10) >= 10
        datagrams = _udp_datagrams_received() - before
        periods = 10 * round(2 * math.pi / 8.0 / 1e-3)
        if choice == "shm":
            assert datagrams < periods / 10, (datagrams, periods)
        else:
            assert datagrams > periods, (datagrams, periods)
    finally:
        _stop(procs)
        for f in logs:
            f.close()


def test_controller_and_sweep_declare_their_saq_plant_dependency():
    import xml.etree.ElementTree as ET

    for pkg in ("saq_controller", "saq_sweep"):
        root = ET.parse(SRC / pkg / "package.xml").getroot()
        assert "saq_plant" in {e.text for e in root.findall("exec_depend")}, pkg
