"""The law registry (saq_controller.laws) and what is generated from it: ``saq laws``,
the CLI's gain flags, the controller's ROS parameters, and the graph's parameter
overrides (a node's declared parameters are the values it uses)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from dataclasses import fields
from pathlib import Path

import pytest

from saq_controller.laws import LAWS, Law, LawChoice, LawError, gain_table, make_law, table_dampers
from saq_plant.model.params import preset
from saq_plant.model.signals import SIGNALS

P = preset("chalasani")


def saq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=120)


# ----------------------------------------------------------------------------- declarations


@pytest.mark.parametrize("name", list(LAWS))
def test_each_law_declares_what_it_reads(name):
    """Name, title and reference set; signals from the signal table; every factor of Phi
    and every signal a force reads is declared; gains map onto dataclass fields and
    their defaults lie in their ranges."""
    cls = LAWS[name]
    assert issubclass(cls, Law) and cls.name == name and cls.title and cls.reference
    assert set(cls.signals) <= set(SIGNALS), cls.signals
    law = cls.build(omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg, car=P)
    for f in cls.factors:  # each factor is a signal or a combination of the law's signals
        assert set(law.factor_terms(f)) <= set(cls.signals), (f, law.factor_terms(f))
    for on in (True, False):
        spec = law.force_spec(on)
        assert set(spec.linear) <= set(cls.signals), (on, spec.linear)
        if spec.damper is not None:
            assert "vr" in cls.signals
    names = {f.name for f in fields(cls)}
    for g in cls.gain_schema:
        assert g.field in names and g.low <= g.default <= g.high
        assert g.flag == "--" + g.name.replace("_", "-")
    assert set(cls.table_a4) <= names


@pytest.mark.parametrize("name", list(LAWS))
def test_default_gains_become_si_by_the_thesis_scaling(name):
    """c = 2 zeta w1 m1 (Eqs. 2.9-2.12), alpha K1 with K1 = w1^2 m1 (Eq. 2.11)."""
    cls = LAWS[name]
    si = cls.build(omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg, car=P).gains()
    for g in cls.gain_schema:
        expected = {"damping": 2.0 * g.default * P.omega1_rad_s * P.m1_kg, "stiffness": g.default * P.k1_N_m,
                    "as_is": g.default}[g.scale]
        assert si[g.field] == pytest.approx(expected, rel=1e-14), g.name


def test_bad_gains_name_the_gain():
    with pytest.raises(LawError, match=r"^zeta: must be >= 0"):
        make_law("type1", {"zeta": -0.1}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    with pytest.raises(LawError, match=r"^zeta_on: must be a finite number"):
        make_law("type4", {"zeta_on": math.nan}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    with pytest.raises(LawError, match=r"^alpha: not a gain of law type1 \(its gains: zeta\)"):
        LawChoice.of("type1", {"alpha": 1.0})
    with pytest.raises(LawError, match=r"^law: unknown law 'type9'"):
        LawChoice.of("type9")
    with pytest.raises(LawError, match=r"^damper: damper models apply to passive and type4, not type1"):
        table_dampers("type1", "firm")


def test_table_a4_dampers_follow_each_laws_declaration():
    """passive takes the chosen setting; type 4 is firm on / soft off whatever is chosen."""
    passive = LawChoice.of("passive", damper="soft", capacity=0.5).build(P)
    assert passive.damper.label == "soft@0.5"
    t4 = LawChoice.of("type4", damper="normal").build(P)
    assert (t4.damper_on.label, t4.damper_off.label) == ("firm", "soft")


def test_law_choice_round_trips_through_its_ros_parameters():
    from saq_controller.node import ControllerConfig

    choice = LawChoice.of("type2star", {"zeta": 0.5})
    values = choice.ros_parameters()
    assert values["zeta"] == 0.5 and values["zeta0"] == LAWS["type2star"].gain("zeta0").default
    cfg = ControllerConfig.from_values(values)
    assert cfg.law == choice.build(P)


# ----------------------------------------------------------------------------- saq laws


def test_saq_laws_lists_every_law_with_gains_defaults_and_units():
    r = saq("laws")
    assert r.returncode == 0, r.stderr
    for name, cls in LAWS.items():
        assert any(line.startswith(name + " ") for line in r.stdout.splitlines()), name
        assert cls.reference in r.stdout
        for g in cls.gain_schema:
            assert f"{g.flag}" in r.stdout and f"= {g.default:g}" in r.stdout and g.si_unit in r.stdout


def test_saq_laws_json_is_the_registry():
    r = saq("laws", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert [d["name"] for d in data] == list(LAWS)
    for d in data:
        cls = LAWS[d["name"]]
        assert [(g["name"], g["default"], g["unit"], tuple(g["range"])) for g in d["gains"]] == \
            [(g.name, g.default, g.unit, (g.low, g.high)) for g in cls.gain_schema]
        assert d["condition"] == {"factors": list(cls.factors), "sign": cls.phi_sign}
        assert d["dissipative"] is (cls.kind.name != "active")


def test_sweep_flags_are_generated_from_the_registry():
    r = saq("sweep", "--help")
    assert r.returncode == 0
    for name, users in gain_table().items():
        assert users[0][1].flag in r.stdout, name
    bad = saq("sweep", "--law", "type1", "--alpha", "2", "--omega", "5:6:2", "--out", "/nonexistent/x")
    assert bad.returncode == 2
    lines = [ln for ln in bad.stderr.splitlines() if ln.strip()]
    assert lines == ["saq sweep: error: alpha: not a gain of law type1 (its gains: zeta)"]


# ----------------------------------------------------------------------------- ROS parameters


@pytest.mark.timeout(120)
def test_controller_declares_the_laws_gains_with_registry_defaults_and_ranges(ros_context):
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode

    node = ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="type4")])
    try:
        for g in LAWS["type4"].gain_schema:
            assert node.get_parameter(g.name).value == g.default
            d = node.describe_parameter(g.name)
            rng = d.floating_point_range[0]
            assert (rng.from_value, rng.to_value) == (g.low, g.high) and g.symbol in d.description
        assert not node.has_parameter("zeta") and not node.has_parameter("alpha")  # not type 4's gains
    finally:
        node.destroy_node()


@pytest.mark.timeout(180)
def test_one_process_graph_nodes_declare_the_values_in_use(ros_context, tmp_path):
    """Issue: "in the one-process graph, ros2 param get tells lies".  Every parameter the
    graph hands a node is declared with that value, the node's configuration is built
    from it, and a parameter client (as ``ros2 param get`` is) reads the same over the
    node's parameter service."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter_client import AsyncParameterClient
    from saq_sweep.nodes.graph import GraphOptions, build_graph, graph_parameters

    rig = preset("rig").with_friction(8.6)
    choice = LawChoice.of("type4", {"zeta_on": 0.5, "zeta_off": 0.1})
    values = graph_parameters(rig, choice, [6.0, 9.0], 0.005, GraphOptions(control_rate_hz=500.0), tmp_path / "bag")
    sweep, plant, ctl = build_graph(ros_context, values)
    probe = None
    try:
        for node, key in ((sweep, "sweep"), (plant, "plant"), (ctl, "controller")):
            assert node.undeclared_overrides == (), (key, node.undeclared_overrides)  # nothing handed over unused
            for name, value in values[key].items():
                got = node.get_parameter(name).value
                got = list(got) if isinstance(value, list) else got
                assert got == value, (key, name, got, value)
        # the configurations are the values: nothing is handed over behind the parameters
        assert plant.config.params == rig and plant.config.switch_time_s == 0.18  # rig hardware, §4.2
        assert plant.config.control_period_s == 1.0 / 500.0
        assert ctl.config.law == choice.build(rig)
        assert (ctl.config.switch_timing, ctl.config.v1_source) == ("sampled", "accelerometer")  # rig hardware
        assert sweep.config.omegas == (6.0, 9.0) and sweep.config.block_spread == 1.0
        probe = rclpy.create_node("param_probe", context=ros_context)
        client = AsyncParameterClient(probe, "saq_controller")
        ex = EventsExecutor(context=ros_context)
        ex.add_node(probe)
        ex.add_node(ctl)  # serves its parameters (plant and sweep stay idle: nothing runs)
        deadline = time.monotonic() + 60.0
        while not client.services_are_ready() and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        future = client.get_parameters(["law", "zeta_on", "zeta_off", "switch_timing"])
        ex.spin_until_future_complete(future, timeout_sec=60.0)
        got = [v.string_value or v.double_value for v in future.result().values]
        assert got == ["type4", 0.5, 0.1, "sampled"]
        ex.shutdown(timeout_sec=1.0)
    finally:
        if probe is not None:
            probe.destroy_node()
        for n in (ctl, plant, sweep):
            n.destroy_node()


