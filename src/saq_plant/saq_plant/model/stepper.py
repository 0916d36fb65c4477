"""Plant-side integration over one control period, for the plant node (and tests).

The plant does not know the control law: it receives a *damper command* every control
period and realises it with the physical device model:

* ``viscous``: the orifice gives F = c (x1' - x2') (on-off laws, passive);
* ``setting``: a Table A.4 characteristic (firm / normal / soft) at a capacity scale;
* ``force``: a continuously controlled valve asked for the force F* (types 1 and 3).
  A semi-active device can only dissipate: it delivers F* while F* (x1' - x2') > 0 and
  nothing otherwise; at x1' - x2' = 0 it holds the masses together with whatever force
  between 0 and F* that takes -- the lock-up of §2.5 with the breakaway of Eq. 2.16,
  handled by the engine as a sliding mode.
* ``force-pair``: the same valve asked for one force on each side of x1' - x2' = 0,
  F+ >= 0 while x1' - x2' > 0 and F- <= 0 while it is < 0 (a law whose parts are clipped
  by their own conditions, e.g. the hybrid sky-hook/groundhook: both can act at once);
  at x1' - x2' = 0 it locks while the holding force lies in [F-, F+].  F+ and F- are the
  state components ``u`` and ``u2``.

The command is held over the control period (zero-order hold; F* is the state
component ``u``), and the engine's event handling resolves every discontinuity inside
the period exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from saq_plant.model.dampers import damper_model
from saq_plant.model.engine import C, NSTATE, ONE, S, U, U2, V1, DeviceKind, QuarterCarSystem, Simulator
from saq_plant.model.params import QuarterCarParams
from saq_plant.model.signals import condition_on

__all__ = ["DamperCommand", "PlantStepper", "StepOutput", "FAILSAFE_KINDS", "CommandKind", "COMMAND_KINDS"]

FAILSAFE_KINDS = ("soft", "normal", "firm", "passive")


@dataclass(frozen=True)
class DamperCommand:
    """What the controller asks of the damper for one control period."""

    kind: str = "viscous"
    coefficient_Ns_m: float = 0.0
    setting: str = ""
    force_N: float = 0.0
    force_below_N: float = 0.0  # force-pair: the force while x1' - x2' < 0 (force_N: while > 0)

    def __post_init__(self) -> None:
        if self.kind not in COMMAND_KINDS:
            raise ValueError(f"command kind must be one of {tuple(COMMAND_KINDS)} (got {self.kind!r})")
        if not math.isfinite(self.coefficient_Ns_m) or self.coefficient_Ns_m < 0.0:
            raise ValueError(f"coefficient_Ns_m must be >= 0 (got {self.coefficient_Ns_m!r})")
        if not math.isfinite(self.force_N):
            raise ValueError(f"force_N must be finite (got {self.force_N!r})")
        if not math.isfinite(self.force_below_N):
            raise ValueError(f"force_below_N must be finite (got {self.force_below_N!r})")
        COMMAND_KINDS[self.kind].check(self)

    @property
    def spec(self) -> "CommandKind":
        """The command kind's behaviour (``COMMAND_KINDS``)."""
        return COMMAND_KINDS[self.kind]

    def setting_key(self) -> tuple[Any, ...]:
        """What the actuator counts as one setting (``CommandKind.setting_key``)."""
        return COMMAND_KINDS[self.kind].setting_key(self)


@dataclass(frozen=True)
class _Spec:
    linear: dict[str, float] = field(default_factory=dict)
    damper: Any = None


@dataclass(frozen=True)
class _ViscousDevice:
    c_Ns_m: float = 0.0
    damper: Any = None
    name: str = "device"
    kind: DeviceKind = DeviceKind("passive", sliding="none", switches=False)
    factors: tuple[str, ...] = ()
    phi_sign: float = 1.0

    def force_spec(self, on: bool) -> _Spec:
        if self.damper is not None:
            return _Spec({}, self.damper)
        return _Spec({"vr": self.c_Ns_m})

    def reference_force_spec(self) -> _Spec:
        return self.force_spec(True)

    def stage_spec(self, signs: tuple[int, ...]) -> _Spec:
        return self.force_spec(condition_on(self.phi_sign, signs))


