"""The plant without ROS: configuration, command decoding, actuator, and the core that
integrates the quarter car one control period at a time (``PlantCore``).

``saq_plant.node.PlantNode`` is the thin ROS wrapper around it; see that module's
docstring for the lockstep protocol.  The one-process graph and the tests drive the
core through the node, ``saq_sweep.analysis`` and ``saq_sweep.thesis`` tools drive the engine directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from saq_plant.model.engine import C, ONE, S, V1, X1, X2
from saq_plant.model.params import DEFAULT_PRESET, PRESETS, ParameterError, QuarterCarParams, hardware_profile, preset
from saq_plant.model.peaks import hermite_peaks, peak_forms
from saq_plant.model.stepper import FAILSAFE_KINDS, DamperCommand, PlantStepper
from saq_plant.shared.parameters import defaults, with_defaults
from saq_plant.shared.protocol import (CONTROL_PERIOD_S, CONTROL_RATE_HZ, SETTING_OF_MODE, SWITCH_SUBSTEPS, TOPIC_CLOCK,
                                       TOPIC_DIAGNOSTICS, TOPIC_IMU, TOPIC_JOINT_STATES, TOPIC_MEASUREMENTS,
                                       TOPIC_PERIOD_PEAKS, DamperCmd, DamperMode, RoadExcitation, decode_damper_cmd)

__all__ = [
    "PLANT_PARAMETERS",
    "DAMPER_MODELS", "PlantConfig", "PlantCore", "Actuator", "WindowReport", "StepSample",
    "CommandDecoder", "command_from_data", "switch_from_data",
]

DAMPER_MODELS = ("viscous", "table_a4")

#: The plant node's ROS parameters (``saq_plant.shared.parameters``): declared from this
#: table, and ``PlantConfig`` takes its defaults from it.
PLANT_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "preset": (str, DEFAULT_PRESET, "parameter set: chalasani (Table 3.1), rig (Table 4.1), vehicle (§4.5)", None),
    "m1_kg": (float, 0.0, "sprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "m2_kg": (float, 0.0, "unsprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "k1_N_m": (float, 0.0, "suspension stiffness K1 (N/m); 0 = preset value", (0.0, 1.0e8)),
    "k2_N_m": (float, 0.0, "tire stiffness K2 (N/m); 0 = preset value", (0.0, 1.0e9)),
    "friction_N": (float, 0.0, "total guide dry friction F_f of Eqs. 5.1-5.4 (N)", (0.0, 1.0e4)),
    "damper_model": (str, "viscous", "how on/off commands are realised: viscous (coefficient) or table_a4 (Nissan 300ZX settings)", None),
    "capacity": (float, 1.0, "Table A.4 damper capacity scale (Figs. 4.10-4.21)", (0.01, 1.0)),
    "integration_step_s": (float, 0.0, "max internal integration step (s); 0 = automatic (the engine splits the control period as needed)", (0.0, 0.1)),
    "control_period_s": (float, CONTROL_PERIOD_S, f"control period: one lockstep exchange (s); {CONTROL_RATE_HZ:g} Hz default", (1.0e-5, 1.0)),
    "switch_time_s": (float, -1.0, "damper switching time (s); -1 = the preset's hardware (rig 0.18 s, §4.2; else 0)", (-1.0, 10.0)),
    "failsafe_mode": (str, "normal", "damper when commands stop: normal, soft, firm (Table A.4) or passive", None),
    "failsafe_zeta": (float, 0.25, "damping ratio of the passive fail-safe coefficient", (0.0, 10.0)),
    "failsafe_timeout_s": (float, 0.5, "wall-clock time without commands before fail-safe (s)", (0.001, 3600.0)),
    "republish_s": (float, 0.05, "wall-clock interval to re-send unanswered measurements (s)", (0.001, 10.0)),
    "publish_every": (int, 10, f"publish {TOPIC_CLOCK}, {TOPIC_IMU}, {TOPIC_JOINT_STATES} every N control periods "
                      f"(1 = every period); {TOPIC_MEASUREMENTS} and {TOPIC_PERIOD_PEAKS} are never decimated",
                      (1, 1000000)),
    "real_time_factor": (float, 0.0, "sim seconds per wall second: 0 = lockstep as fast as possible; r > 0 = paced "
                         f"(1.0: wall clock), late periods reported on {TOPIC_DIAGNOSTICS}", (0.0, 100.0)),
}
_DEFAULTS = defaults(PLANT_PARAMETERS)


@dataclass(frozen=True)
class PlantConfig:
    """The plant's parameters, read once at start-up and validated (ParameterError)."""

    params: QuarterCarParams
    damper_model: str = _DEFAULTS["damper_model"]
    capacity: float = _DEFAULTS["capacity"]
    integration_step_s: float = _DEFAULTS["integration_step_s"]
    control_period_s: float = _DEFAULTS["control_period_s"]
    switch_time_s: float = 0.0  # resolved: the parameter's -1 means the preset's hardware
    failsafe_mode: str = _DEFAULTS["failsafe_mode"]
    failsafe_zeta: float = _DEFAULTS["failsafe_zeta"]
    failsafe_timeout_s: float = _DEFAULTS["failsafe_timeout_s"]
    republish_s: float = _DEFAULTS["republish_s"]
    publish_every: int = _DEFAULTS["publish_every"]
    real_time_factor: float = _DEFAULTS["real_time_factor"]  # 0: lockstep as fast as possible; r > 0: paced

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
        if not (self.real_time_factor >= 0.0 and math.isfinite(self.real_time_factor)):
            raise ParameterError(f"real_time_factor: must be >= 0 (got {self.real_time_factor!r})")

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
        return {"preset": p.name if p.name in PRESETS else DEFAULT_PRESET, "m1_kg": p.m1_kg, "m2_kg": p.m2_kg,
                "k1_N_m": p.k1_N_m, "k2_N_m": p.k2_N_m, "friction_N": p.friction_N,
                "damper_model": self.damper_model, "capacity": float(self.capacity),
                "integration_step_s": float(self.integration_step_s), "control_period_s": float(self.control_period_s),
                "switch_time_s": float(self.switch_time_s), "failsafe_mode": self.failsafe_mode,
                "failsafe_zeta": float(self.failsafe_zeta), "failsafe_timeout_s": float(self.failsafe_timeout_s),
                "republish_s": float(self.republish_s), "publish_every": int(self.publish_every),
                "real_time_factor": float(self.real_time_factor)}

    def failsafe_command(self) -> DamperCommand:
        if self.failsafe_mode == "passive":
            return DamperCommand("viscous", coefficient_Ns_m=self.params.c_from_zeta(self.failsafe_zeta))
        return DamperCommand("setting", setting=self.failsafe_mode)

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> "PlantConfig":
        """Build from a name -> value mapping (the ROS parameters; a missing one takes its
        default from ``PLANT_PARAMETERS``); validates everything."""
        v = with_defaults(PLANT_PARAMETERS, values)
        name = str(v["preset"])
        base = preset(name)  # ParameterError naming ``preset`` if unknown
        kw = {}
        for key in ("m1_kg", "m2_kg", "k1_N_m", "k2_N_m"):
            x = float(v[key])
            kw[key] = x if x > 0.0 else getattr(base, key)
        params = QuarterCarParams(**kw, friction_N=float(v["friction_N"]), name=name)
        st = float(v["switch_time_s"])
        if st < 0.0:
            st = hardware_profile(name).switch_time_s
        return cls(
            params=params,
            damper_model=str(v["damper_model"]),
            capacity=float(v["capacity"]),
            integration_step_s=float(v["integration_step_s"]),
            control_period_s=float(v["control_period_s"]),
            switch_time_s=st,
            failsafe_mode=str(v["failsafe_mode"]),
            failsafe_zeta=float(v["failsafe_zeta"]),
            failsafe_timeout_s=float(v["failsafe_timeout_s"]),
            republish_s=float(v["republish_s"]),
            publish_every=int(v["publish_every"]),
            real_time_factor=float(v["real_time_factor"]),
        )


