"""Plant node: the quarter car in simulated time, in lockstep with the controller.

The plant owns simulated time.  Every control period it publishes exactly one
lockstep message, ``/saq/measurements``: what the rig of §4.2 measured -- the two LVDTs
(suspension and tire deflection), the LVT (relative velocity) and the accelerometer on
the sprung mass (x1'', 4th channel) -- and waits for the damper command that answers it
(``/saq/damper_cmd``, ``seq`` = the stamp in ns of the measurement it answers); then it
integrates the next control period exactly under the held command with
:class:`saq_plant.model.stepper.PlantStepper` (event handling, SA clipping and lock-up,
Eq. 2.16).  ``/clock``, ``/saq/imu`` and the full state with the damper force on
``/saq/joint_states`` (layout: ``saq_plant.protocol``) follow every ``publish_every``
control periods (default 10; 1 = every period): transmissibilities come from the
continuous window maxima on ``/saq/period_peaks`` and do not depend on it.

Lockstep protocol (deterministic, independent of DDS timing)
-----------------------------------------------------------
* Before the first command the plant holds at t = 0 and re-publishes its initial
  measurements every ``republish_s`` (wall) until a controller answers.
* Step k -> k+1 happens only on the command whose ``seq`` equals the stamp of step k;
  stale or duplicate commands are ignored.
* A command that arrives while the plant waits for the sweep's decision on a window
  (below) is kept and served as soon as the sweep has answered.
* Excitation (the shaker, ``/saq/excitation``): a message with a new ``segment_index``
  (re)starts a segment at the next step boundary: base frequency and amplitude change
  with the harmonic's phase set to ``phase_rad``; the state is kept (a continuous sweep).
  Within a segment the plant integrates *windows* of ``ceil(T / dt)`` control periods
  (T = 2 pi / omega: at least one excitation period), reports the continuous maxima of
  |x1''|, |x1 - x2|, |x2 - x3| over the window and the number of damper switches on
  ``/saq/period_peaks`` (an SAQ extension topic, see ``protocol.PERIOD_PEAKS_LABEL``) and then
  waits for the sweep's answer on ``/saq/excitation`` (same segment: go on; new
  segment: switch).  So the sweep's decisions fall on window boundaries exactly.  If the
  sweep does not answer within ``failsafe_timeout_s`` the plant goes on (logged once).
* Maxima are those of the continuous response inside each control period (one-sided
  limits at switching instants, where x1'' jumps), like the ideal engine's.

Actuator (§4.2, §4.4): the Nissan 300ZX shutter needs 180 ms to move between orifice
settings.  A change of the (on-off) damper setting or coefficient starts a move of
``ceil(switch_time_s / dt)`` control periods during which the old setting stays in
effect; commands arriving during a move are latched and the newest one is served next.
Force commands (continuous servo valve, types 1 and 3) are realised without delay.
With three switches per period (§4.4) this limits type 4 to about 1.8 Hz on the rig.

Fail-safe: once a controller has answered, a command that does not arrive within
``failsafe_timeout_s`` of wall-clock time puts the plant into fail-safe: it applies the
``failsafe_mode`` damper (``normal``/``soft``/``firm`` Table A.4 setting, or ``passive``:
a viscous coefficient 2 zeta m1 w1 with ``failsafe_zeta``), logs it once, and keeps
advancing sim time on a wall-clock timer (one control period per timer tick, i.e. about
real time).  A command answering the current step resumes lockstep control (logged once).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .cdr import FixedLayout, read_float64_array

from saq_plant.model.engine import C, ONE, S, V1, V2, X1, X2
from saq_plant.model.params import PRESETS, ParameterError, QuarterCarParams, hardware_profile, preset
from saq_plant.model.peaks import hermite_peaks, peak_forms
from .protocol import (
    JOINT_NAMES, MEASUREMENT_CHANNELS, PERIOD_PEAKS_FIELDS, PERIOD_PEAKS_LABEL, SETTING_OF_MODE, TOPIC_CLOCK,
    TOPIC_DAMPER_CMD, TOPIC_EXCITATION, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS, TOPIC_PERIOD_PEAKS,
    DamperCmd, DamperMode, decode_damper_cmd)
from .ros_support import RecorderTap, declare_and_read, excitation_qos, lockstep_qos, raw_sender, run_node
from saq_plant.model.stepper import FAILSAFE_KINDS, SWITCH_SUBSTEPS, DamperCommand, PlantStepper

__all__ = [
    "PlantConfig", "PlantCore", "Actuator", "WindowReport", "PLANT_PARAMETERS", "PlantNode", "main",
    "CommandDecoder", "command_from_data", "switch_from_data",
]

DAMPER_MODELS = ("viscous", "table_a4")
RCLError = _rclpy.RCLError

# name -> (type, default, description, (lo, hi) or None for strings/bools)
PLANT_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "preset": (str, "chalasani", "parameter set: chalasani (Table 3.1), rig (Table 4.1), vehicle (§4.5)", None),
    "m1_kg": (float, 0.0, "sprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "m2_kg": (float, 0.0, "unsprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "k1_N_m": (float, 0.0, "suspension stiffness K1 (N/m); 0 = preset value", (0.0, 1.0e8)),
    "k2_N_m": (float, 0.0, "tire stiffness K2 (N/m); 0 = preset value", (0.0, 1.0e9)),
    "friction_N": (float, 0.0, "total guide dry friction F_f of Eqs. 5.1-5.4 (N)", (0.0, 1.0e4)),
    "damper_model": (str, "viscous", "how on/off commands are realised: viscous (coefficient) or table_a4 (Nissan 300ZX settings)", None),
    "capacity": (float, 1.0, "Table A.4 damper capacity scale (Figs. 4.10-4.21)", (0.01, 1.0)),
    "integration_step_s": (float, 0.0, "max internal integration step (s); 0 = automatic (the engine splits the control period as needed)", (0.0, 0.1)),
    "control_period_s": (float, 0.001, "control period: one lockstep exchange (s); 1 kHz default", (1.0e-5, 1.0)),
    "switch_time_s": (float, -1.0, "damper switching time (s); -1 = the preset's hardware (rig 0.18 s, §4.2; else 0)", (-1.0, 10.0)),
    "failsafe_mode": (str, "normal", "damper when commands stop: normal, soft, firm (Table A.4) or passive", None),
    "failsafe_zeta": (float, 0.25, "damping ratio of the passive fail-safe coefficient", (0.0, 10.0)),
    "failsafe_timeout_s": (float, 0.5, "wall-clock time without commands before fail-safe (s)", (0.001, 3600.0)),
    "republish_s": (float, 0.05, "wall-clock interval to re-send unanswered measurements (s)", (0.001, 10.0)),
    "publish_every": (int, 10, f"publish {TOPIC_CLOCK}, {TOPIC_IMU}, {TOPIC_JOINT_STATES} every N control periods "
                      f"(1 = every period); {TOPIC_MEASUREMENTS} and {TOPIC_PERIOD_PEAKS} are never decimated",
                      (1, 1000000)),
}


@dataclass(frozen=True)
class PlantConfig:
    """The plant's parameters, read once at start-up and validated (ParameterError)."""

    params: QuarterCarParams
    damper_model: str = "viscous"
    capacity: float = 1.0
    integration_step_s: float = 0.0
    control_period_s: float = 0.001
    switch_time_s: float = 0.0
    failsafe_mode: str = "normal"
    failsafe_zeta: float = 0.25
    failsafe_timeout_s: float = 0.5
    republish_s: float = 0.05
    publish_every: int = 10

    def __post_init__(self) -> None:
        if self.damper_model not in DAMPER_MODELS:
            raise ParameterError(f"damper_model: must be one of {', '.join(DAMPER_MODELS)} (got {self.damper_model!r})")
        if self.failsafe_mode not in FAILSAFE_KINDS:
            raise ParameterError(f"failsafe_mode: must be one of {', '.join(FAILSAFE_KINDS)} (got {self.failsafe_mode!r})")
        if not (0.0 < self.capacity <= 1.0):
            raise ParameterError(f"capacity: must be in (0, 1] (got {self.capacity!r})")
        if not (self.control_period_s > 0.0 and math.isfinite(self.control_period_s)):
            raise ParameterError(f"control_period_s: must be > 0 (got {self.control_period_s!r})")
        if self.switch_time_s < 0.0:
            raise ParameterError(f"switch_time_s: must be >= 0 (got {self.switch_time_s!r})")
        if int(self.publish_every) < 1:
            raise ParameterError(f"publish_every: must be >= 1 (got {self.publish_every!r})")

    @property
    def switch_steps(self) -> int:
        if self.switch_time_s <= 0.0:
            return 0
        return max(1, int(math.ceil(self.switch_time_s / self.control_period_s - 1e-9)))

    @property
    def period_ns(self) -> int:
        return int(round(self.control_period_s * 1e9))

    def ros_parameters(self) -> dict[str, Any]:
        """The node parameters that give this configuration (the one-process graph): the
        masses and stiffnesses explicitly, so that parameters of no preset are exact."""
        p = self.params
        return {"preset": p.name if p.name in PRESETS else "chalasani", "m1_kg": p.m1_kg, "m2_kg": p.m2_kg,
                "k1_N_m": p.k1_N_m, "k2_N_m": p.k2_N_m, "friction_N": p.friction_N,
                "damper_model": self.damper_model, "capacity": float(self.capacity),
                "integration_step_s": float(self.integration_step_s), "control_period_s": float(self.control_period_s),
                "switch_time_s": float(self.switch_time_s), "failsafe_mode": self.failsafe_mode,
                "failsafe_zeta": float(self.failsafe_zeta), "failsafe_timeout_s": float(self.failsafe_timeout_s),
                "republish_s": float(self.republish_s), "publish_every": int(self.publish_every)}

    def failsafe_command(self) -> DamperCommand:
        if self.failsafe_mode == "passive":
            return DamperCommand("viscous", coefficient_Ns_m=self.params.c_from_zeta(self.failsafe_zeta))
        return DamperCommand("setting", setting=self.failsafe_mode)

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> "PlantConfig":
        """Build from a name -> value mapping (the ROS parameters); validates everything."""
        name = str(values.get("preset", "chalasani"))
        base = preset(name)  # ParameterError naming ``preset`` if unknown
        kw = {}
        for key in ("m1_kg", "m2_kg", "k1_N_m", "k2_N_m"):
            v = float(values.get(key, 0.0))
            kw[key] = v if v > 0.0 else getattr(base, key)
        params = QuarterCarParams(**kw, friction_N=float(values.get("friction_N", 0.0)), name=name)
        st = float(values.get("switch_time_s", -1.0))
        if st < 0.0:
            st = hardware_profile(name).switch_time_s
        return cls(
            params=params,
            damper_model=str(values.get("damper_model", "viscous")),
            capacity=float(values.get("capacity", 1.0)),
            integration_step_s=float(values.get("integration_step_s", 0.0)),
            control_period_s=float(values.get("control_period_s", 0.001)),
            switch_time_s=st,
            failsafe_mode=str(values.get("failsafe_mode", "normal")),
            failsafe_zeta=float(values.get("failsafe_zeta", 0.25)),
            failsafe_timeout_s=float(values.get("failsafe_timeout_s", 0.5)),
            republish_s=float(values.get("republish_s", 0.05)),
            publish_every=int(values.get("publish_every", 10)),
        )


