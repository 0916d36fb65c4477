"""Stock-message encoding of the SAQ topics (for bags, tests and offline tools).

SAQ publishes only stock ROS 2 Jazzy message types, so every bag can be read
with ``ros2 bag``, rosbags, Foxglove or the ``mcap`` library without custom
interfaces.  This module builds the matching **rosbags** message objects
(dataclasses from the ``ROS2_JAZZY`` typestore); it does not import rclpy and
works without ROS installed.  The layout (``saq_plant.shared.protocol``) is the contract
between the plant, the controller, the sweep node and the offline tools.

Topic layout
============

The topics, their types, channel names, array labels and the mode codes are defined
and documented in :mod:`saq_plant.shared.protocol` (imported here, so ``encoding.TOPICS``,
``encoding.DamperMode`` ... are the same objects); the docs' ROS interface page ("Topics" and the message
encoding" is the short form.

Empty arrays
============

rclpy/rmw_fastrtps (Fast-CDR 2) serializes a message that *ends* in an empty
8-byte-aligned sequence (e.g. a JointState with an empty ``effort``, or an
empty Float64MultiArray) with 4–8 trailing padding bytes.  rosbags'
``Typestore.deserialize_cdr`` tolerates at most 3 trailing bytes and raises
``SerdeError: CDR message size mismatch``; the ``mcap_ros2`` decoder and rclpy
itself accept it.  Therefore the ``make_*``/``encode_*`` helpers here **always
fill every array** (missing ``effort`` becomes zeros), and
:class:`saq_sweep.io.bags.BagReader` decodes such foreign bytes leniently.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore
from saq_plant.shared import protocol
from saq_plant.shared.protocol import (
    CLOCK, DAMPER_CMD_LABEL, EXCITATION_LABEL, FLOAT64_ARRAY, IMU, JOINT_NAMES, JOINT_STATE, MEASUREMENT_NAMES,
    PERIOD_PEAKS_LABEL, STRING, TOPIC_CLOCK, TOPIC_DAMPER_CMD, TOPIC_EXCITATION, TOPIC_IMU, TOPIC_JOINT_STATES,
    TOPIC_MEASUREMENTS, TOPIC_PERIOD_PEAKS, TOPIC_SEGMENT, TOPICS, DamperMode)

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

__all__ = [
    # the protocol (saq_plant.shared.protocol), for the offline tools
    'TOPIC_CLOCK', 'TOPIC_JOINT_STATES', 'TOPIC_IMU', 'TOPIC_MEASUREMENTS', 'TOPIC_DAMPER_CMD',
    'TOPIC_EXCITATION', 'TOPIC_SEGMENT', 'TOPIC_PERIOD_PEAKS', 'CLOCK', 'JOINT_STATE', 'IMU', 'FLOAT64_ARRAY',
    'STRING', 'TOPICS', 'JOINT_NAMES', 'MEASUREMENT_NAMES', 'DAMPER_CMD_LABEL', 'EXCITATION_LABEL',
    'PERIOD_PEAKS_LABEL', 'DamperMode',
    # rosbags message builders and decoders
    'TYPESTORE', 'stamp', 'stamp_to_ns', 'make_clock', 'make_joint_state', 'make_imu', 'make_float64_array',
    'make_string', 'encode_joint_states', 'encode_imu', 'encode_measurements', 'encode_measurements_from_state',
    'encode_damper_cmd', 'encode_excitation', 'encode_segment', 'decode_float64_array', 'decode_segment',
]

_T = TYPESTORE.types
_Time = _T['builtin_interfaces/msg/Time']
_Header = _T['std_msgs/msg/Header']


def stamp(stamp_ns: int) -> Any:
    """builtin_interfaces/msg/Time from integer nanoseconds (must be >= 0)."""
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0:
        raise ValueError(f'stamp_ns must be >= 0, got {stamp_ns}')
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _Time(sec=sec, nanosec=nanosec)


def stamp_to_ns(time_msg: Any) -> int:
    """Integer nanoseconds from a Time message (rosbags, rclpy or mcap_ros2)."""
    return int(time_msg.sec) * 1_000_000_000 + int(time_msg.nanosec)


def _f64(values: Sequence[float] | np.ndarray) -> np.ndarray:
    return np.asarray(values, dtype=np.float64).reshape(-1).copy()


def make_clock(stamp_ns: int) -> Any:
    """rosgraph_msgs/msg/Clock."""
    return _T[CLOCK](clock=stamp(stamp_ns))


def make_joint_state(
    stamp_ns: int,
    names: Sequence[str],
    position: Sequence[float],
    velocity: Sequence[float] | None = None,
    effort: Sequence[float] | None = None,
    frame_id: str = '',
) -> Any:
    """sensor_msgs/msg/JointState with every array filled to ``len(names)``.

    ``velocity``/``effort`` default to zeros (never empty, see module doc).
    Raises ValueError on length mismatch or when ``names`` is empty.
    """
    names = [str(n) for n in names]
    n = len(names)
    if n == 0:
        raise ValueError('JointState needs at least one name')
    pos = _f64(position)
    vel = np.zeros(n) if velocity is None else _f64(velocity)
    eff = np.zeros(n) if effort is None else _f64(effort)
    for label, arr in (('position', pos), ('velocity', vel), ('effort', eff)):
        if arr.size != n:
            raise ValueError(f'{label} has {arr.size} entries, expected {n} ({names})')
    return _T[JOINT_STATE](
        header=_Header(stamp=stamp(stamp_ns), frame_id=frame_id),
        name=names, position=pos, velocity=vel, effort=eff,
    )


def make_imu(stamp_ns: int, accel_z: float, frame_id: str = '') -> Any:
    """sensor_msgs/msg/Imu carrying only ``linear_acceleration.z``."""
    vec3 = _T['geometry_msgs/msg/Vector3']
    quat = _T['geometry_msgs/msg/Quaternion']
    ocov = np.zeros(9)
    ocov[0] = -1.0
    return _T[IMU](
        header=_Header(stamp=stamp(stamp_ns), frame_id=frame_id),
        orientation=quat(x=0.0, y=0.0, z=0.0, w=0.0),
        orientation_covariance=ocov,
        angular_velocity=vec3(x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec3(x=0.0, y=0.0, z=float(accel_z)),
        linear_acceleration_covariance=np.zeros(9),
    )


def make_float64_array(label: str, data: Sequence[float]) -> Any:
    """std_msgs/msg/Float64MultiArray with one dimension labelled ``label``.

    ``data`` must not be empty (see module doc on empty arrays).
    """
    arr = _f64(data)
    if arr.size == 0:
        raise ValueError('Float64MultiArray data must not be empty')
    dim = _T['std_msgs/msg/MultiArrayDimension'](label=label, size=arr.size, stride=arr.size)
    layout = _T['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0)
    return _T[FLOAT64_ARRAY](layout=layout, data=arr)


def make_string(text: str) -> Any:
    """std_msgs/msg/String."""
    return _T[STRING](data=str(text))


# --- SAQ-specific encoders -------------------------------------------------

def encode_joint_states(
    stamp_ns: int,
    position: Sequence[float],
    velocity: Sequence[float],
    effort: Sequence[float] = (0.0, 0.0, 0.0),
) -> Any:
    """/saq/joint_states: x=[x1,x2,x3], xdot=[x1dot,x2dot,x3dot], effort=[F_d,Ff1,Ff2]."""
    return make_joint_state(stamp_ns, JOINT_NAMES, position, velocity, effort)


def encode_imu(stamp_ns: int, x1ddot: float) -> Any:
    """/saq/imu: sprung acceleration in ``linear_acceleration.z``."""
    return make_imu(stamp_ns, x1ddot)


def encode_measurements(
    stamp_ns: int,
    suspension_deflection: float,
    tire_deflection: float,
    relative_velocity: float,
) -> Any:
    """/saq/measurements: values in ``position``; velocity/effort zeros."""
    return make_joint_state(
        stamp_ns, MEASUREMENT_NAMES,
        [suspension_deflection, tire_deflection, relative_velocity],
    )


def encode_measurements_from_state(
    stamp_ns: int, x: Sequence[float], xdot: Sequence[float],
) -> Any:
    """/saq/measurements from the ideal state: [x1-x2, x2-x3, x1dot-x2dot]."""
    return encode_measurements(stamp_ns, x[0] - x[1], x[1] - x[2], xdot[0] - xdot[1])


def encode_damper_cmd(
    mode: int, coefficient: float = 0.0, force: float = 0.0, seq: int = 0,
) -> Any:
    """/saq/damper_cmd: data=[mode_code, coefficient N*s/m, force N, seq]."""
    code = int(mode)
    if code not in {m.value for m in DamperMode}:
        raise ValueError(f'unknown damper mode code {mode!r}')
    return make_float64_array(DAMPER_CMD_LABEL, protocol.encode_damper_cmd(code, coefficient, force, seq))


def encode_excitation(
    omega_rad_s: float, amplitude_m: float, segment_index: int, phase_rad: float, from_rest: bool = True,
) -> Any:
    """/saq/excitation: data=[omega, amplitude, segment_index, phase, from_rest]."""
    return make_float64_array(
        EXCITATION_LABEL, protocol.encode_excitation(omega_rad_s, amplitude_m, segment_index, phase_rad, from_rest))


def encode_segment(
    event: str, index: int, omega_rad_s: float, amplitude_m: float,
    status: str | None = None, *, extra: Mapping[str, Any] | None = None,
) -> Any:
    """/saq/segment: JSON marker; ``event`` is 'start' or 'end'.

    ``extra`` adds keys (the sweep's start marker carries its steady-state ``criteria``,
    so that ``saq report`` judges the recorded windows by the same rule).
    """
    if event not in ('start', 'end'):
        raise ValueError(f"event must be 'start' or 'end', got {event!r}")
    if status is None:
        status = 'running' if event == 'start' else 'ok'
    for name, v in (('omega_rad_s', omega_rad_s), ('amplitude_m', amplitude_m)):
        if not math.isfinite(float(v)):
            raise ValueError(f'{name} must be finite, got {v!r}')
    payload = {
        'amplitude_m': float(amplitude_m), 'event': event, 'index': int(index),
        'omega_rad_s': float(omega_rad_s), 'status': str(status),
    }
    if extra:
        clash = set(extra) & set(payload)
        if clash:
            raise ValueError(f'extra: keys {sorted(clash)} are reserved')
        payload.update(extra)
    return make_string(json.dumps(payload, sort_keys=True, separators=(',', ':')))


# --- decoders (work on rosbags, mcap_ros2 and rclpy message objects) -------

def decode_float64_array(msg: Any) -> tuple[str, tuple[float, ...]]:
    """(label of dim[0] or '', data tuple) of a Float64MultiArray."""
    dims = list(msg.layout.dim)
    label = dims[0].label if dims else ''
    return label, tuple(float(v) for v in msg.data)


def decode_segment(msg: Any) -> dict[str, Any]:
    """Parse the JSON payload of a /saq/segment String message."""
    return json.loads(msg.data)