class CommandDecoder:
    """The plant's side of the command codec: ``/saq/damper_cmd`` data -> DamperCommand.

    Fields by :func:`saq_plant.shared.protocol.decode_damper_cmd`; mode codes
    (:class:`~saq_plant.shared.protocol.DamperMode`): FORCE is a force command (ACTIVE: at any sign; FORCE_PAIR:
    one force per side of vr = 0, each clipped to dissipate), SOFT/FIRM/NORMAL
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
        self._active_code = int(DamperMode.ACTIVE)
        self._pair_code = int(DamperMode.FORCE_PAIR)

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
        if mode == self._active_code:
            return DamperCommand("active", force_N=fields.force_N)
        if mode == self._pair_code:  # a semi-active valve: each side only dissipates
            return DamperCommand("force-pair", force_N=max(0.0, fields.force_N),
                                 force_below_N=min(0.0, fields.force_below_N))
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
        if cmd.spec.instant or self.switch_steps == 0 or self.current is None:
            if self.current is not None and self.current.setting_key() != cmd.setting_key():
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
        if self._moving_to is None and cmd.setting_key() != self.current.setting_key():
            self._moving_to = cmd
            self._remaining = self.switch_steps
        elif self._moving_to is not None:
            self._moving_to = cmd if cmd.setting_key() != self.current.setting_key() else self._moving_to
        return self.current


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

    def set_base(self, base_input: str, omega_rad_s: float, amplitude_m: float) -> None:
        super().set_base(base_input, omega_rad_s, amplitude_m)
        if not self.has_cached_systems:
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
            # same arithmetic as the engine's grid step (Simulator.run_steps).  The
            # screened pair of states is the segment (a copy: ``finish`` rescales y_out).
            mode, y_out, states = fast
            segments: Any = ((mode, (0.0, self.step_s), states),)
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
    def _fast_step(system: Any, sim: Any, y: np.ndarray, signs: tuple[int, ...]
                   ) -> tuple[Any, np.ndarray, np.ndarray] | None:
        """(mode, y_end, the states (y, y_end) stacked) when the control period is one grid
        step without any guard crossing.  ``np.array`` of the pair, not ``np.vstack``:
        the same values at less than half the call's cost on this 1 kHz path."""
        if system.n_steps != 1:
            return None
        mode = system.mode(signs)
        y_end = mode.powers[1] @ y
        states = np.array((y, y_end))
        if sim.first_violation(mode, signs, states) is not None:
            return None
        return mode, y_end, states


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
        #: The road window being ridden (``start_road``), None on the shaker.
        self.road: RoadExcitation | None = None
        self._road_step = 0  # control periods into the road window

    @property
    def stamp_ns(self) -> int:
        return self.k * self.config.period_ns

    def sample(self) -> StepSample:
        y = self.y
        return StepSample(self.stamp_ns, y.copy(), self.last_acc, self.last_force, self.stepper.x3(y),
                          self.stepper.v3(y))

    def _rebase(self, x3_new: float) -> None:
        """Translate the car rigidly (x1, x2 together; velocities kept) so that the base,
        about to become ``x3_new``, does not jump: every force of Eqs. 2.7-2.8 depends
        on differences of positions only."""
        shift = x3_new - self.stepper.x3(self.y)
        self.y[X1] += shift
        self.y[X2] += shift

    def start_segment(self, index: int, omega_rad_s: float, amplitude_m: float, phase_rad: float,
                      from_rest: bool = False) -> None:
        """New excitation from the next control period on, the phase set.  ``from_rest``:
        the car starts at rest there, x = x' = 0 (the ideal engine's ``start="rest"``,
        issue 14); otherwise the state is kept (a continuous sweep; coming from a road,
        the car is translated so that the base does not jump)."""
        if from_rest:
            self.y[:] = PlantStepper.initial_state(phase_rad)
            self.last_force = self.last_acc = 0.0  # at rest on the undeflected springs, vr = 0
            for stepper in (self.stepper, *self._sub_steppers.values()):
                stepper.forget_signs()  # the state did not come out of their last step
            self.road = None
        elif self.road is not None:
            self._rebase(amplitude_m * math.sin(phase_rad))
            self.road = None
        self.stepper.set_excitation(omega_rad_s, amplitude_m)
        for sub in self._sub_steppers.values():
            sub.set_excitation(omega_rad_s, amplitude_m)
        self.y[S], self.y[C], self.y[ONE] = math.sin(phase_rad), math.cos(phase_rad), 1.0
        self.segment_index = int(index)
        self.window_index = 0
        self.window_len = max(1, int(math.ceil(2 * math.pi / omega_rad_s / self.config.control_period_s))) if omega_rad_s > 0 else 0
        self._reset_window()

    def start_road(self, window: RoadExcitation) -> None:
        """A road from the next control period on (``saq_plant.shared.protocol``, road form of
        ``/saq/excitation``): the base is linear in time between the window's samples,
        ``periods_per_sample`` control periods apart; the car is translated so that the
        base starts at the first sample without a jump (at rest at 0: at rest on it)."""
        self._rebase(window.samples_m[0])
        self.stepper.set_road()
        for sub in self._sub_steppers.values():
            sub.set_road()
        self.y[ONE] = 1.0
        self.segment_index = int(window.segment_index)
        self.window_index = 0
        self._take_road_window(window)
        self._set_road_base()  # x3 on the first sample, its first slope (published before the first step)

    def extend_road(self, window: RoadExcitation) -> bool:
        """The next window of the road being ridden; False (ignored) unless it is that
        segment's and starts at the sample the last window ended on, after that window."""
        road = self.road
        if (road is None or window.segment_index != self.segment_index or self._road_step < self.window_len
                or window.periods_per_sample != road.periods_per_sample
                or window.first_sample != road.first_sample + road.n_intervals):
            return False
        self._take_road_window(window)
        return True

    def _take_road_window(self, window: RoadExcitation) -> None:
        self.road = window
        self._road_step = 0
        self.window_len = window.n_intervals * window.periods_per_sample
        self._reset_window()

    def _set_road_base(self) -> None:
        """x3 and its slope over the coming control period: at each sample interval's
        start x3 is re-set to the sample (as ``saq_plant.model.road.ride`` re-anchors it:
        no round-off drift) and the slope is the interval's; past the window's last
        sample (the road node did not answer) the base stands still."""
        road = self.road
        j, r = divmod(self._road_step, road.periods_per_sample)  # type: ignore[union-attr]
        z = road.samples_m  # type: ignore[union-attr]
        if j >= len(z) - 1:
            self.y[C] = 0.0
            return
        if r == 0:
            self.y[S] = z[j]
        self.y[C] = (z[j + 1] - z[j]) / (road.periods_per_sample * self.config.control_period_s)  # type: ignore[union-attr]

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
            sub.set_base(self.stepper.base_input, self.stepper.omega, self.stepper.amplitude)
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
        if self.road is not None:
            self._set_road_base()
            self._road_step += 1
        realised = self.actuator.serve(cmd)
        q = 0
        if switch is not None and self.actuator.switch_steps == 0 and realised is cmd:
            q = int(round(switch[0] / self.config.control_period_s * SWITCH_SUBSTEPS))
            if not 0 < q < SWITCH_SUBSTEPS or switch[1].setting_key() == cmd.setting_key():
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
