"""The SAQ topic protocol: names, types, layouts, mode codes and the command codec.

One home for what the plant, the controller, the sweep and replay nodes, the bag
tools (``saq_sweep.io.encoding``, ``saq_sweep.analysis.report``) and the tests agree on.  Pure
Python: no rclpy, rosbags or numpy, so every side can import it (the docs' ROS interface page
"Topics and message encoding" is the same contract in short).  Only stock ROS 2
Jazzy message types are used.

Topics
======

``/clock`` (``rosgraph_msgs/msg/Clock``)
    ``clock`` = simulated time, owned by the plant.
``/saq/joint_states`` (``sensor_msgs/msg/JointState``)
    ``name`` = :data:`JOINT_NAMES` (sprung, unsprung, base); ``position`` =
    [x1, x2, x3] (m); ``velocity`` = [x1', x2', x3'] (m/s); ``effort`` =
    [F_d, F_fric,1, F_fric,2] (N), F_d the damper force on the sprung mass, downward
    positive (Eq. 2.7).
``/saq/imu`` (``sensor_msgs/msg/Imu``)
    ``linear_acceleration.z`` = x1'' (m/s^2, the accelerometer of §4.2);
    ``orientation_covariance[0]`` = -1 (orientation unknown, REP 145); all else zero.
``/saq/measurements`` (``sensor_msgs/msg/JointState``)
    One "joint" per sensor channel of §4.2, the values in ``position``: ``name`` =
    :data:`MEASUREMENT_CHANNELS` = suspension_deflection (x1 - x2, LVDT),
    tire_deflection (x2 - x3, LVDT), relative_velocity (x1' - x2', LVT),
    sprung_acceleration (x1'', accelerometer), sprung_velocity (x1' from the plant's
    state, the controller's ``v1_source`` state).  ``velocity``/``effort`` are zeros
    of the same length (kept filled).  The plant sends all five, once per control
    period (the controller's only input), and a sixth entry :data:`MEASUREMENT_FROM_REST`
    (:data:`PLANT_MEASUREMENT_NAMES`): 1 on the sample where the car (re)starts at rest
    (the plant's first sample, and a segment started with ``from_rest``), else 0 -- the
    controller restarts its estimators there (the integrated x1', input filters,
    finite-difference rates), as a fresh controller would.  Offline tools may write the
    first three (:data:`MEASUREMENT_NAMES`); readers index channels by name.
``/saq/damper_cmd`` (``std_msgs/msg/Float64MultiArray``)
    ``layout.dim[0]`` = (label :data:`DAMPER_CMD_LABEL`, size 4, stride 4), ``data`` =
    [mode, coefficient (N s/m), force (N), seq]: ``mode`` a :class:`DamperMode` code,
    ``seq`` the stamp (ns) of the measurement answered (the lockstep of
    ``saq_plant.node``); fields that do not apply to a mode are 0.  With predicted
    switch timing (``saq_controller.node``) 7 values, label
    ``DAMPER_CMD_LABELS[7]``: + [switch_after_s, next_mode, next_coefficient]: the
    damper changes to ``next_mode``/``next_coefficient`` ``switch_after_s`` seconds
    into the period (:data:`NO_SWITCH` = -1: none); with ``next_mode`` FORCE or ACTIVE
    the last value is the next force (N).  Mode FORCE_PAIR has 5 values, label
    ``DAMPER_CMD_LABELS[5]``: + [force_below_N]: the force while x1' - x2' < 0 (``force``
    is the force while it is > 0).  Readers take ``data[0..3]`` and may ignore the
    rest.  :func:`encode_damper_cmd` and :func:`decode_damper_cmd` are the codec.
``/saq/excitation`` (``std_msgs/msg/Float64MultiArray``)
    Label :data:`EXCITATION_LABEL`, ``data`` = [omega (rad/s), amplitude (m),
    segment_index, phase (rad), from_rest]; reliable, transient-local, depth 1 (the
    newest schedule decision reaches a plant whose reader matched late).  ``from_rest``
    (issue 14) says how a new segment starts: 1 -- from rest, x = x' = 0 at its first
    step (x3 = A sin(omega t + phase), the start of the ideal engine and the thesis'
    simulations); 0 -- the state the previous segment left is kept (a continuous,
    stepped-sine sweep).  A 4-value message (written before this field) keeps the
    state.  :func:`excitation_from_rest` reads it.

    *Road form* (``saq road --engine graph``; the road node ``saq_sweep.nodes.road``):
    label :data:`ROAD_EXCITATION_LABEL`, ``data`` = [0, 0, segment_index, 0,
    periods_per_sample, first_sample, z_j0, z_j0+1, ..., z_j0+n]: n + 1 >= 2 samples
    (m) of a road profile z(x) -- ISO 8608 or an event (``saq_plant.model.road``) --
    at the sample instants spaced ``periods_per_sample`` control periods (dx / V at the
    vehicle speed V), starting at sample index ``first_sample`` = j0.  The base
    displacement x3(t) is linear between successive samples (x3 = z(V t) interpolated
    linearly, the ``base_input="ramp"`` of the ideal engine): over the control periods
    of sample interval j the base slope is (z_j+1 - z_j) / (m dt) and x3 is re-set to
    z_j at the interval's start.  One message is one *window* of n m control periods:
    the plant reports it on ``/saq/period_peaks`` and waits for the next message of the
    same segment, whose ``first_sample`` must be j0 + n (its first sample repeats the
    last one; anything else is a duplicate and ignored).  A message with a new
    segment_index starts the road at the next step boundary; there the car is
    translated rigidly (x1, x2 shifted together, velocities kept) so that the base
    does not jump: a plant at rest at 0 starts at rest on the first sample, as the ideal
    engine's ride does.  The first two fields are 0, so a reader of the harmonic form
    (``data[0..3]``) sees "no harmonic".  :func:`encode_road_excitation` and
    :func:`decode_road_excitation` are the codec.
``/saq/segment`` (``std_msgs/msg/String``)
    Compact JSON with sorted keys ``{"amplitude_m": A, "event": "start"|"end",
    "index": i, "omega_rad_s": w, "status": s}``; ``status`` is ``"running"`` on start
    and ``"ok"``, ``"aborted"``, ``"failed"`` ... on end (the sweep adds its steady-state
    ``criteria`` on start and its result on end; the road node adds ``road`` on start --
    spec, speed_m_s, length_m, dx_m, samples, periods_per_sample, control_period_s,
    seed and n_band of an ISO 8608 road -- and ``road_run`` on end -- start_stamp_ns
    (the stamp of the first profile sample), period_ns, periods_per_sample, samples,
    windows, switches, failsafe_steps); built by ``saq_sweep.io.encoding.encode_segment``.
``/saq/period_peaks`` (``std_msgs/msg/Float64MultiArray``)
    SAQ extension, one message per window (``ceil(T / dt)`` control periods, at least
    one excitation period), label :data:`PERIOD_PEAKS_LABEL`, size 11: segment_index,
    window_index, continuous maxima of |x1''|, |x1 - x2|, |x2 - x3| over the window,
    damper switches, steps, fail-safe steps, end stamp (ns), omega, A.

Every stamped message carries ``header.stamp`` = the sample's sim time (and an empty
``frame_id``).  The plant publishes ``/clock``, ``/saq/imu`` and ``/saq/joint_states``
every ``publish_every`` control periods (default 10; 1 = every period);
``/saq/measurements``, ``/saq/damper_cmd`` and ``/saq/period_peaks`` are never
decimated.  In a bag every message's log time is its sample's sim time
(``/saq/damper_cmd``: its ``seq``).  QoS (``saq_plant.shared.ros_support``): every topic is
reliable and volatile but ``/saq/excitation``.  Every array is always filled (an empty
trailing ``float64[]`` gets padding that rosbags rejects; ``saq_sweep.io.encoding``).

Mode codes (:class:`DamperMode`)
================================

-1 fail-safe damper, 0 off / soft, 1 on / firm, 2 normal / passive, 3 force command
(delivered where it dissipates), 4 active force (delivered at any sign: an actuator,
the ``active-lqr`` bound), 5 force pair: F+ >= 0 while x1' - x2' > 0 and F- <= 0 while
it is < 0, locked at x1' - x2' = 0 while the holding force lies in [F-, F+] (a law whose
parts act on both sides at once: the hybrid sky-hook/groundhook).
On a ``viscous`` plant the codes 0-2 carry the coefficient; on a ``table_a4`` plant
they are the Table A.4 settings of :data:`SETTING_OF_MODE` (soft, firm, normal; the
synthetic rig bags of ``saq_sweep.thesis.rigbag`` use the same codes).
"""

