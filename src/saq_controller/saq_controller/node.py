"""Controller node: an SA law of Table 2.1 running on what the rig measures (§4.2).

Input (one message per control period, stamped with the plant's sample time):
``/saq/measurements`` -- what the rig of §4.2 measures: suspension deflection
z = x1 - x2 and tire deflection (LVDTs), relative velocity vr = x1' - x2' (LVT) and the
sprung-mass acceleration x1'' (accelerometer; also on the decimated ``/saq/imu`` for
viewers).  One message each way per period keeps the lockstep exchange at one DDS round
trip (docs/ros-interface.md, "Topics").

The absolute sprung velocity v1 that sky-hook laws need (types 1, 2, 2*, 3) comes from
``v1_source``: ``state`` -- the plant's exact x1' (fifth measurement channel,
``sprung_velocity``), as in the analytical model of Chapter 3 -- or ``accelerometer``:
it is *not* measured on the rig, and is obtained by integrating the accelerometer with the
trapezoidal rule between successive samples, v1[k] = v1[k-1] + (a[k-1] + a[k]) dt / 2,
optionally through a leaky integrator (first-order high-pass of the integral with
corner ``v1_leak_hz``; 0 = pure integration, the default: in simulation the plant
starts at rest -- and says so on each restart from rest (the ``from_rest`` entry of
``/saq/measurements``), where every estimate restarts -- and the integral is exact but for the acceleration jumps at switching
instants, which ``predicted`` switch timing accounts for).  Optional first-order low-pass filters on every input
(thesis recommendation 5, ``input_filter_hz``; 0 = off, the default).

Switch timing of on-off laws (``switch_timing``):

* ``sampled``: the stage decided at a sample holds for the whole control period (a
  plain zero-order-hold controller), so a switch comes up to one period late: errors
  of order omega dt in the peaks (about 3 % for type 2* at 30 rad/s and 1 kHz).
* ``predicted`` (default, except with the ``rig`` preset, whose 180 ms shutter makes it
  moot): the controller extrapolates each factor of its condition function Phi
  (Table 2.1) to first order -- x1' with the accelerometer, z with vr, vr with its
  backward difference -- and when one reaches zero inside the coming period it sends
  the switch instant with the next stage; the plant changes the damper there, on the
  grid dt / ``saq_plant.model.stepper.SWITCH_SUBSTEPS`` (64), to which the controller rounds.
  It also integrates x1'' knowing the force steps it commanded: a step DeltaF at time
  tau in the period makes x1'' jump by -DeltaF/m1 (Eq. 2.7), and the trapezoidal rule,
  which assumes continuity, is corrected by -DeltaF/m1 (dt/2 - tau); the change of
  dF/dt at tau (a kink of x1'') is corrected to second order (``_step_correction``).
  Both assume an instant actuator.  Measured (chalasani, 1 kHz, type 2* at 30 rad/s):
  window peaks within 0.06 % of the ideal engine, against 1.1-4.6 % with ``sampled``.
  Continuous laws (types 1, 3) hold, with ``predicted``, the force demanded at the
  middle of the coming period (F* at the signals extrapolated by dt/2), which removes
  the hold's mean delay of dt/2 (type 3 at 8.16 rad/s: 0.5 % -> 0.001 %); where the
  extrapolated F* changes sign inside the period, the command changes there (on the
  grid), each part holding its own mid value, so that the device's sign test
  (F* vr > 0) sees the right sign on both sides.

Output: ``/saq/damper_cmd`` (``saq_plant.shared.protocol``): ``[mode, coefficient, force, seq]``
with ``seq`` = the stamp (ns) of the measurement answered, which the plant uses for the
lockstep; with ``predicted`` switch timing an on-off law appends
``[switch_after_s, next_mode, next_coefficient]`` (``switch_after_s`` = -1: no switch
inside the period).  Continuous laws (types 1, 3) send the unclipped active force F* (mode 3); the
semi-active device delivers it only while it dissipates and locks up otherwise (§2.5,
Eq. 2.16).  Variable-coefficient laws (ADD, SH-ADD, PDD, clipped LQR:
``saq_controller.laws.clipped``) send the clipped force itself (mode 3; F vr >= 0 by
construction), held at its mid-period value like the continuous laws; the active
LQR sends mode 4 (``ACTIVE``), delivered at any sign.  The tire deflection zt (the
second channel) is a law signal too (the LQR laws), its rate a backward difference.
On-off laws and passive send the viscous coefficient of the current stage
(mode 1 on, 0 off, 2 passive) or, with Table A.4 damper models, the firm/soft/normal
setting (same mode codes, coefficient 0).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import Any

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from saq_plant.model.params import DEFAULT_PRESET
from saq_plant.shared.cdr import read_joint_state_position
from saq_plant.shared.parameters import defaults, with_defaults
from saq_plant.shared.protocol import (MEASUREMENT_FROM_REST, MODE_OF_SETTING, NO_SWITCH, PLANT_MEASUREMENT_NAMES,
                                       SWITCH_SUBSTEPS, TOPIC_DAMPER_CMD, TOPIC_MEASUREMENTS, DamperMode)
from saq_plant.shared.ros_support import command_layout, declare_and_read, warn_undeclared_overrides, lockstep_qos, raw_sender, run_node

from saq_controller.laws import LAWS, Law, LawChoice, law_class

_FORCE = float(DamperMode.FORCE)  # a plain float in the 1 kHz command lists
_ACTIVE = float(DamperMode.ACTIVE)
_PAIR = float(DamperMode.FORCE_PAIR)
_FROM_REST = PLANT_MEASUREMENT_NAMES.index(MEASUREMENT_FROM_REST)  # position of the plant's flag


__all__ = ["ControllerConfig", "ControllerCore", "ControllerNode", "CONTROLLER_PARAMETERS", "main"]

_NAN = float("nan")
RCLError = _rclpy.RCLError

#: The controller node's ROS parameters (``saq_plant.shared.parameters``; the law's gains are
#: declared after the law is read, ``law_parameters``): declared from this table, and
#: ``ControllerConfig`` takes its defaults from it.
CONTROLLER_PARAMETERS: dict[str, tuple[type, Any, str, tuple[float, float] | None]] = {
    "law": (str, "passive", f"SA law: {', '.join(LAWS)} (saq laws lists each with its gains)", None),
    "preset": (str, DEFAULT_PRESET, "parameter set whose m1 and w1 scale the gains (c = 2 zeta w1 m1)", None),
    "m1_kg": (float, 0.0, "sprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "k1_N_m": (float, 0.0, "suspension stiffness (N/m); 0 = preset value", (0.0, 1.0e8)),
    "m2_kg": (float, 0.0, "unsprung mass (kg); 0 = preset value", (0.0, 1.0e5)),
    "k2_N_m": (float, 0.0, "tire stiffness (N/m); 0 = preset value (the LQR laws' design model)", (0.0, 1.0e9)),
    "damper": (str, "", "Table A.4 damper models: '' (viscous) or firm/normal/soft, for the laws that take them "
               "(saq laws)", None),
    "capacity": (float, 1.0, "Table A.4 damper capacity scale", (0.01, 1.0)),
    "input_filter_hz": (float, 0.0, "first-order low-pass on every input (Hz); 0 = off", (0.0, 1.0e5)),
    "v1_leak_hz": (float, 0.0, "corner of the leaky accelerometer integrator (Hz); 0 = pure trapezoidal", (0.0, 100.0)),
    "v1_source": (str, "", "x1' of the laws: 'state' (the plant's sprung_velocity channel) or 'accelerometer' "
                  "(integrated x1''); '' = the preset's hardware (accelerometer on the rig)", None),
    "switch_timing": (str, "", "'predicted': on-off laws switch inside the period at the extrapolated zero of Phi, "
                      "force laws hold F* of mid-period; 'sampled': plain zero-order hold; '' = the preset's "
                      "hardware (sampled with the rig's 180 ms damper)", None),
}
_DEFAULTS = defaults(CONTROLLER_PARAMETERS)


def law_parameters(law: type[Law]) -> dict[str, tuple[type, Any, str, tuple[float, float] | None]]:
    """The gain parameters of ``law``, declared after ``law`` is read: each with the law's
    default and range from the registry, so ``ros2 param get`` shows the value in use."""
    return {g.name: (float, g.default, f"{g.symbol} ({g.unit}) of {law.name}: {g.help}", (g.low, g.high))
            for g in law.gain_schema}


@dataclass(frozen=True)
class ControllerConfig:
    law: Law
    law_name: str
    table_dampers: bool = False
    input_filter_hz: float = _DEFAULTS["input_filter_hz"]
    v1_leak_hz: float = _DEFAULTS["v1_leak_hz"]
    switch_timing: str = "predicted"  # resolved: the parameter's '' means the preset's hardware
    m1_kg: float = 0.0  # sprung mass: force steps -> x1'' steps (predicted timing, accelerometer x1')
    m2_kg: float = 0.0  # unsprung mass: force steps -> steps of vr' (likewise)
    v1_source: str = "state"  # resolved likewise

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "ControllerConfig":
        """From ROS parameter values (or any mapping: missing keys take their defaults from
        ``CONTROLLER_PARAMETERS``); the law's gains under their registry names."""
        from saq_plant.model.params import ParameterError, V1_SOURCES, SWITCH_TIMINGS, hardware_profile, preset

        values = with_defaults(CONTROLLER_PARAMETERS, values)  # the gains given stay as they are
        name = str(values["preset"])
        base = preset(name)  # ParameterError naming ``preset`` if unknown
        m1 = float(values["m1_kg"]) or base.m1_kg
        k1 = float(values["k1_N_m"]) or base.k1_N_m
        m2 = float(values["m2_kg"]) or base.m2_kg
        k2 = float(values["k2_N_m"]) or base.k2_N_m
        law_cls = law_class(str(values["law"]))
        law_cls.require_graph()
        gains = {g.name: values[g.name] for g in law_cls.gain_schema if g.name in values}
        choice = LawChoice.of(law_cls.name, gains, str(values["damper"]), float(values["capacity"]))
        law = choice.build(dataclasses.replace(base, m1_kg=m1, k1_N_m=k1, m2_kg=m2, k2_N_m=k2))
        hardware = hardware_profile(name)
        timing = str(values["switch_timing"]) or hardware.switch_timing
        if timing not in SWITCH_TIMINGS:
            raise ParameterError(f"switch_timing: must be one of {', '.join(SWITCH_TIMINGS)} (got {timing!r})")
        source = str(values["v1_source"]) or hardware.v1_source
        if source not in V1_SOURCES:
            raise ParameterError(f"v1_source: must be one of {', '.join(V1_SOURCES)} (got {source!r})")
        return cls(law, law_cls.name, bool(choice.damper), float(values["input_filter_hz"]),
                   float(values["v1_leak_hz"]), timing, m1, m2, source)