class CommandDecoder:
    """The plant's side of the command codec: ``/saq/damper_cmd`` data -> DamperCommand.

    Fields by :func:`saq_plant.protocol.decode_damper_cmd`; mode codes
    (:class:`~saq_plant.protocol.DamperMode`): FORCE is a force command, SOFT/FIRM/NORMAL
    (0/1/2) the coefficient (``viscous`` plant) or the Table A.4 setting of
    ``SETTING_OF_MODE`` (``table_a4`` plant; an unknown code is normal), FAILSAFE the
    fail-safe damper.  On-off laws repeat a few commands: they are built once each.
    """

    def __init__(self, damper_model: str, failsafe: DamperCommand) -> None:
        self.damper_model = damper_model
        self.failsafe = failsafe
        self._cache: dict[tuple[int, float], DamperCommand] = {}
        # plain ints: an enum member look-up costs ~0.15 us on the 1 kHz path
        self._force_code, self._failsafe_code = int(DamperMode.FORCE), int(DamperMode.FAIL_SAFE)

    def __call__(self, data: tuple[float, ...] | list[float]
                 ) -> tuple[DamperCommand, tuple[float, DamperCommand] | None]:
        """(command, predicted switch) of one message; the switch is (switch_after_s, next
        command) of a 7-value message with a switch inside the period (``saq_controller.node``)."""
        fields = decode_damper_cmd(data)
        cmd = self.command(fields)
        if not fields.switch_after_s > 0.0:  # DamperCmd.switches
            return cmd, None
        return cmd, (fields.switch_after_s, self.command(fields.after_switch()))

    def command(self, fields: DamperCmd) -> DamperCommand:
        """The DamperCommand of decoded fields (mode, coefficient, force)."""
        mode = fields.mode
        if mode == self._force_code:
            return DamperCommand("force", force_N=fields.force_N)
        if mode == self._failsafe_code:
            return self.failsafe
        key = (mode, fields.coefficient_Ns_m)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if self.damper_model == "table_a4":
            cmd = DamperCommand("setting", setting=SETTING_OF_MODE.get(mode, "normal"))
        else:
            cmd = DamperCommand("viscous", coefficient_Ns_m=max(0.0, fields.coefficient_Ns_m))
        if len(self._cache) < 256:
            self._cache[key] = cmd
        return cmd