def test_controller_signals_and_rates_agree_with_the_signal_table():
    """The controller's signals from one sample (z, vr, x1'' measured; x1' the plant's
    state) and their first-order rates are the signal table's forms at that state."""
    from saq_controller.node import ControllerConfig, ControllerCore

    core = ControllerCore(ControllerConfig.from_values({"law": "type1", "v1_source": "state"}))
    x1, v1, x2, v2, a1, a2, x3, v3 = 0.012, -0.31, 0.004, 0.27, 3.1, -45.0, -0.003, 0.21
    zt_before = (x2 - v2 * 1e-3) - (x3 - v3 * 1e-3)  # tire deflection a period earlier
    core.signals(0, x1 - x2, (v1 - a1 * 1e-3) - (v2 - a2 * 1e-3), a1, v1 - a1 * 1e-3, zt_before)
    sig = core.signals(1_000_000, x1 - x2, v1 - v2, a1, v1, x2 - x3)
    rates = core.signal_rates(sig)
    for name, s in SIGNALS.items():
        assert sig[name] == pytest.approx(s.value(x1, v1, x2, v2, x3), rel=1e-12, abs=1e-15), name
        assert rates[name] == pytest.approx(s.rate(v1, a1, v2, a2, v3), rel=1e-9), name


def test_condition_function_units_follow_the_signal_table():
    """Phi's unit (the figures' axis label) from its factors: Table 2.1's x1'(x1' - x2')
    is in m²/s², (x1 - x2)(x1' - x2') in m²/s."""
    from saq_plant.model.signals import product_unit

    assert product_unit(LAWS["type1"].factors) == "m²/s²"
    assert product_unit(LAWS["type4"].factors) == "m²/s"
    assert product_unit(("vr",)) == "m/s" and product_unit(()) == "1"


def test_validate_takes_the_same_generated_law_options(tmp_path):
    """``saq validate`` builds its law options from the registry too: a gain the law does
    not have is one error line, before any bag is read or anything written."""
    bag = Path(__file__).resolve().parents[1] / "bags" / "rig_synthetic" / "synthetic_passive_firm"
    r = saq("validate", str(bag), "--law", "type1", "--alpha", "2",
            "--out", str(tmp_path / "v"))
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and lines == ["saq validate: error: alpha: not a gain of law type1 (its gains: zeta)"]
    assert not (tmp_path / "v").exists()
