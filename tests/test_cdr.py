"""saq_plant.shared.cdr: packed lockstep messages decode like rclpy's own serialization.

Bytes are compared through decoding and length: CDR alignment padding is unspecified
(Fast CDR leaves it uninitialised), so two serializations of one message may differ there.
"""

from __future__ import annotations

import random

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from saq_plant.shared.cdr import FixedLayout, LayoutError, read_float64_array, read_joint_state_position

RNG = random.Random(20261214)


def _stamp_ns() -> int:
    return RNG.randrange(0, 2**31) * 1_000_000_000 + RNG.randrange(0, 1_000_000_000)


def _floats(n: int) -> list[float]:
    return [RNG.uniform(-1e3, 1e3) * 10.0 ** RNG.randint(-12, 6) for _ in range(n)]


def _set_stamp(t, ns: int) -> None:
    t.sec, t.nanosec = divmod(ns, 1_000_000_000)


def _same(raw: bytes, ref) -> None:
    assert len(raw) == len(serialize_message(ref))
    assert deserialize_message(raw, type(ref)) == ref


def test_joint_state_pack_equals_serialize_message():
    names = ["z_susp", "z_tire", "vr", "x1ddot"]
    proto = JointState(name=names, position=[0.0] * 4, velocity=[0.0] * 4, effort=[0.0] * 4)
    lay = FixedLayout(proto, ("header.stamp", "position", "effort"))
    for _ in range(200):
        ns, pos, eff = _stamp_ns(), _floats(4), _floats(4)
        ref = JointState(name=names, position=pos, velocity=[0.0] * 4, effort=eff)
        _set_stamp(ref.header.stamp, ns)
        raw = lay.pack(ns, pos, eff)
        _same(raw, ref)
        assert read_joint_state_position(raw) == (ns, tuple(pos))


def test_float64_array_and_scalar_fields():
    proto = Float64MultiArray(data=[0.0] * 4)
    proto.layout.dim = [MultiArrayDimension(label="mode,coefficient_Ns_m,force_N,seq", size=4, stride=4)]
    lay = FixedLayout(proto, ("data",))
    imu_proto = Imu()
    imu_proto.orientation_covariance[0] = -1.0
    imu = FixedLayout(imu_proto, ("header.stamp", "linear_acceleration.z"))
    clock = FixedLayout(Clock(), ("clock",))
    for _ in range(100):
        data = _floats(4)
        ref = Float64MultiArray(data=data, layout=proto.layout)
        _same(lay.pack(data), ref)
        assert read_float64_array(lay.pack(data)) == tuple(data)
        ns, az = _stamp_ns(), _floats(1)[0]
        ref_imu = Imu()
        ref_imu.orientation_covariance[0] = -1.0
        _set_stamp(ref_imu.header.stamp, ns)
        ref_imu.linear_acceleration.z = az
        _same(imu.pack(ns, az), ref_imu)
        ref_clock = Clock()
        _set_stamp(ref_clock.clock, ns)
        _same(clock.pack(ns), ref_clock)


def test_layout_errors_are_precise():
    with pytest.raises(LayoutError, match="position: an empty array"):
        FixedLayout(JointState(), ("header.stamp", "position"))
    lay = FixedLayout(Float64MultiArray(data=[0.0, 0.0]), ("data",))
    with pytest.raises(ValueError, match="data: 2 values expected, got 3"):
        lay.pack([1.0, 2.0, 3.0])
    with pytest.raises(TypeError, match=r"takes 1 values \(data\), got 2"):
        lay.pack([1.0, 2.0], 3.0)