@dataclass(frozen=True)
class _ForceDevice:
    """F = u when u * vr > 0, else 0: Phi = sign(u) * vr."""

    phi_sign: float = 1.0
    name: str = "force-device"
    kind: DeviceKind = DeviceKind("continuous", sliding="lock-up")
    factors: tuple[str, ...] = ("vr",)

    def force_spec(self, on: bool) -> _Spec:
        return _Spec({"u": 1.0}) if on else _Spec({})

    def reference_force_spec(self) -> _Spec:
        return _Spec({"u": 1.0})

    def stage_spec(self, signs: tuple[int, ...]) -> _Spec:
        return self.force_spec(condition_on(self.phi_sign, signs))


@dataclass(frozen=True)
class _ForcePairDevice:
    """F = u while vr > 0, u2 while vr < 0 (u >= 0 >= u2): Phi = vr, on at both signs."""

    phi_sign: float = 1.0
    name: str = "force-pair-device"
    kind: DeviceKind = DeviceKind("continuous", sliding="lock-up")
    factors: tuple[str, ...] = ("vr",)

    def force_spec(self, on: bool) -> _Spec:
        return _Spec({"u": 1.0}) if on else _Spec({"u2": 1.0})

    def reference_force_spec(self) -> _Spec:
        return _Spec({"u": 1.0})

    def stage_spec(self, signs: tuple[int, ...]) -> _Spec:
        return self.force_spec(signs[0] > 0)


@dataclass(frozen=True)
class _ActiveDevice(_ForceDevice):
    """F = u at any sign: an actuator (the active-lqr bound).  No factors, so Table
    2.1's product rule keeps it "on" (``condition_on``)."""

    name: str = "active-device"
    kind: DeviceKind = DeviceKind("active")
    factors: tuple[str, ...] = ()


class CommandKind:
    """What the plant does with one kind of damper command (module docstring): which
    device realises it (``device_key``, ``device``), what it holds in the state's ``u`` and
    ``u2`` (``held``), whether the actuator serves it at once (``instant``: a force is
    set by the valve's current, with no shutter to move) and which commands the
    actuator counts as the same setting (``setting_key``).  A new kind is one subclass,
    added to the kinds ``COMMAND_KINDS`` is built from."""

    name: ClassVar[str] = ""
    instant: ClassVar[bool] = False

    def check(self, cmd: DamperCommand) -> None:
        """``ValueError`` for a command this kind cannot carry; the base accepts any."""

    def device_key(self, cmd: DamperCommand) -> tuple[str, Any]:
        return (self.name, 0.0)

    def device(self, value: Any, capacity: float) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def held(self, cmd: DamperCommand) -> tuple[float, float]:
        """(u, u2): the held command values in the state (zero for a coefficient)."""
        return 0.0, 0.0

    def setting_key(self, cmd: DamperCommand) -> tuple[Any, ...]:
        return (self.name, cmd.coefficient_Ns_m, cmd.setting)


class ViscousCommand(CommandKind):
    """F = c (x1' - x2'): the orifice at coefficient c (on-off laws, passive)."""

    name = "viscous"

    def device_key(self, cmd: DamperCommand) -> tuple[str, Any]:
        return ("viscous", cmd.coefficient_Ns_m)

    def device(self, value: Any, capacity: float) -> Any:
        return _ViscousDevice(c_Ns_m=value)


class SettingCommand(CommandKind):
    """A Table A.4 characteristic (firm / normal / soft) at a capacity scale."""

    name = "setting"

    def device_key(self, cmd: DamperCommand) -> tuple[str, Any]:
        return ("setting", cmd.setting)

    def device(self, value: Any, capacity: float) -> Any:
        return _ViscousDevice(damper=damper_model(value, capacity))


class ForceCommand(CommandKind):
    """A valve asked for F*: delivered while F* (x1' - x2') > 0, lock-up at vr = 0."""

    name = "force"
    instant = True

    def device_key(self, cmd: DamperCommand) -> tuple[str, Any]:
        return ("force", 1.0 if cmd.force_N >= 0.0 else -1.0)

    def device(self, value: Any, capacity: float) -> Any:
        return _ForceDevice(phi_sign=value)

    def held(self, cmd: DamperCommand) -> tuple[float, float]:
        return cmd.force_N, 0.0

    def setting_key(self, cmd: DamperCommand) -> tuple[Any, ...]:
        return ("force", cmd.force_N > 0.0, cmd.force_N < 0.0)