from __future__ import annotations

import enum
import types
from collections.abc import Mapping, Sequence
from typing import NamedTuple

__all__ = [
    "TOPIC_CLOCK", "TOPIC_JOINT_STATES", "TOPIC_IMU", "TOPIC_MEASUREMENTS", "TOPIC_DAMPER_CMD",
    "TOPIC_EXCITATION", "TOPIC_SEGMENT", "TOPIC_PERIOD_PEAKS", "TOPIC_DIAGNOSTICS", "CLOCK", "JOINT_STATE", "IMU",
    "FLOAT64_ARRAY", "STRING", "TOPICS", "GRAPH_TOPICS", "STAMPED_TOPICS", "JOINT_NAMES",
    "MEASUREMENT_CHANNELS", "MEASUREMENT_NAMES", "MEASUREMENT_FROM_REST", "PLANT_MEASUREMENT_NAMES", "DAMPER_CMD_FIELDS", "DAMPER_CMD_LABELS",
    "DAMPER_CMD_LABEL", "EXCITATION_FIELDS", "EXCITATION_LABEL", "PERIOD_PEAKS_FIELDS",
    "PERIOD_PEAKS_LABEL", "DamperMode", "SETTING_OF_MODE", "MODE_OF_SETTING", "NO_SWITCH", "SWITCH_SUBSTEPS", "CONTROL_RATE_HZ", "CONTROL_PERIOD_S",
    "DamperCmd", "encode_damper_cmd", "decode_damper_cmd", "ROAD_EXCITATION_FIELDS", "ROAD_EXCITATION_LABEL",
    "RoadExcitation", "encode_road_excitation", "decode_road_excitation", "encode_excitation",
    "excitation_from_rest",
]