class _LowPass:
    """y' = (x - y) wc, exact discretisation for a held input; passes through when off."""

    def __init__(self, hz: float) -> None:
        self.wc = 2.0 * math.pi * hz
        self.y: float | None = None

    def __call__(self, x: float, dt: float) -> float:
        if self.wc <= 0.0:
            return x
        if self.y is None or dt <= 0.0:
            self.y = x
        else:
            self.y += (x - self.y) * (1.0 - math.exp(-self.wc * dt))
        return self.y


class ControllerCore:
    """The control law on measured signals, without ROS: one call per control period."""

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        self.law = config.law
        self.restart()
        self._leak = 2.0 * math.pi * config.v1_leak_hz
        self._v1_from_state = config.v1_source == "state"
        self._predict = config.switch_timing == "predicted" and config.law.kind.timing == "switch"
        # the integrated x1' accounts for the force steps it commands (needs m1, m2)
        self._correct_steps = self._predict and not self._v1_from_state and config.m1_kg > 0.0
        # continuous laws: hold the force demanded at the middle of the coming period
        self._lead = config.switch_timing == "predicted" and config.law.kind.timing == "lead"
        # the hybrid: both parts can act at once, one on each side of vr = 0 (force pairs)
        self.two_sided = config.law.two_sided()

    def restart(self) -> None:
        """Forget every estimate (the integrated x1', the input filters, the previous
        sample of the finite-difference rates): the car is at rest, as at the start
        (``/saq/measurements``' ``from_rest`` flag, ``saq_plant.shared.protocol``)."""
        self.v1 = 0.0
        self._a_prev: float | None = None
        self._t_prev: int | None = None
        self._vr_prev: float | None = None
        self._zt_prev: float | None = None
        self._dt_prev: float | None = None
        self._filters = [_LowPass(self.config.input_filter_hz) for _ in range(5)]
        self._dv1_pending = 0.0  # correction of the coming trapezoidal step (force steps commanded)
        self._spec_end: Any = None  # force spec in effect at the end of the last period

    def signals(self, stamp_ns: int, z: float, vr: float, acc: float, v1: float | None = None,
                zt: float = 0.0) -> dict[str, float]:
        """Law signals from one sample; ``v1``: the measured x1' (``v1_source`` state);
        ``zt``: the tire deflection (LVDT)."""
        dt = 0.0 if self._t_prev is None else (stamp_ns - self._t_prev) * 1e-9
        fz, fvr, facc, fv1, fzt = self._filters
        z, vr, acc, zt = fz(z, dt), fvr(vr, dt), facc(acc, dt), fzt(zt, dt)
        if self._v1_from_state and v1 is not None:
            self.v1 = fv1(v1, dt)
        elif self._a_prev is not None and dt > 0.0:
            self.v1 += 0.5 * (self._a_prev + acc) * dt + self._dv1_pending  # trapezoidal integration of x1''
            if self._leak > 0.0:
                self.v1 *= math.exp(-self._leak * dt)
        self._dv1_pending = 0.0
        vr_rate = (vr - self._vr_prev) / dt if self._vr_prev is not None and dt > 0.0 else None
        zt_rate = (zt - self._zt_prev) / dt if self._zt_prev is not None and dt > 0.0 else None
        self._a_prev, self._t_prev, self._vr_prev, self._zt_prev = acc, stamp_ns, vr, zt
        if dt > 0.0:
            self._dt_prev = dt
        # every signal of saq_plant.model.signals.SIGNALS: x2' = x1' - vr (estimate plus LVT)
        out = {"z": z, "vr": vr, "v1": self.v1, "v2": self.v1 - vr, "zt": zt, "acc": acc}
        if vr_rate is not None:
            out["vr_rate"] = vr_rate
        if zt_rate is not None:
            out["zt_rate"] = zt_rate
        return out

    @staticmethod
    def signal_rates(sig: Mapping[str, float]) -> dict[str, float | None]:
        """d/dt of each law signal from one sample: z' = vr, x1'' from the accelerometer,
        vr' and zt' from the backward differences of vr and zt (None before the second
        sample), and x2'' = x1'' - vr'."""
        vr_rate = sig.get("vr_rate")
        return {"v1": sig["acc"], "z": sig["vr"], "vr": vr_rate,
                "v2": None if vr_rate is None else sig["acc"] - vr_rate, "zt": sig.get("zt_rate")}

    def _stage(self, on: bool) -> tuple[Any, float, float]:
        """(force spec, mode code, coefficient) of the law's stage ``on``."""
        law = self.law
        spec = law.force_spec(on)
        code = float(law.kind.mode_code(on))
        if spec.damper is not None:
            label = str(getattr(spec.damper, "label", "")).split("@")[0]
            return spec, float(MODE_OF_SETTING.get(label, code)), 0.0
        return spec, code, float(spec.linear.get("vr", 0.0))

    def _crossing(self, sig: dict[str, float], dt: float) -> float | None:
        """First zero of a factor of Phi inside (0, dt), each extrapolated to first order,
        rounded to the plant's switching grid q dt / SWITCH_SUBSTEPS (0 <= q <= 64)."""
        rates = self.signal_rates(sig)
        best = None
        for name in self.law.factors:
            value, rate = sig[name], rates.get(name)
            if rate is None or value * rate >= 0.0:
                continue
            t = -value / rate
            if t < dt and (best is None or t < best):
                best = t
        if best is None:
            return None
        return round(best / dt * SWITCH_SUBSTEPS) * dt / SWITCH_SUBSTEPS  # 0 or dt at the grid's ends

    @classmethod
    def _ahead(cls, sig: dict[str, float], t: float) -> dict[str, float]:
        """The law signals ``t`` seconds after the sample, to first order with the rates
        of :meth:`signal_rates` (a rate not known yet extrapolates nothing)."""
        rates = cls.signal_rates(sig)
        return {name: sig[name] + (rates[name] or 0.0) * t for name in rates}

    def _force_command(self, spec: Any, sig: dict[str, float], dt: float, seq: float) -> list[float]:
        """Continuous law, predicted timing: F* extrapolated to first order over the coming
        period; held at its mid-period value, or -- when F* changes sign inside the period
        -- at the mid values of the two parts, with the change at the zero (on the grid)."""

        def force_at(t: float) -> float:
            return float(spec.evaluate(self._ahead(sig, t)))

        f0, f1 = force_at(0.0), force_at(dt)
        if f0 * f1 < 0.0:
            q = round(f0 / (f0 - f1) * SWITCH_SUBSTEPS)
            if 0 < q < SWITCH_SUBSTEPS:
                tau = q * dt / SWITCH_SUBSTEPS
                return [_FORCE, 0.0, force_at(0.5 * tau), seq, tau, _FORCE, force_at(0.5 * (tau + dt))]
        return [_FORCE, 0.0, force_at(0.5 * dt), seq, NO_SWITCH, _FORCE, 0.0]

    def _step_correction(self, before: Any, after: Any, at: dict[str, float], vr_rate: float,
                         tau: float, dt: float) -> float:
        """Error of the trapezoidal x1' step over a period in which the stage changes from
        ``before`` to ``after`` at ``tau`` (state ``at``), to second order.

        Eq. 2.7, m1 x1'' = -K1 z - F: the force step dF makes x1'' jump by -dF/m1
        (trapezoid error -dF/m1 (dt/2 - tau)), and the change of dF/dt -- both the
        coefficient and vr' change, vr' by -dF (1/m1 + 1/m2) -- makes x1'' kink by
        -d(F')/m1 (trapezoid error -kink tau (dt - tau) / 2).
        """
        m1, m2 = self.config.m1_kg, self.config.m2_kg
        jump = after.evaluate(at) - before.evaluate(at)
        out = -jump / m1 * (0.5 * dt - tau)
        if m2 > 0.0:
            h = 1e-6 * max(abs(at["vr"]), 1e-3)
            up, down = dict(at, vr=at["vr"] + h), dict(at, vr=at["vr"] - h)
            slope_b = (before.evaluate(up) - before.evaluate(down)) / (2 * h)  # dF/dvr
            slope_a = (after.evaluate(up) - after.evaluate(down)) / (2 * h)
            vr_rate_after = vr_rate - jump * (1.0 / m1 + 1.0 / m2)
            kink = -(slope_a * vr_rate_after - slope_b * vr_rate) / m1
            out -= kink * tau * (dt - tau) / 2.0
        return out

    def command(self, stamp_ns: int, z: float, vr: float, acc: float, v1: float | None = None,
                zt: float = 0.0) -> list[float]:
        """``/saq/damper_cmd`` data for the sample at ``stamp_ns`` (``v1``: measured x1',
        used with ``v1_source`` state; without it x1' is integrated from ``acc``; ``zt``:
        the tire deflection)."""
        sig = self.signals(stamp_ns, z, vr, acc, v1, zt)
        return self.law.kind.message(self, sig, float(stamp_ns))

    # -- the messages a law kind builds (``saq_controller.laws.kinds.LawKind.message``) --

    def active_message(self, sig: dict[str, float], seq: float) -> list[float]:
        """An actuator's force F* (at mid-period with predicted timing)."""
        spec = self.law.force_spec(True)
        dt = self._dt_prev
        at = sig if not self._lead or dt is None else self._ahead(sig, 0.5 * dt)
        return [_ACTIVE, 0.0, float(spec.evaluate(at)), seq]

    def force_message(self, spec: Any, sig: dict[str, float], seq: float) -> list[float]:
        """A force command: ``spec``'s force at the sample, or with predicted timing its
        first-order extrapolation over the coming period (``_force_command``)."""
        dt = self._dt_prev
        if not self._lead or dt is None:
            return [_FORCE, 0.0, float(spec.evaluate(sig)), seq]
        return self._force_command(spec, sig, dt, seq)

    def pair_message(self, sig: dict[str, float], seq: float) -> list[float]:
        """(F+, F-) at the middle of the coming period (predicted timing) or at the sample:
        a force pair, or the plain force command when only one side acts."""
        dt = self._dt_prev
        at = sig if not self._lead or dt is None else self._ahead(sig, 0.5 * dt)
        f_up, f_down = self.law.side_forces(at)
        if f_up != 0.0 and f_down != 0.0:
            return [_PAIR, 0.0, f_up, seq, f_down]
        return [_FORCE, 0.0, f_up or f_down, seq]

    def stage_message(self, sig: dict[str, float], seq: float) -> list[float]:
        """The stage's mode code and coefficient (an orifice switched between settings),
        with the predicted switch inside the period where the timing predicts it."""
        law = self.law
        on = law.is_on(sig)
        dt = self._dt_prev
        tau = self._crossing(sig, dt) if self._predict and dt is not None else None
        if tau is not None and tau <= 0.0:
            on, tau = not on, None  # the zero lies within half a grid step: switch now
        elif tau is not None and tau >= dt:  # type: ignore[operator]
            tau = None  # ... or at the next sample
        spec, code, coeff = self._stage(on)
        if not self._predict:
            return [code, coeff, 0.0, seq]
        correct = self._correct_steps and dt is not None
        # Force steps in the coming period, for the v1 integration (module docstring).
        dv = 0.0
        if correct and self._spec_end is not None and self._spec_end != spec:
            dv -= (spec.evaluate(sig) - self._spec_end.evaluate(sig)) / self.config.m1_kg * (0.5 * dt)
        self._spec_end = spec
        if tau is None:
            self._dv1_pending = dv
            return [code, coeff, 0.0, seq, NO_SWITCH, code, coeff]
        nspec, ncode, ncoeff = self._stage(not on)
        if correct:
            dv += self._step_correction(spec, nspec, self._ahead(sig, tau), sig.get("vr_rate", 0.0), tau, dt)
        self._dv1_pending = dv
        self._spec_end = nspec
        return [code, coeff, 0.0, seq, float(tau), ncode, ncoeff]