class ForcePairCommand(CommandKind):
    """One force on each side of x1' - x2' = 0: F+ >= 0 (``force_N``), F- <= 0."""

    name = "force-pair"
    instant = True

    def check(self, cmd: DamperCommand) -> None:
        if cmd.force_N < 0.0 or cmd.force_below_N > 0.0:
            raise ValueError(f"force-pair: a damper only dissipates, force_N >= 0 >= force_below_N "
                             f"(got {cmd.force_N!r}, {cmd.force_below_N!r})")

    def device(self, value: Any, capacity: float) -> Any:
        return _ForcePairDevice()

    def held(self, cmd: DamperCommand) -> tuple[float, float]:
        return cmd.force_N, cmd.force_below_N


class ActiveCommand(CommandKind):
    """Any force: an actuator (the active-lqr bound), not a semi-active damper."""

    name = "active"
    instant = True

    def device(self, value: Any, capacity: float) -> Any:
        return _ActiveDevice()

    def held(self, cmd: DamperCommand) -> tuple[float, float]:
        return cmd.force_N, 0.0

    def setting_key(self, cmd: DamperCommand) -> tuple[Any, ...]:
        return ("active",)


#: Every command kind by name (``DamperCommand.kind``).
COMMAND_KINDS: Mapping[str, CommandKind] = MappingProxyType(
    {k.name: k for k in (ViscousCommand(), SettingCommand(), ForceCommand(), ForcePairCommand(), ActiveCommand())})


@dataclass(frozen=True)
class StepOutput:
    """State after a control period and what the sensors of §4.2 read at its end."""

    y: np.ndarray
    damper_force_N: float
    x1ddot_m_s2: float
    locked: bool
    n_events: int