# -- topics and their ROS 2 types ------------------------------------------------------
TOPIC_CLOCK = "/clock"
TOPIC_JOINT_STATES = "/saq/joint_states"
TOPIC_IMU = "/saq/imu"
TOPIC_MEASUREMENTS = "/saq/measurements"
TOPIC_DAMPER_CMD = "/saq/damper_cmd"
TOPIC_EXCITATION = "/saq/excitation"
TOPIC_SEGMENT = "/saq/segment"
TOPIC_PERIOD_PEAKS = "/saq/period_peaks"
#: The paced plant's late-period report (``real_time_factor`` > 0; ``saq_plant.pacing``):
#: the standard diagnostics topic of REP 107, so ``rqt_robot_monitor`` and the
#: diagnostic aggregator show it.  Not recorded in bags (wall-clock facts, not the run).
TOPIC_DIAGNOSTICS = "/diagnostics"

CLOCK = "rosgraph_msgs/msg/Clock"
JOINT_STATE = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"
FLOAT64_ARRAY = "std_msgs/msg/Float64MultiArray"
STRING = "std_msgs/msg/String"

#: Topic name -> message type of the SAQ topics that offline tools write and read.
TOPICS: Mapping[str, str] = types.MappingProxyType({
    TOPIC_CLOCK: CLOCK,
    TOPIC_JOINT_STATES: JOINT_STATE,
    TOPIC_IMU: IMU,
    TOPIC_MEASUREMENTS: JOINT_STATE,
    TOPIC_DAMPER_CMD: FLOAT64_ARRAY,
    TOPIC_EXCITATION: FLOAT64_ARRAY,
    TOPIC_SEGMENT: STRING,
})
#: :data:`TOPICS` plus the node graph's ``/saq/period_peaks``: what the sweep records.
GRAPH_TOPICS: Mapping[str, str] = types.MappingProxyType({**TOPICS, TOPIC_PERIOD_PEAKS: FLOAT64_ARRAY})
#: Topics whose CDR payload starts with a stamp (``header.stamp``, ``Clock.clock``).
STAMPED_TOPICS = frozenset({TOPIC_JOINT_STATES, TOPIC_IMU, TOPIC_MEASUREMENTS, TOPIC_CLOCK})