class ControllerNode(Node):
    """ROS 2 wrapper around :class:`ControllerCore`; answers each measurement once."""

    def __init__(self, *, context: Any = None, parameter_overrides: list | None = None,
                 node_name: str = "saq_controller", tap: Any = None) -> None:
        """``tap``: in-process recording (``saq_plant.shared.ros_support.raw_sender``), one-process graph only."""
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides or [])
        values = declare_and_read(self, CONTROLLER_PARAMETERS)
        values.update(declare_and_read(self, law_parameters(law_class(str(values["law"])))))
        self.undeclared_overrides = warn_undeclared_overrides(self)
        self.config = ControllerConfig.from_values(values)
        self.core = ControllerCore(self.config)
        q = lockstep_qos()
        self._send = raw_sender(self.create_publisher(Float64MultiArray, TOPIC_DAMPER_CMD, q), tap)
        self.create_subscription(JointState, TOPIC_MEASUREMENTS, self._on_meas, q, raw=True)
        self._answered_t = -1
        self._answered_from_rest = False  # whether the answered measurement said "at rest"
        self._answered_p: tuple[float, ...] = ()  # its channels (a re-send repeats them)
        self._layouts = {n: command_layout(n) for n in (4, 5, 7)}  # packed CDR (saq_plant.shared.cdr)
        self._cmd_raw = self._layouts[4].pack((0.0, 0.0, 0.0, -1.0))  # seq -1: answers no measurement
        self.commands_sent = 0
        self._warned_no_v1 = False
        timing = f", switch timing {self.config.switch_timing}" if self.config.law.kind.switches else ""
        absolute = {"v1", "v2"} & set(self.config.law.signals)
        source = f", x1' from {self.config.v1_source}" if absolute else ""
        self.get_logger().info(f"controller: law {self.config.law_name} {self.config.law.gains()}{timing}{source}")

    def _on_meas(self, raw: bytes) -> None:
        """One measurement in, one command out (the lockstep exchange of ``saq_plant.node``).

        Raw subscription: stamp and ``position`` are read from the CDR bytes
        (``saq_plant.shared.cdr.read_joint_state_position``)."""
        t, p = read_joint_state_position(raw)
        if t < self._answered_t:
            return  # older than what was answered: a late duplicate
        from_rest = len(p) > _FROM_REST and p[_FROM_REST] == 1.0
        # a new sample -- or the plant put the car at rest at the stamp it last asked about
        # (a plant kept for a second sweep, holding there; or its first segment starting
        # at rest with a base phase, so the tire deflection is no longer the one answered
        # before the schedule): answer it afresh
        if t > self._answered_t or (from_rest and (not self._answered_from_rest or p != self._answered_p)):
            if len(p) < 4:
                self.get_logger().error(
                    f"{TOPIC_MEASUREMENTS} needs 4 channels (z, tire, vr, x1ddot): got "
                    f"{len(p)}; ignoring", throttle_duration_sec=5.0)
                return
            if len(p) < 5 and self.config.v1_source == "state" and not self._warned_no_v1:
                self._warned_no_v1 = True  # e.g. a replayed rig recording: integrate instead
                self.get_logger().warning(f"{TOPIC_MEASUREMENTS} has no sprung_velocity channel: "
                                          "v1_source state falls back to the integrated accelerometer")
            if from_rest:
                self.core.restart()  # the plant (re)started the car at rest here
            data = self.core.command(t, p[0], p[2], p[3], p[4] if len(p) >= 5 else None, p[1])
            self._cmd_raw = self._layouts[len(data)].pack(data)
            self._answered_t, self._answered_from_rest, self._answered_p = t, from_rest, p
        # t == answered: a re-sent measurement gets the same answer, no re-integration
        try:
            self._send(self._cmd_raw)
        except RCLError:
            if self.context.ok():
                raise
            return  # the context was shut down (SIGINT/SIGTERM) under this callback
        self.commands_sent += 1


def main(args: list[str] | None = None) -> int:
    """``ros2 run saq_controller controller --ros-args -p law:=type4``."""
    return run_node(ControllerNode, args, "controller")
