"""saq_plant.shared.ros_support.declare_and_read: what users type, one clear line when it is wrong."""

from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

TABLE = {
    "zeta": (float, -1.0, "damping ratio; -1 = default", (-1.0, 100.0)),
    "count": (int, 5, "a count", (1, 1000000)),
    "name": (str, "x", "a name", None),
}


def _declare(ctx, **overrides):
    import rclpy
    from rclpy.parameter import Parameter
    from saq_plant.shared.ros_support import declare_and_read

    node = rclpy.create_node("params_probe", context=ctx,
                             parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    try:
        return declare_and_read(node, TABLE), node.describe_parameter("zeta")
    finally:
        node.destroy_node()


def test_an_integer_for_a_double_parameter_is_a_float(ros_context):
    values, desc = _declare(ros_context, zeta=1, count=7)
    assert values == {"zeta": 1.0, "count": 7, "name": "x"} and type(values["zeta"]) is float
    assert desc.read_only and desc.description == TABLE["zeta"][2]
    assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) == (-1.0, 100.0)
    assert _declare(ros_context)[0] == {"zeta": -1.0, "count": 5, "name": "x"}


def test_integer_overrides_reach_the_nodes(ros_context):
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.node import PlantNode

    plant = PlantNode(context=ros_context, parameter_overrides=[Parameter("capacity", value=1)])
    ctl = ControllerNode(context=ros_context, parameter_overrides=[Parameter("law", value="type1"),
                                                                   Parameter("zeta", value=1)])
    ctl_f = ControllerNode(context=ros_context, node_name="saq_controller_f",
                           parameter_overrides=[Parameter("law", value="type1"), Parameter("zeta", value=1.0)])
    try:
        assert plant.config.capacity == 1.0
        assert ctl.config.law.gains() == ctl_f.config.law.gains()
    finally:
        for node in (plant, ctl, ctl_f):
            node.destroy_node()


def test_every_node_names_the_overrides_it_did_not_declare(ros_context, tmp_path):
    """Issue 30: rclpy ignores an override a node does not declare, so ``-p omega_list:=8,20``
    (for ``omegas``) or ``-p zeta_on:=0.5`` on a type 1 controller would leave the node on
    its defaults without a word.  Every node names them (``undeclared_overrides``, and one
    warning line); the names it declares it does not."""
    from rclpy.parameter import Parameter
    from saq_controller.node import ControllerNode
    from saq_plant.node import PlantNode
    from saq_sweep.nodes.road import RoadNode
    from saq_sweep.nodes.sweep import SweepNode

    def built(cls, name, **given):
        return cls(context=ros_context, node_name=name, parameter_overrides=[Parameter(k, value=v) for k, v in given.items()])

    nodes = []
    try:
        nodes.append(built(PlantNode, "p", capacity=1.0, capcity=0.5))
        nodes.append(built(ControllerNode, "c", law="type1", zeta=0.5, zeta_on=0.5))
        nodes.append(built(SweepNode, "s", omegas="8,20", omega_list="8,20"))
        nodes.append(built(RoadNode, "r", road="iso8608:C", roads="iso8608:C"))
        assert [n.undeclared_overrides for n in nodes] == [("capcity",), ("zeta_on",), ("omega_list",), ("roads",)]
    finally:
        for node in nodes:
            node.destroy_node()


@pytest.mark.parametrize("name, value, message", [
    ("zeta", -3.0, "zeta: must be in [-1, 100] (got -3.0)"),      # refused by rclpy's range
    ("zeta", -3, "zeta: must be in [-1, 100] (got -3.0)"),        # an integer, checked here
    ("zeta", "soft", "zeta: expected a number (got 'soft')"),
    ("zeta", True, "zeta: expected a number (got True)"),
    ("count", 0, "count: must be in [1, 1000000] (got 0)"),
    ("count", 2.5, "count: expected an integer (got 2.5)"),
    ("name", 3, "name: expected a string (got 3)"),
])
def test_a_wrong_value_is_one_line_naming_the_parameter_once(ros_context, name, value, message):
    from saq_plant.model.params import ParameterError

    with pytest.raises(ParameterError) as info:
        _declare(ros_context, **{name: value})
    assert str(info.value) == message
    assert str(info.value).count(name) == 1


def test_cli_prints_the_bad_parameter_once(tmp_path):
    import os
    import subprocess
    import sys

    exe = os.path.join(os.path.dirname(sys.executable), "controller")
    if not os.path.exists(exe):
        pytest.skip("console scripts not installed")
    for args, line in ((["zeta:=-3.0"], "controller: error: zeta: must be in [0, 100] (got -3.0)"),
                       # zeta:=1 parses as an integer: accepted, the next problem is the law
                       (["zeta:=1", "law:=type9"], "controller: error: law: unknown law 'type9'")):
        r = subprocess.run([exe, "--ros-args", *(a for arg in args for a in ("-p", arg))],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith(line), r.stderr


WEDGED_TEARDOWN = """
import time
import rclpy.node
from saq_plant.shared import ros_support

class Wedged(rclpy.node.Node):
    def __init__(self):
        super().__init__("wedged_teardown")

    def close_bag(self):
        print("bag closed", flush=True)

    def destroy_node(self):
        time.sleep(60)  # work simulation: a DDS teardown that does not return

ros_support.SHUTDOWN_LIMIT_S = 1.0
raise SystemExit(ros_support.run_node(Wedged, [], "wedged", work=lambda node: 0))
"""


def test_a_wedged_dds_teardown_ends_the_process_after_the_bag_is_closed():
    """``run_node``: a node whose teardown does not return (the Fast DDS participant
    deadlock seen once on CI) exits with status 1 and its stacks once
    ``SHUTDOWN_LIMIT_S`` has passed -- after its bag was closed, not instead of it."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", WEDGED_TEARDOWN], capture_output=True, text=True, timeout=50)
    assert r.returncode == 1, (r.returncode, r.stderr[-2000:])
    assert r.stdout == "bag closed\n"
    assert "Timeout" in r.stderr and "destroy_node" in r.stderr, r.stderr[-2000:]
