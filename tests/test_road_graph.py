"""Roads in the node graph (``saq road --engine graph``): the road node drives the
profile (ISO 8608 / events, ``saq_plant.model.road``) as the plant's base, the bag
records it, the ride is read back from the bag (``saq_sweep.io.road_bag``) into
the ISO 2631-1 metrics of ``saq_sweep.analysis.ride``.

In-process tests compose the three nodes on a fresh Context (``ros_context``); the CLI
tests run ``saq road`` as a subprocess with the DDS environment of ``conftest.py``.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(300)

from saq_controller.laws import LawChoice  # noqa: E402
from saq_plant.model.params import preset  # noqa: E402
from saq_plant.model.road import RoadError, graph_grid, parse_road, ride  # noqa: E402
from saq_sweep.analysis.ride import METRICS_HEADER, passive_closed_form, ride_metrics  # noqa: E402
from saq_sweep.nodes.road_drive import RoadDriveConfig  # noqa: E402

P = preset("chalasani")


def _graph_ride(ctx, tmp_path, law_name, road, speed, length, seed=1):
    from saq_sweep.nodes.graph import run_road_graph
    from saq_sweep.io.road_bag import read_road_bag

    drive = RoadDriveConfig.from_values({"road": road, "speed_m_s": speed, "length_m": length, "seed": seed,
                                         "control_period_s": 0.001})
    bag = tmp_path / f"bag_{law_name}"
    run = run_road_graph(P, LawChoice.of(law_name), drive, bag_dir=bag, context=ctx, timeout_s=240)
    assert run.failsafe_entries == 0
    rb = read_road_bag(bag)
    profile = drive.profile()
    np.testing.assert_array_equal(rb.profile_m, profile.z_m)  # the bag holds the road that was sent
    return rb.history, profile


def test_graph_grid_is_a_whole_number_of_control_periods():
    assert graph_grid(20.0, 1e-3) == (pytest.approx(0.02), 1)
    assert graph_grid(10.0, 1e-3) == (pytest.approx(0.02), 2)  # largest multiple of V dt <= 0.025 m
    assert graph_grid(40.0, 1e-3) == (pytest.approx(0.04), 1)  # at least one period
    assert graph_grid(20.0, 1e-3, 0.04) == (0.04, 2)
    with pytest.raises(RoadError, match=r"^dx: .*1\.25 control periods"):
        graph_grid(20.0, 1e-3, 0.025)


def test_passive_graph_on_a_class_c_road_is_the_ideal_ride_and_the_closed_form(ros_context, tmp_path):
    """ISO 8608 class C, 20 m/s: the graph's passive ride equals the ideal engine's on
    the same profile (the plant integrates the same ramp base with the same propagator:
    observed bit-identical), and its RMS x1'', a_w (ISO 2631-1 Wk), suspension and tire
    deflection agree with sqrt(integral |H|^2 G df): RMS suspension deflection within
    1 %, the others within 0.3 % (400 m, seed 1: observed 2.4e-3 suspension, 5.8e-4
    x1'', 5.4e-5 a_w, 1.3e-4 tire; on 2 km by hand: <= 2.7e-4, README)."""
    h, profile = _graph_ride(ros_context, tmp_path, "passive", "iso8608:C", 20.0, 400.0)
    law = LawChoice.of("passive").build(P)
    ideal = ride(P, law, profile, 20.0)
    for name in ("x1_m", "x2_m", "x3_m", "x1dot_m_s", "x2dot_m_s", "x1ddot_m_s2", "fd_N"):
        ours, theirs = getattr(h, name), getattr(ideal, name)
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs)), name
    m = ride_metrics(h, P)
    cf = passive_closed_form(P, law.c_Ns_m, profile, 20.0)
    assert m.rms_acc_m_s2 == pytest.approx(cf.rms_acc_m_s2, rel=3e-3)
    assert m.rms_acc_wk_m_s2 == pytest.approx(cf.rms_acc_wk_m_s2, rel=3e-3)
    assert m.rms_susp_m == pytest.approx(cf.rms_susp_m, rel=1e-2)
    assert m.rms_tire_force_N / P.k2_N_m == pytest.approx(cf.rms_tire_m, rel=3e-3)


def test_type4_graph_agrees_with_the_ideal_engine_on_a_road(ros_context, tmp_path):
    """Type 4 (zeta_on 0.707 / zeta_off 0.05) on class D at 10 m/s (two control periods
    per profile sample): the sampled controller with predicted switch timing against
    the exact engine.  Bar: 0.2 % on every RMS metric and the maxima (observed here:
    <= 2.8e-4, RMS suspension deflection; on class C, 20 m/s, 200 m: <= 3e-5 RMS, 8e-5
    maxima)."""
    h, profile = _graph_ride(ros_context, tmp_path, "type4", "iso8608:D", 10.0, 100.0, seed=3)
    ideal = ride(P, LawChoice.of("type4").build(P), profile, 10.0)
    assert h.n_events > 20  # it switched
    mg, mi = ride_metrics(h, P).as_dict(), ride_metrics(ideal, P).as_dict()
    for key in ("rms_acc_m_s2", "rms_acc_wk_m_s2", "vdv_m_s1_75", "mtvv_m_s2", "rms_susp_m", "max_susp_m",
                "rms_tire_force_N"):
        assert mg[key] == pytest.approx(mi[key], rel=2e-3), key


def test_hybrid_graph_agrees_with_the_ideal_engine_on_a_road(ros_context, tmp_path):
    """The hybrid's force pairs (both parts at once, one per side of vr = 0) on class C at
    20 m/s, 100 m: bar 1 % on the RMS metrics (observed <= 3.1e-3, RMS x1'': the held
    forces; type 1 is 0.3 % off on x1'' for the same reason)."""
    h, profile = _graph_ride(ros_context, tmp_path, "hybrid", "iso8608:C", 20.0, 100.0, seed=2)
    ideal = ride(P, LawChoice.of("hybrid").build(P), profile, 20.0)
    mg, mi = ride_metrics(h, P).as_dict(), ride_metrics(ideal, P).as_dict()
    for key in ("rms_acc_m_s2", "rms_acc_wk_m_s2", "rms_susp_m", "max_susp_m", "rms_tire_force_N"):
        assert mg[key] == pytest.approx(mi[key], rel=1e-2), (key, mg[key], mi[key])


def _saq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", "road", *args], capture_output=True, text=True,
                          timeout=240)


def test_saq_road_graph_writes_the_ideal_engines_files_and_the_bag(tmp_path):
    out = tmp_path / "g"
    proc = _saq("--engine", "graph", "--law", "type1", "--road", "bump:0.05:2", "--speed", "10", "--length", "20",
                "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    lines = (out / "metrics.csv").read_text().splitlines()
    assert lines[0] == METRICS_HEADER and len(lines) == 2 and lines[1].startswith("type1,bump:0.05:2,")
    assert lines[1].endswith(",ok")
    hist = np.loadtxt(out / "time_history.csv", delimiter=",", skiprows=1)
    assert hist.shape == (1001, 11) and hist[-1, 0] == pytest.approx(2.0)
    assert hist[:, 3].max() == pytest.approx(0.05)  # x3 is the bump
    record = yaml.safe_load((out / "run.yaml").read_text())
    assert record["engine"] == "graph" and record["road"]["dx_m"] == pytest.approx(0.02)
    graph = record["runs"][0]["graph"]
    assert graph["bag"] == "bags/type1" and graph["periods_per_sample"] == 2 and graph["failsafe_entries"] == 0
    assert (out / "bags" / "type1" / "metadata.yaml").is_file()
    assert (out / "time_history.png").stat().st_size > 10_000


@pytest.mark.parametrize("args, needle", [
    (["--law", "passive", "--road", "iso8608:C", "--speed", "20", "--length", "50", "--dx", "0.025"],
     "saq road: error: --dx: 0.025 m at 20 m/s is 1.25 control periods"),
    (["--law", "passive", "--also", "nosuchlaw", "--road", "iso8608:C", "--speed", "20", "--length", "50"],
     "saq road: error: --also: unknown law 'nosuchlaw'"),
    (["--law", "passive", "--road", "bump:0.05:80", "--speed", "20", "--length", "50"], "longer than the road"),
    (["--law", "passive", "--road", "iso8608:C", "--speed", "20", "--length", "50", "--control-rate", "0"],
     "--control-rate"),
])
def test_saq_road_graph_bad_input_is_one_line(tmp_path, args, needle):
    out = tmp_path / "bad"
    proc = _saq("--engine", "graph", *args, "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr, proc.stderr
    assert not out.exists()


def test_road_node_refuses_a_bad_parameter_in_one_line():
    """The node's configuration names the parameter (``run_node`` prints it as one line)."""
    with pytest.raises(ValueError, match=r"^dx_m: "):
        RoadDriveConfig.from_values({"speed_m_s": 20.0, "dx_m": 0.025, "control_period_s": 0.001})
    with pytest.raises(ValueError, match=r"^road: "):
        RoadDriveConfig.from_values({"road": "wave:1"})
    assert parse_road("iso8608:c").road_class == "C"


