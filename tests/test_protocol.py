"""saq_plant.shared.protocol: the one home of topic names, layouts, mode codes and the command codec."""

from __future__ import annotations

import subprocess
import sys

import pytest

from saq_plant.shared import protocol as proto
from saq_plant.shared.protocol import DamperMode, decode_damper_cmd, encode_damper_cmd


def test_protocol_imports_no_ros_rosbags_or_numpy():
    code = ("import sys, saq_plant.shared.protocol; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosbags', 'numpy')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_mode_codes_are_the_readme_table():
    # README "Topics and message encoding": 0 off/soft, 1 on/firm, 2 normal, 3 force, -1 fail-safe
    assert (DamperMode.OFF, DamperMode.SOFT, DamperMode.ON, DamperMode.FIRM) == (0, 0, 1, 1)
    assert (DamperMode.NORMAL, DamperMode.PASSIVE, DamperMode.FORCE, DamperMode.FAIL_SAFE) == (2, 2, 3, -1)
    assert DamperMode.FAILSAFE is DamperMode.FAIL_SAFE
    assert dict(proto.SETTING_OF_MODE) == {0: "soft", 1: "firm", 2: "normal"}
    assert {m: s for s, m in proto.MODE_OF_SETTING.items()} == dict(proto.SETTING_OF_MODE)
    from saq_sweep.thesis.rigbag import MODE_CODES

    assert dict(MODE_CODES) == dict(proto.MODE_OF_SETTING)  # the rig bags use the same codes


def test_labels_and_names_have_one_home():
    from saq_sweep.io import encoding as enc

    assert enc.TOPICS is proto.TOPICS and enc.DamperMode is DamperMode
    assert enc.MEASUREMENT_NAMES == proto.MEASUREMENT_CHANNELS[:3]
    assert enc.DAMPER_CMD_LABEL == proto.DAMPER_CMD_LABELS[4] == "mode,coefficient_Ns_m,force_N,seq"
    assert proto.DAMPER_CMD_LABELS[7].startswith(proto.DAMPER_CMD_LABELS[4] + ",")
    assert all(len(fields) == n for n, fields in proto.DAMPER_CMD_FIELDS.items())
    assert len(proto.PERIOD_PEAKS_FIELDS) == 11 and len(proto.EXCITATION_FIELDS) == 5
    assert proto.ROAD_EXCITATION_FIELDS[:4] == proto.EXCITATION_FIELDS[:4]
    assert dict(proto.GRAPH_TOPICS) == {**proto.TOPICS, proto.TOPIC_PERIOD_PEAKS: proto.FLOAT64_ARRAY}
    with pytest.raises(TypeError):
        proto.TOPICS["/x"] = "y"  # type: ignore[index]


def test_docs_topic_table_lists_every_topic(repo_root):
    """The ROS interface page's topic table is generated from this module at build time
    (docs/hooks/generate.py): every topic with its type, and the page carries the marker."""
    import importlib.util

    assert "<!-- generated: ros-topics -->" in (repo_root / "docs" / "ros-interface.md").read_text(encoding="utf-8")
    spec = importlib.util.spec_from_file_location("saq_docs_hooks", repo_root / "docs" / "hooks" / "generate.py")
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    table = hooks.ros_topics()
    for topic, msgtype in proto.GRAPH_TOPICS.items():
        assert topic in table and msgtype in table, topic


def test_command_codec_round_trip():
    four = encode_damper_cmd(DamperMode.FIRM, 1500.0, 0.0, 2_000_000)
    assert four == [1.0, 1500.0, 0.0, 2_000_000.0]
    assert decode_damper_cmd(four) == (1, 1500.0, 0.0, 2_000_000.0, proto.NO_SWITCH, 0, 0.0, 0.0)
    assert not decode_damper_cmd(four).switches
    seven = encode_damper_cmd(DamperMode.OFF, 100.0, 0.0, 5.0, switch=(2.5e-4, DamperMode.ON, 3000.0))
    assert len(seven) == 7
    cmd = decode_damper_cmd(seven)
    assert cmd.switches and cmd.switch_after_s == 2.5e-4
    assert cmd.after_switch() == (1, 3000.0, 0.0, 5.0, proto.NO_SWITCH, 0, 0.0, 0.0)
    force = decode_damper_cmd(
        encode_damper_cmd(DamperMode.FORCE, 0.0, 12.0, 5.0, switch=(1e-4, DamperMode.FORCE, -7.0)))
    assert force.after_switch().force_N == -7.0 and force.after_switch().mode == DamperMode.FORCE
    # a 7-value command without a switch in the period: the next_* fields are not read
    none = decode_damper_cmd([2.0, 10.0, 0.0, 1.0, -1.0, float("nan"), float("nan")])
    assert not none.switches and none.next_mode == 0
    with pytest.raises(ValueError, match="at least 4"):
        decode_damper_cmd([1.0, 2.0, 3.0])
    # the force pair: 5 values, the force while vr < 0 last
    pair = encode_damper_cmd(DamperMode.FORCE_PAIR, 0.0, 30.0, 6.0, force_below=-20.0)
    assert pair == [5.0, 0.0, 30.0, 6.0, -20.0] and proto.DAMPER_CMD_LABELS[5].endswith(",force_below_N")
    got = decode_damper_cmd(pair)
    assert (got.mode, got.force_N, got.force_below_N, got.switches) == (DamperMode.FORCE_PAIR, 30.0, -20.0, False)
    with pytest.raises(ValueError, match="no switch"):
        encode_damper_cmd(DamperMode.FORCE_PAIR, 0.0, 1.0, 0.0, switch=(1e-4, 3, 1.0), force_below=-1.0)


def test_the_plant_decodes_a_force_pair_into_a_dissipating_valve():
    """Each side is clipped to dissipate (F+ >= 0 >= F-), and the valve gives F+ while
    vr > 0, F- while vr < 0, and holds vr = 0 in between (a lock-up of the engine)."""
    import numpy as np

    from saq_plant.core import CommandDecoder
    from saq_plant.model.engine import U, U2, V1, V2
    from saq_plant.model.params import preset
    from saq_plant.model.stepper import DamperCommand, PlantStepper

    dec = CommandDecoder("viscous", DamperCommand("viscous", 100.0))
    cmd, switch = dec([5.0, 0.0, -3.0, 1.0, 4.0])  # wrong signs: nothing can be delivered
    assert switch is None and (cmd.kind, cmd.force_N, cmd.force_below_N) == ("force-pair", 0.0, 0.0)
    with pytest.raises(ValueError, match="only dissipates"):
        DamperCommand("force-pair", force_N=-1.0)
    st = PlantStepper(preset("chalasani"), 1e-3)
    st.set_excitation(10.0, 0.01)
    for vr, want in ((0.2, 40.0), (-0.2, -25.0)):
        y = PlantStepper.initial_state()
        y[V1] = vr  # x1' - x2' = vr
        key, system, _, y_in, signs = st.start(y, DamperCommand("force-pair", force_N=40.0, force_below_N=-25.0))
        assert (y_in[U], y_in[U2]) == (40.0, -25.0)
        assert float(system.mode(signs).forces[0] @ y_in) == want
    y = PlantStepper.initial_state()  # vr = 0 with the base at rest at t = 0: locked while F holds it
    st.forget_signs()
    out = st.step(y, DamperCommand("force-pair", force_N=40.0, force_below_N=-25.0))
    assert out.locked and -25.0 <= out.damper_force_N <= 40.0
    assert abs(out.y[V1] - out.y[V2]) < 1e-12


def test_controller_commands_decode_to_the_plant_settings():
    """The controller encodes Table A.4 stages with the mode codes the plant decodes."""
    from saq_controller.node import ControllerConfig, ControllerCore
    from saq_plant.core import CommandDecoder
    from saq_plant.model.stepper import DamperCommand

    cfg = ControllerConfig.from_values({"law": "type4", "damper": "firm", "switch_timing": "sampled"})
    core = ControllerCore(cfg)
    decode = CommandDecoder("table_a4", DamperCommand("setting", setting="normal"))
    on = core.command(0, 0.01, -0.1, 0.0, 0.0)  # Phi = -z vr > 0: on (firm), Eq. 2.12
    off = core.command(1_000_000, 0.01, 0.1, 0.0, 0.0)  # Phi < 0: off (soft)
    assert len(on) == len(off) == 4
    assert decode(on) == (DamperCommand("setting", setting="firm"), None)
    assert decode(off) == (DamperCommand("setting", setting="soft"), None)


def test_excitation_from_rest_field():
    """Issue 14: the fifth ``/saq/excitation`` value says whether a new segment starts
    from rest; a 4-value message (older bags and senders) keeps the state, and the
    harmonic form is never read as a road window."""
    rest = proto.encode_excitation(8.0, 0.01, 3, 0.0, from_rest=True)
    kept = proto.encode_excitation(8.0, 0.01, 3, 0.0, from_rest=False)
    assert len(rest) == len(proto.EXCITATION_FIELDS) and rest[:4] == kept[:4] == [8.0, 0.01, 3.0, 0.0]
    assert proto.excitation_from_rest(rest) and not proto.excitation_from_rest(kept)
    assert not proto.excitation_from_rest(rest[:4])
    assert proto.decode_road_excitation(rest) is None and proto.decode_road_excitation(kept) is None