def command_from_data(data: tuple[float, ...] | list[float], damper_model: str, failsafe: DamperCommand) -> DamperCommand:
    """DamperCommand of ``/saq/damper_cmd`` data [mode, coefficient, force, seq, ...]
    (one message; a node keeps one :class:`CommandDecoder`)."""
    return CommandDecoder(damper_model, failsafe)(data)[0]


def switch_from_data(data: tuple[float, ...] | list[float], damper_model: str,
                     failsafe: DamperCommand) -> tuple[float, DamperCommand] | None:
    """(switch_after_s, next command) of a 7-value ``/saq/damper_cmd``, or None (no
    switch inside the period, or 4 values); see :class:`CommandDecoder`."""
    return CommandDecoder(damper_model, failsafe)(data)[1]


class Actuator:
    """Damper shutter with a switching time (§4.2: 180 ms on the Nissan 300ZX).

    ``serve(cmd)`` is called once per control period with the newest command and returns
    the command actually in effect over that period.  A change of the on-off setting
    takes ``switch_steps`` control periods, during which the previous setting acts; the
    newest command is latched and served when the move is over.
    """

    def __init__(self, switch_steps: int) -> None:
        self.switch_steps = int(switch_steps)
        self.current: DamperCommand | None = None
        self._moving_to: DamperCommand | None = None
        self._remaining = 0
        self.switches = 0

    def serve(self, cmd: DamperCommand) -> DamperCommand:
        if cmd.kind == "force" or self.switch_steps == 0 or self.current is None:
            if self.current is not None and _setting_key(self.current) != _setting_key(cmd):
                self.switches += 1
            self.current = cmd
            self._moving_to = None
            return cmd
        if self._moving_to is not None:
            self._remaining -= 1
            if self._remaining <= 0:
                self.current = self._moving_to
                self._moving_to = None
                self.switches += 1
        if self._moving_to is None and _setting_key(cmd) != _setting_key(self.current):
            self._moving_to = cmd
            self._remaining = self.switch_steps
        elif self._moving_to is not None:
            self._moving_to = cmd if _setting_key(cmd) != _setting_key(self.current) else self._moving_to
        return self.current