def test_road_node_in_three_processes_rides_the_same_road(tmp_path):
    """``plant``, ``controller`` and ``road`` as three processes: the plant steps at rest
    in lockstep until the road node is there, so the road starts on a running plant
    (the start translates the car, the state at the first sample is re-sent); the passive
    ride read from the bag is the ideal engine's."""
    import os
    import signal

    from saq_sweep.io.road_bag import read_road_bag

    bindir = os.path.dirname(sys.executable)
    logs = {name: open(tmp_path / f"{name}.log", "w") for name in ("plant", "controller")}
    others = {"plant": subprocess.Popen([os.path.join(bindir, "plant"), "--ros-args", "-p", "publish_every:=1"],
                                        stdout=logs["plant"], stderr=subprocess.STDOUT),
              "controller": subprocess.Popen([os.path.join(bindir, "controller"), "--ros-args", "-p", "law:=passive"],
                                             stdout=logs["controller"], stderr=subprocess.STDOUT)}
    hung = []
    try:
        road = subprocess.run([os.path.join(bindir, "road"), "--ros-args", "-p", "road:=iso8608:C", "-p",
                               "speed_m_s:=20", "-p", "length_m:=40", "-p", "seed:=2", "-p",
                               f"bag_path:={tmp_path / 'road'}"], capture_output=True, text=True, timeout=120)
    finally:
        for p in others.values():
            p.send_signal(signal.SIGINT)
        for name, p in others.items():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.send_signal(signal.SIGUSR1)  # its threads' stacks to its log (saq_plant.shared.ros_support.run_node)
                try:
                    p.wait(timeout=2)  # (it goes on after the dump: the wait only gives it time)
                except subprocess.TimeoutExpired:
                    pass
                p.kill()
                p.wait(timeout=30)
                hung.append(name)
        for f in logs.values():
            f.close()
    assert not hung, {n: (tmp_path / f"{n}.log").read_text()[-6000:] for n in hung}  # did not stop on SIGINT
    assert road.returncode == 0, road.stderr
    rb = read_road_bag(tmp_path / "road")  # checks the recorded x3 against the profile
    drive = RoadDriveConfig.from_values({"road": "iso8608:C", "speed_m_s": 20.0, "length_m": 40.0, "seed": 2})
    ideal = ride(P, LawChoice.of("passive").build(P), drive.profile(), 20.0)
    for name in ("x1_m", "x2_m", "x1dot_m_s", "x1ddot_m_s2", "fd_N"):
        ours, theirs = getattr(rb.history, name), getattr(ideal, name)
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs)), name