class PlantStepper:
    """Advances the quarter car one control period at a time under a held command."""

    def __init__(self, params: QuarterCarParams, step_s: float, *, capacity: float = 1.0) -> None:
        if not (math.isfinite(step_s) and step_s > 0):
            raise ValueError(f"step_s must be > 0 (got {step_s!r})")
        self.params = params
        self.step_s = float(step_s)
        self.capacity = capacity
        self.omega = 0.0
        self.amplitude = 0.0
        #: ``harmonic`` (x3 = A sin wt, the shaker) or ``ramp`` (a road: the slots S, C
        #: hold x3 and its slope, set by the caller; ``set_road``).
        self.base_input = "harmonic"
        self._systems: dict[Any, tuple[QuarterCarSystem, Simulator]] = {}
        self._device_key: Any = None
        self._signs: tuple[int, ...] | None = None

    def set_excitation(self, omega_rad_s: float, amplitude_m: float) -> None:
        """New base harmonic (drops cached propagators); phase restarts at 0 in the state."""
        self.set_base("harmonic", omega_rad_s, amplitude_m)

    def set_road(self) -> None:
        """A road base from now on: x3 piecewise linear in time (``base_input="ramp"`` of
        the engine, as ``saq_plant.model.road.ride``): the state's S holds x3 (m), C its
        slope (m/s), which the caller sets at every sample interval (``PlantCore``)."""
        self.set_base("ramp", self.params.omega2_rad_s, 1.0)

    def set_base(self, base_input: str, omega_rad_s: float, amplitude_m: float) -> None:
        """The base input (``harmonic`` or ``ramp``) and its (omega, A); drops cached
        propagators when it changes."""
        if (base_input, omega_rad_s, amplitude_m) != (self.base_input, self.omega, self.amplitude):
            self._systems.clear()
            self.forget_signs()
        self.base_input = base_input
        self.omega = float(omega_rad_s)
        self.amplitude = float(amplitude_m)

    def x3(self, y: np.ndarray) -> float:
        """The base displacement x3 (m) of state ``y``."""
        return float(y[S]) if self.base_input == "ramp" else self.amplitude * float(y[S])

    def v3(self, y: np.ndarray) -> float:
        """The base velocity x3' (m/s) of state ``y``."""
        return float(y[C]) if self.base_input == "ramp" else self.amplitude * self.omega * float(y[C])

    @property
    def has_cached_systems(self) -> bool:
        """Whether propagators for the current excitation are cached (cleared by a new one)."""
        return bool(self._systems)

    def forget_signs(self) -> None:
        """Forget the surface signs (and sliding modes) the last step ended in.

        The next step takes them from its start state (``initial_signs``).  Needed when
        the state the next step starts from did not come out of this stepper's last step
        (another stepper advanced it, e.g. the two sub-steps of a split control period).
        """
        self._device_key = None
        self._signs = None

    @staticmethod
    def initial_state(phase_rad: float = 0.0) -> np.ndarray:
        y = np.zeros(NSTATE)
        y[S], y[C], y[ONE] = math.sin(phase_rad), math.cos(phase_rad), 1.0
        return y

    @staticmethod
    def device_key(cmd: DamperCommand) -> tuple[str, Any]:
        """What identifies the device (and so the engine system) that realises ``cmd``:
        the coefficient, the Table A.4 setting, or the sign of the demanded force."""
        return cmd.spec.device_key(cmd)

    def _device(self, key: tuple[str, Any]) -> Any:
        kind, value = key
        return COMMAND_KINDS[kind].device(value, self.capacity)

    def system_for(self, cmd: DamperCommand) -> tuple[tuple[str, Any], QuarterCarSystem, Simulator]:
        """(device key, engine system, simulator) for ``cmd`` under the current excitation
        (built on first use, then cached until the excitation changes)."""
        key = self.device_key(cmd)
        pair = self._systems.get(key)
        if pair is None:
            omega = self.omega if self.omega > 0 else 1.0
            system = QuarterCarSystem(self.params, self._device(key), omega,
                                      self.amplitude if self.amplitude > 0 else 1e-3,
                                      step_s=self.step_s, base_at_rest=self.amplitude <= 0,
                                      base_input=self.base_input)
            pair = (system, Simulator(system, "exact", max_events_per_period=200))
            self._systems[key] = pair
        return (key, *pair)

    def start(self, y: np.ndarray, cmd: DamperCommand) -> tuple[Any, QuarterCarSystem, Simulator, np.ndarray, tuple[int, ...]]:
        """Everything a control period under ``cmd`` from ``y`` starts from: the device
        key, the system, its simulator, the state with the held command ``u`` set, and
        the surface signs.

        The signs the previous period ended in are carried over when the device is the
        same, with every sliding (lock-up) mode that the new held command makes
        inconsistent released (``QuarterCarSystem.release_inconsistent_sliding``);
        otherwise they are taken from the state.  Call :meth:`finish` with the key and
        the signs the period ends in.
        """
        key, system, sim = self.system_for(cmd)
        y_in = np.array(y, dtype=float)
        y_in[U], y_in[U2] = cmd.spec.held(cmd)
        if key != self._device_key or self._signs is None:
            signs = system.initial_signs(y_in)
        else:
            signs = system.release_inconsistent_sliding(self._signs, y_in)
        return key, system, sim, y_in, signs

    def finish(self, key: Any, signs_end: tuple[int, ...], y_out: np.ndarray) -> None:
        """Remember the device and the signs the period ended in; keep the harmonic clock
        of ``y_out`` on the unit circle (round-off over many steps; in place; a road's
        x3 and slope are left as they are)."""
        self._device_key = key
        self._signs = signs_end
        if self.base_input == "ramp":
            return
        r = math.hypot(y_out[S], y_out[C])
        if r > 0:
            y_out[S] /= r
            y_out[C] /= r

    def step(self, y: np.ndarray, cmd: DamperCommand) -> StepOutput:
        """Integrate one control period from state ``y`` under command ``cmd``."""
        key, system, sim, y_in, signs = self.start(y, cmd)
        res = sim.run_steps(y_in, signs, want_jacobian=False)
        y_out = res.y_end
        self.finish(key, res.signs_end, y_out)
        mode = system.mode(res.signs_end)
        force = float(mode.forces[0] @ y_out)
        acc = float(mode.M[V1] @ y_out)
        return StepOutput(y_out, force, acc, bool(mode.sliding), res.n_events)