def _setting_key(cmd: DamperCommand) -> tuple[Any, ...]:
    if cmd.kind == "force":
        return ("force", cmd.force_N > 0.0, cmd.force_N < 0.0)
    return (cmd.kind, cmd.coefficient_Ns_m, cmd.setting)


@dataclass(frozen=True)
class StepSample:
    """Sensor values of §4.2 and full state at one sample instant."""

    stamp_ns: int
    y: np.ndarray
    x1ddot: float
    damper_force: float
    x3: float
    v3: float


@dataclass(frozen=True)
class WindowReport:
    segment_index: int
    window_index: int
    peaks: tuple[float, float, float]
    switches: int
    steps: int
    failsafe_steps: int
    end_stamp_ns: int
    omega_rad_s: float
    amplitude_m: float

    def as_data(self) -> list[float]:
        return [float(self.segment_index), float(self.window_index), *self.peaks, float(self.switches),
                float(self.steps), float(self.failsafe_steps), float(self.end_stamp_ns),
                self.omega_rad_s, self.amplitude_m]


class _PeakStepper(PlantStepper):
    """PlantStepper that also returns the continuous maxima inside the control period.

    Same integration as :meth:`PlantStepper.step` (``record=True`` on the engine): the
    maxima of |x1''|, |x1 - x2|, |x2 - x3| are taken at every segment end (both one-sided
    limits at switching instants) and, where a quantity's derivative changes sign inside
    a segment, at the extremum of its cubic Hermite interpolant (error O(dt^4);
    :func:`saq_plant.model.peaks.hermite_peaks`).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # mode -> (forms^T, d/dt forms^T) of x1'', z, tire deflection (3 columns each)
        self._forms_cache: dict[int, tuple[Any, np.ndarray, np.ndarray]] = {}

    def set_excitation(self, omega_rad_s: float, amplitude_m: float) -> None:
        super().set_excitation(omega_rad_s, amplitude_m)
        if not self._systems:
            self._forms_cache.clear()

    def _forms(self, system: Any, mode: Any) -> tuple[np.ndarray, np.ndarray]:
        hit = self._forms_cache.get(id(mode))
        if hit is not None and hit[0] is mode:
            return hit[1], hit[2]
        F = np.vstack(peak_forms(system, mode))
        FT, DFT = np.ascontiguousarray(F.T), np.ascontiguousarray((F @ mode.M).T)
        self._forms_cache[id(mode)] = (mode, FT, DFT)
        return FT, DFT

    def step_peaks(self, y: np.ndarray, cmd: DamperCommand) -> tuple[np.ndarray, float, float, list[float], int]:
        key, system, sim, y_in, signs = self.start(y, cmd)
        fast = self._fast_step(system, sim, y_in, signs)
        if fast is not None:
            # No guard changes sign over the period: one exact propagator product, the
            # same arithmetic as the engine's grid step (Simulator.run_steps).
            mode, y_out = fast
            segments: Any = ((mode, (0.0, self.step_s), np.array((y_in, y_out))),)
            n_events = 0
        else:
            res = sim.run_steps(y_in, signs, record=True, want_jacobian=False)
            signs = res.signs_end
            mode = system.mode(signs)
            y_out = res.y_end
            segments = [(seg.mode, seg.times, seg.states) for seg in res.segments]
            n_events = res.n_events
        self.finish(key, signs, y_out)
        peaks = hermite_peaks(segments, lambda seg_mode: self._forms(system, seg_mode))
        force = float(mode.forces[0] @ y_out)
        acc = float(mode.M[V1] @ y_out)
        return y_out, force, acc, peaks, n_events

    @staticmethod
    def _fast_step(system: Any, sim: Any, y: np.ndarray, signs: tuple[int, ...]) -> tuple[Any, np.ndarray] | None:
        """(mode, y_end) when the control period is one grid step without any guard crossing."""
        if system.n_steps != 1:
            return None
        mode = system.mode(signs)
        y_end = mode.powers[1] @ y
        if sim.first_violation(mode, signs, y, y_end[None, :]) is not None:
            return None
        return mode, y_end


class PlantCore:
    """The plant without ROS: state, actuator, windows, fail-safe bookkeeping."""

    def __init__(self, config: PlantConfig) -> None:
        self.config = config
        self.stepper = _PeakStepper(config.params, config.control_period_s, capacity=config.capacity)
        self.actuator = Actuator(config.switch_steps)
        self.y = PlantStepper.initial_state(0.0)
        self.k = 0  # control period index; t = k * dt
        self.segment_index = -1
        self.window_index = 0
        self.window_len = 0
        self._win_steps = 0
        self._win_peaks = [0.0, 0.0, 0.0]
        self._win_fs = 0
        self._win_switch0 = 0
        self.last_force = 0.0
        self.last_acc = 0.0
        self.failsafe_steps_total = 0
        self.split_periods = 0  # periods with a switch inside (predicted switch timing)
        self._sub_steppers: dict[int, _PeakStepper] = {}  # q -> stepper over q dt / SWITCH_SUBSTEPS

    @property
    def stamp_ns(self) -> int:
        return self.k * self.config.period_ns

    def sample(self) -> StepSample:
        y = self.y
        A, w = self.stepper.amplitude, self.stepper.omega
        return StepSample(self.stamp_ns, y.copy(), self.last_acc, self.last_force, A * y[S], A * w * y[C])

    def start_segment(self, index: int, omega_rad_s: float, amplitude_m: float, phase_rad: float) -> None:
        """New excitation from the next control period on (state kept, phase set)."""
        self.stepper.set_excitation(omega_rad_s, amplitude_m)
        for sub in self._sub_steppers.values():
            sub.set_excitation(omega_rad_s, amplitude_m)
        self.y[S], self.y[C], self.y[ONE] = math.sin(phase_rad), math.cos(phase_rad), 1.0
        self.segment_index = int(index)
        self.window_index = 0
        self.window_len = max(1, int(math.ceil(2 * math.pi / omega_rad_s / self.config.control_period_s))) if omega_rad_s > 0 else 0
        self._reset_window()
        # acceleration at the segment start with the new base position
        self.last_acc = self.last_acc

    def _reset_window(self) -> None:
        self._win_steps = 0
        self._win_peaks = [0.0, 0.0, 0.0]
        self._win_fs = 0
        self._win_switch0 = self.actuator.switches

    def _sub_stepper(self, q: int) -> _PeakStepper:
        sub = self._sub_steppers.get(q)
        if sub is None:
            dt = self.config.control_period_s
            sub = _PeakStepper(self.config.params, q * dt / SWITCH_SUBSTEPS, capacity=self.config.capacity)
            sub.set_excitation(self.stepper.omega, self.stepper.amplitude)
            self._sub_steppers[q] = sub
        sub.forget_signs()  # start from the state's own signs (another stepper ran before)
        return sub

    def _split_step(self, first: DamperCommand, second: DamperCommand, q: int) -> tuple[np.ndarray, float, float, list[float]]:
        """One control period with the damper switched from ``first`` to ``second`` at
        q dt / SWITCH_SUBSTEPS: two exact sub-steps, maxima over both."""
        ya, _, _, pa, _ = self._sub_stepper(q).step_peaks(self.y, first)
        y, force, acc, pb, _ = self._sub_stepper(SWITCH_SUBSTEPS - q).step_peaks(ya, second)
        self.stepper.forget_signs()  # its remembered signs are not this state's
        return y, force, acc, [max(a, b) for a, b in zip(pa, pb)]

    def advance(self, cmd: DamperCommand, *, failsafe: bool = False,
                switch: tuple[float, DamperCommand] | None = None) -> WindowReport | None:
        """Integrate one control period under ``cmd`` (through the actuator).

        ``switch`` = (after_s, next command): the damper changes to the next command
        inside the period, at ``after_s`` rounded to dt / SWITCH_SUBSTEPS -- only with an
        instant actuator (a shutter that needs ``switch_time_s`` ignores it).
        """
        realised = self.actuator.serve(cmd)
        q = 0
        if switch is not None and self.actuator.switch_steps == 0 and realised is cmd:
            q = int(round(switch[0] / self.config.control_period_s * SWITCH_SUBSTEPS))
            if not 0 < q < SWITCH_SUBSTEPS or _setting_key(switch[1]) == _setting_key(cmd):
                q = 0
        if q:
            y, force, acc, peaks = self._split_step(realised, switch[1], q)  # type: ignore[index]
            self.actuator.current = switch[1]  # type: ignore[index]
            self.actuator.switches += 1
            self.split_periods += 1
        else:
            y, force, acc, peaks, _ = self.stepper.step_peaks(self.y, realised)
        self.y = y
        self.last_force, self.last_acc = force, acc
        self.k += 1
        if failsafe:
            self.failsafe_steps_total += 1
        if self.window_len <= 0 or self.segment_index < 0:
            return None
        wp = self._win_peaks
        for q in (0, 1, 2):
            if peaks[q] > wp[q]:
                wp[q] = peaks[q]
        self._win_steps += 1
        self._win_fs += int(failsafe)
        if self._win_steps < self.window_len:
            return None
        rep = WindowReport(
            self.segment_index, self.window_index, tuple(float(p) for p in self._win_peaks),
            self.actuator.switches - self._win_switch0, self._win_steps, self._win_fs,
            self.stamp_ns, self.stepper.omega, self.stepper.amplitude,
        )
        self.window_index += 1
        self._reset_window()
        return rep


# ----------------------------------------------------------------------------- ROS


class PlantNode(Node):
    """ROS 2 wrapper around :class:`PlantCore`; see the module docstring."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_plant", tap: RecorderTap | None = None) -> None:
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [],
                         automatically_declare_parameters_from_overrides=False)
        values = declare_and_read(self, PLANT_PARAMETERS)
        self.config = PlantConfig.from_values(values)
        self.core = PlantCore(self.config)
        q = lockstep_qos()
        self._send_clock = raw_sender(self.create_publisher(Clock, TOPIC_CLOCK, q), tap)
        self._send_imu = raw_sender(self.create_publisher(Imu, TOPIC_IMU, q), tap)
        self._send_meas = raw_sender(self.create_publisher(JointState, TOPIC_MEASUREMENTS, q), tap)
        self._send_js = raw_sender(self.create_publisher(JointState, TOPIC_JOINT_STATES, q), tap)
        self._pub_peaks = self.create_publisher(Float64MultiArray, TOPIC_PERIOD_PEAKS, q)
        self.create_subscription(Float64MultiArray, TOPIC_DAMPER_CMD, self._on_cmd, q, raw=True)
        self.create_subscription(Float64MultiArray, TOPIC_EXCITATION, self._on_excitation, excitation_qos())
        self._failsafe_cmd = self.config.failsafe_command()
        self._decode = CommandDecoder(self.config.damper_model, self._failsafe_cmd)
        self._controlled = False  # a controller has answered at least once
        self.first_step_perf: float | None = None  # perf_counter() of the first lockstep step
        self.in_failsafe = False
        self.failsafe_entries = 0
        self._waiting_sweep = False
        self._held_cmd: tuple[float, ...] | None = None  # command that arrived while the sweep decided
        self._sweep_timeout_logged = False
        self._pending_segment: tuple[int, float, float, float] | None = None
        self._last_progress = time.monotonic()
        self._last_publish = 0.0
        # Message templates: every period's messages are packed into the CDR bytes of a
        # fixed layout (saq_plant.cdr: decodes like rclpy's serializer, 5-8x faster)
        self._m_peaks = Float64MultiArray()
        n_peaks = len(PERIOD_PEAKS_FIELDS)
        self._m_peaks.layout.dim = [MultiArrayDimension(label=PERIOD_PEAKS_LABEL, size=n_peaks, stride=n_peaks)]
        meas = JointState(name=list(MEASUREMENT_CHANNELS))
        meas.position = [0.0] * len(MEASUREMENT_CHANNELS)
        meas.velocity = [0.0] * len(MEASUREMENT_CHANNELS)  # kept filled (saq_plant.protocol)
        meas.effort = [0.0] * len(MEASUREMENT_CHANNELS)
        self._lay_meas = FixedLayout(meas, ("header.stamp", "position"))
        self._lay_clock = FixedLayout(Clock(), ("clock",))
        imu = Imu()
        imu.orientation.w = 0.0
        imu.orientation_covariance[0] = -1.0
        self._lay_imu = FixedLayout(imu, ("header.stamp", "linear_acceleration.z"))
        js = JointState(name=list(JOINT_NAMES))
        n = len(JOINT_NAMES)
        js.position, js.velocity, js.effort = [0.0] * n, [0.0] * n, [0.0] * n
        self._lay_js = FixedLayout(js, ("header.stamp", "position", "velocity", "effort"))
        period = min(self.config.republish_s, self.config.failsafe_timeout_s / 4.0, 0.05)
        self._watchdog = self.create_timer(period, self._on_watchdog)
        self._failsafe_timer = None
        self._publish(full=True)
        self.get_logger().info(
            f"plant {self.config.params.name}: dt={self.config.control_period_s:g} s, "
            f"switch time {self.config.switch_time_s:g} s, fail-safe {self.config.failsafe_mode} "
            f"after {self.config.failsafe_timeout_s:g} s")

    # -- publishing -------------------------------------------------------------
    def _publish(self, *, full: bool | None = None) -> None:
        """One lockstep message (``/saq/measurements``) every period; the state topics
        ``/clock``, ``/saq/imu``, ``/saq/joint_states`` every ``publish_every`` periods."""
        core = self.core
        y = core.y
        stamp_ns = core.stamp_ns
        acc = float(core.last_acc)
        x3 = core.stepper.amplitude * y[S]
        self._send_meas(self._lay_meas.pack(
            stamp_ns, (float(y[X1] - y[X2]), float(y[X2] - x3), float(y[V1] - y[V2]), acc, float(y[V1]))))
        if full is None:
            full = core.k % self.config.publish_every == 0
        if full:
            self._send_clock(self._lay_clock.pack(stamp_ns))
            self._send_imu(self._lay_imu.pack(stamp_ns, acc))
            st = core.stepper
            self._send_js(self._lay_js.pack(
                stamp_ns, (float(y[X1]), float(y[X2]), float(x3)),
                (float(y[V1]), float(y[V2]), float(st.amplitude * st.omega * y[C])),
                (float(core.last_force), 0.0, 0.0)))
        self._last_publish = time.monotonic()

    # -- callbacks ---------------------------------------------------------------
    def _on_cmd(self, raw: bytes) -> None:
        data = read_float64_array(raw)
        if len(data) < 4 or int(data[3]) != self.core.stamp_ns:
            return  # stale or duplicate
        if self._waiting_sweep:
            # The sweep holds the plant at a window boundary: keep the answer and step as
            # soon as the sweep has decided (``_on_excitation``), not at the next re-send.
            self._held_cmd = data
            return
        self._on_cmd_data(data)

    def _on_cmd_data(self, data: tuple[float, ...]) -> None:
        cmd, switch = self._decode(data)
        if self.in_failsafe:
            self.in_failsafe = False
            self.get_logger().info(f"commands back at t={self.core.stamp_ns * 1e-9:.3f} s: control resumed")
        if not self._controlled:
            self._controlled = True
            self.first_step_perf = time.perf_counter()
        self._step(cmd, failsafe=False, switch=switch)

    def _step(self, cmd: DamperCommand, *, failsafe: bool, switch: tuple[float, DamperCommand] | None = None) -> None:
        if self._pending_segment is not None:
            self._apply_segment()
        rep = self.core.advance(cmd, failsafe=failsafe, switch=switch)
        self._last_progress = time.monotonic()
        if rep is not None:
            self._waiting_sweep = True
        try:
            self._publish()
            if rep is not None:
                self._m_peaks.data = rep.as_data()
                self._pub_peaks.publish(self._m_peaks)
        except RCLError:
            if self.context.ok():
                raise
            # the context was shut down (SIGINT/SIGTERM) under this callback

    def _apply_segment(self) -> None:
        idx, w, a, ph = self._pending_segment  # type: ignore[misc]
        self._pending_segment = None
        if idx < 0 or a <= 0.0 or w <= 0.0:
            self.core.start_segment(-1, max(w, 1.0), 0.0, ph)
            self.core.segment_index = -1
        else:
            self.core.start_segment(idx, w, a, ph)

    def _on_excitation(self, msg: Any) -> None:
        data = msg.data
        if len(data) < 4:
            return
        w, a, idx, ph = float(data[0]), float(data[1]), int(data[2]), float(data[3])
        if idx != self.core.segment_index or idx < 0:
            self._pending_segment = (idx, w, a, ph)
        self._waiting_sweep = False
        self._last_progress = time.monotonic()
        if self._pending_segment is not None and not self._controlled:
            self._apply_segment()
        held, self._held_cmd = self._held_cmd, None
        if held is not None and int(held[3]) == self.core.stamp_ns:
            self._on_cmd_data(held)

    def _on_watchdog(self) -> None:
        now = time.monotonic()
        idle = now - self._last_progress
        if self._waiting_sweep:
            if idle > self.config.failsafe_timeout_s:
                if not self._sweep_timeout_logged:
                    self.get_logger().warning("sweep did not answer a window report: going on without it")
                    self._sweep_timeout_logged = True
                self._waiting_sweep = False
            return
        if self._controlled and not self.in_failsafe and idle > self.config.failsafe_timeout_s:
            self.in_failsafe = True
            self.failsafe_entries += 1
            if self.failsafe_entries == 1:
                self.get_logger().warning(
                    f"no damper command for {idle:.2f} s (timeout {self.config.failsafe_timeout_s:g} s) at "
                    f"t={self.core.stamp_ns * 1e-9:.3f} s: FAIL-SAFE damper '{self.config.failsafe_mode}', sim time goes on")
            if self._failsafe_timer is None:
                self._failsafe_timer = self.create_timer(self.config.control_period_s, self._on_failsafe_tick)
        if now - self._last_publish > self.config.republish_s and not self.in_failsafe:
            try:
                self._publish()  # re-send the unanswered measurements (discovery, lost controller)
            except RCLError:
                if self.context.ok():
                    raise

    def _on_failsafe_tick(self) -> None:
        if self.in_failsafe and not self._waiting_sweep:
            self._step(self._failsafe_cmd, failsafe=True)


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_plant plant [--ros-args --params-file plant.yaml]``."""
    return run_node(PlantNode, args, "plant")