# -- channel names and array labels ---------------------------------------------------
#: ``/saq/joint_states`` ``name``.
JOINT_NAMES = ("sprung", "unsprung", "base")
#: ``/saq/measurements`` channels as the plant sends them: the two LVDTs, the LVT and
#: the accelerometer of §4.2, and the sprung mass's absolute velocity x1' from the
#: plant's state (what the analytical laws of Chapter 3 use; a rig would need an
#: inertial velocity sensor) -- the controller's only input.
MEASUREMENT_CHANNELS = ("suspension_deflection", "tire_deflection", "relative_velocity",
                        "sprung_acceleration", "sprung_velocity")
#: The three-channel form offline tools may write (``saq_sweep.io.encoding.encode_measurements``).
MEASUREMENT_NAMES = MEASUREMENT_CHANNELS[:3]
#: The plant's flag entry of ``/saq/measurements`` (not a sensor; module docstring).
MEASUREMENT_FROM_REST = "from_rest"
#: The names of the plant's ``/saq/measurements``: the five channels and the flag.
PLANT_MEASUREMENT_NAMES = (*MEASUREMENT_CHANNELS, MEASUREMENT_FROM_REST)

#: The lockstep's control rate every node and command defaults to: one measurement and
#: one command per control period.
CONTROL_RATE_HZ = 1000.0
CONTROL_PERIOD_S = 1.0 / CONTROL_RATE_HZ
#: A damper switch inside a control period (the controller's predicted switch timing)
#: happens on this sub-grid of the period: at q dt / SWITCH_SUBSTEPS, 0 < q < 64.  The
#: controller rounds to it too, so that it knows the instant the plant realises.
SWITCH_SUBSTEPS = 64
#: ``/saq/damper_cmd`` fields by message length (4 values, 5 for a force pair, or 7 with a
#: predicted switch).
DAMPER_CMD_FIELDS: Mapping[int, tuple[str, ...]] = types.MappingProxyType({
    4: ("mode", "coefficient_Ns_m", "force_N", "seq"),
    5: ("mode", "coefficient_Ns_m", "force_N", "seq", "force_below_N"),
    7: ("mode", "coefficient_Ns_m", "force_N", "seq", "switch_after_s", "next_mode", "next_coefficient_Ns_m"),
})
#: ``layout.dim[0].label`` of ``/saq/damper_cmd`` by message length.
DAMPER_CMD_LABELS: Mapping[int, str] = types.MappingProxyType(
    {n: ",".join(fields) for n, fields in DAMPER_CMD_FIELDS.items()})
DAMPER_CMD_LABEL = DAMPER_CMD_LABELS[4]

EXCITATION_FIELDS = ("omega_rad_s", "amplitude_m", "segment_index", "phase_rad", "from_rest")
EXCITATION_LABEL = ",".join(EXCITATION_FIELDS)
#: The road form of ``/saq/excitation``: the first four harmonic fields (omega = A =
#: phase = 0), then these two, then the profile samples (m).
ROAD_EXCITATION_FIELDS = (*EXCITATION_FIELDS[:4], "periods_per_sample", "first_sample")
ROAD_EXCITATION_LABEL = ",".join(ROAD_EXCITATION_FIELDS) + ",x3_m..."

PERIOD_PEAKS_FIELDS = ("segment_index", "window_index", "acc_max_m_s2", "z_max_m", "tire_max_m", "switches",
                       "steps", "failsafe_steps", "end_stamp_ns", "omega_rad_s", "amplitude_m")
#: Float64MultiArray label of ``/saq/period_peaks`` (one message per window).
PERIOD_PEAKS_LABEL = ",".join(PERIOD_PEAKS_FIELDS)


# -- damper mode codes -----------------------------------------------------------------
class DamperMode(enum.IntEnum):
    """Mode codes of ``/saq/damper_cmd`` ``data[0]`` (and ``next_mode``)."""

    FAIL_SAFE = -1  # the fail-safe damper (``failsafe_mode`` of the plant)
    FAILSAFE = -1  # alias
    OFF = 0
    SOFT = 0  # alias of OFF: the soft Table A.4 setting
    ON = 1
    FIRM = 1  # alias of ON
    NORMAL = 2
    PASSIVE = 2  # alias of NORMAL: a passive law's single stage
    FORCE = 3
    ACTIVE = 4  # an actuator's force, delivered at any sign (the active-lqr bound; not a damper)
    FORCE_PAIR = 5  # a force for each side of vr = 0 (5-value command: + force_below_N)


#: Table A.4 setting (``saq_plant.model.dampers``) of the mode codes 0, 1, 2 (plain ints).
SETTING_OF_MODE: Mapping[int, str] = types.MappingProxyType({
    int(DamperMode.SOFT): "soft", int(DamperMode.FIRM): "firm", int(DamperMode.NORMAL): "normal"})
#: Mode code of each Table A.4 setting, soft, firm, normal (the inverse of SETTING_OF_MODE).
MODE_OF_SETTING: Mapping[str, int] = types.MappingProxyType({s: m for m, s in SETTING_OF_MODE.items()})


# -- the command codec -----------------------------------------------------------------
#: ``switch_after_s`` of a 7-value command without a switch inside the period.
NO_SWITCH = -1.0
_FORCE = int(DamperMode.FORCE)  # a plain int: an enum member look-up costs ~0.15 us at 1 kHz
_ACTIVE = int(DamperMode.ACTIVE)


class DamperCmd(NamedTuple):
    """The fields of one ``/saq/damper_cmd`` (:func:`decode_damper_cmd`).

    ``switch_after_s`` > 0: the damper changes to ``next_mode`` with ``next_value``
    (the next coefficient in N s/m, or the next force in N with ``next_mode`` FORCE or ACTIVE)
    that long into the period; otherwise there is no switch (4-value commands too).
    """

    mode: int
    coefficient_Ns_m: float
    force_N: float
    seq: float
    switch_after_s: float = NO_SWITCH
    next_mode: int = int(DamperMode.OFF)
    next_value: float = 0.0
    force_below_N: float = 0.0  # FORCE_PAIR: the force while x1' - x2' < 0

    @property
    def switches(self) -> bool:
        """True where the command changes inside the period (``not > 0``: NaN is none)."""
        return self.switch_after_s > 0.0

    def after_switch(self) -> DamperCmd:
        """The command in effect after the switch (same ``seq``, no further switch)."""
        if self.next_mode in (_FORCE, _ACTIVE):
            return DamperCmd(self.next_mode, 0.0, self.next_value, self.seq)
        return DamperCmd(self.next_mode, self.next_value, 0.0, self.seq)


def encode_damper_cmd(mode: int, coefficient: float = 0.0, force: float = 0.0, seq: float = 0.0,
                      switch: tuple[float, int, float] | None = None,
                      force_below: float | None = None) -> list[float]:
    """``/saq/damper_cmd`` data: [mode, coefficient, force, seq], plus
    [switch_after_s, next_mode, next_value] where ``switch`` is given (7 values), or
    [force_below_N] where ``force_below`` is (5 values, mode FORCE_PAIR)."""
    data = [float(mode), float(coefficient), float(force), float(seq)]
    if switch is not None and force_below is not None:
        raise ValueError("a force pair has no switch inside the period")
    if force_below is not None:
        data.append(float(force_below))
    if switch is not None:
        after_s, next_mode, next_value = switch
        data += [float(after_s), float(next_mode), float(next_value)]
    return data


def decode_damper_cmd(data: Sequence[float]) -> DamperCmd:
    """The fields of ``/saq/damper_cmd`` data (4 or more values; a 7th field set needs 7).

    Raises ValueError on fewer than 4 values.  5 values: a force pair (``force_below_N``).  Mode codes are truncated to int
    (``int(data[0])``); values are not range-checked.  Without a switch inside the
    period (``switch_after_s`` not > 0) the result has ``switch_after_s`` =
    :data:`NO_SWITCH` and the ``next_*`` fields are not read.
    """
    if len(data) < 4:
        raise ValueError(f"/saq/damper_cmd needs at least 4 values (got {len(data)})")
    if len(data) == 5:
        return DamperCmd(int(data[0]), float(data[1]), float(data[2]), float(data[3]), force_below_N=float(data[4]))
    if len(data) < 7 or not data[4] > 0.0:  # no switch (the next_* fields are not read)
        return DamperCmd(int(data[0]), float(data[1]), float(data[2]), float(data[3]))
    return DamperCmd(int(data[0]), float(data[1]), float(data[2]), float(data[3]),
                     float(data[4]), int(data[5]), float(data[6]))


def encode_excitation(omega_rad_s: float, amplitude_m: float, segment_index: int, phase_rad: float,
                      from_rest: bool) -> list[float]:
    """``/saq/excitation`` data of the harmonic form (module docstring)."""
    return [float(omega_rad_s), float(amplitude_m), float(segment_index), float(phase_rad), 1.0 if from_rest else 0.0]


def excitation_from_rest(data: Sequence[float]) -> bool:
    """Whether the harmonic ``/saq/excitation`` ``data`` starts its segment from rest
    (``from_rest`` = 1); a 4-value message (before that field) keeps the state."""
    return len(data) == len(EXCITATION_FIELDS) and data[4] == 1.0


# -- the road form of /saq/excitation --------------------------------------------------
class RoadExcitation(NamedTuple):
    """One window of a road (:func:`decode_road_excitation`; module docstring)."""

    segment_index: int
    periods_per_sample: int
    first_sample: int
    samples_m: tuple[float, ...]

    @property
    def n_intervals(self) -> int:
        """Sample intervals in the window (``len(samples_m) - 1``)."""
        return len(self.samples_m) - 1


def encode_road_excitation(segment_index: int, periods_per_sample: int, first_sample: int,
                           samples_m: Sequence[float]) -> list[float]:
    """``/saq/excitation`` data of one road window (the road form)."""
    if int(periods_per_sample) < 1:
        raise ValueError(f"periods_per_sample: must be >= 1 (got {periods_per_sample!r})")
    if len(samples_m) < 2:
        raise ValueError(f"samples_m: a road window needs at least 2 samples (got {len(samples_m)})")
    return [0.0, 0.0, float(segment_index), 0.0, float(int(periods_per_sample)), float(int(first_sample)),
            *(float(z) for z in samples_m)]


def decode_road_excitation(data: Sequence[float]) -> RoadExcitation | None:
    """The road window of ``/saq/excitation`` data, or None for the harmonic form (4 or 5 values)."""
    n_head = len(ROAD_EXCITATION_FIELDS)
    if len(data) < n_head + 2:
        return None
    m = int(data[4])
    if m < 1:
        return None
    return RoadExcitation(int(data[2]), m, int(data[5]), tuple(float(z) for z in data[n_head:]))
