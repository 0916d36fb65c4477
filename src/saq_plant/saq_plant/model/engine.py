"""Event-accurate, piecewise-exact integrator for the quarter car with SA damping.

Between two discontinuities every force in SAQ (linear or bilinear dampers, the SA
laws of Table 2.1, Coulomb guide friction of Eqs. 5.2-5.4) is affine in the state,
and the base input x3 = A sin(wt) is harmonic.  With the augmented state

    y = [x1, x1', x2, x2', sin wt, cos wt, 1, u, u2]

(``u`` and ``u2`` are held command values -- the demanded force of a force-commanded
damper in the plant node, and for a two-sided force command the force while
x1' - x2' < 0; constant over a control period; zero in the ideal engine)

each *mode* (one branch of every discontinuous force) is the autonomous linear ODE
y' = M y, solved exactly by y(t + h) = expm(M h) y(t).  (For a road, ``base_input="ramp"``,
the slots of sin wt and cos wt hold x3 and its slope instead: a base linear in time over
each step, ``saq_plant.model.road``.)  The engine

* steps a grid aligned to the excitation period with precomputed powers of expm(M h);
* watches *guards* -- linear forms g . y: the factors of the condition function Phi,
  damper break velocities, sliding-exit conditions -- for sign changes at the grid
  points, and for swings through zero and back inside a step (``swings_through_zero``);
* locates each zero crossing inside a step on the step's Taylor polynomial
  (``exact``: Newton/bisection to ~1e-13 s), or as the thesis did with one secant
  step on Phi (``secant``, Eq. 2.14), or not at all (``none``: the force changes at
  the end of the step, as in Figs. 3.19-3.24);
* treats a crossing where the force jumps and both sides push back onto the surface
  as a Filippov *sliding mode*: for vr = 0 under a continuous law this is the
  lock-up of §2.5 (the damper holds the masses together with the force Eq. 2.16
  requires, until that force leaves the range the law can produce -- breakaway); for
  x' = 0 under guide friction it is stick (Eq. 5.2); for an on-off law it can only be
  realised by infinitely fast switching and is reported as chattering.

The engine returns the state after one excitation period together with the period
map's Jacobian (segment transition matrices and saltation matrices), which the
steady-state solver uses for Newton shooting.

Pure numerics: no rclpy, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .params import QuarterCarParams
from .signals import SIGNALS, condition_on, friction_conflict

__all__ = [
    "X1", "V1", "X2", "V2", "S", "C", "ONE", "U", "U2", "NSTATE",
    "ZERO_FINDERS",
    "BASE_INPUTS",
    "LawLike",
    "QuarterCarSystem",
    "Simulator",
    "PeriodResult",
    "Segment",
    "ChatteringError",
    "swings_through_zero",
]

X1, V1, X2, V2, S, C, ONE, U, U2 = range(9)
NSTATE = 9
ZERO_FINDERS = ("exact", "secant", "none")

#: How the base moves: ``harmonic`` (x3 = A sin wt) or ``ramp`` (linear over each step).
BASE_INPUTS = ("harmonic", "ramp")

_TAYLOR_TERMS = 26
#: Sample points inside a step where ``Simulator._find_event`` looks for a sign change
#: of a guard that starts on its surface (16ths, the end included) or may swing through
#: zero inside (32nds, both ends excluded).
_SIXTEENTHS = np.arange(1, 17) / 16.0
_THIRTY_SECONDS = np.arange(1, 32) / 32.0
_SIXTEENTHS.setflags(write=False)
_THIRTY_SECONDS.setflags(write=False)
#: Grid steps computed and screened for events at a time (``Simulator.run_steps``).
_SCAN_STEPS = 256
_ROOT_TOL_S = 1e-13


class ChatteringError(RuntimeError):
    """Events accumulate (Zeno behaviour): too many switchings in one period."""


class LawLike(Protocol):
    """What the engine needs of a control law (see ``saq_controller.laws``)."""

    name: str
    kind: str
    factors: tuple[str, ...]
    phi_sign: float

    def force_spec(self, on: bool) -> Any: ...

    def stage_spec(self, signs: tuple[int, ...]) -> Any: ...


def expm(A: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series.

    Used instead of ``scipy.linalg.expm`` to keep the start-up of ``saq sweep`` short
    (importing scipy.linalg costs about 0.25 s); the test suite checks it against scipy.
    ``scale`` is a diagonal similarity (state units) under which the norm is measured.
    """
    d = np.ones(A.shape[0]) if scale is None else scale
    As = (A * d[None, :]) / d[:, None]
    norm = float(np.max(np.sum(np.abs(As), axis=1)))
    squarings = max(0, int(math.ceil(math.log2(norm / 0.25)))) if norm > 0.25 else 0
    B = As / (2.0**squarings)
    term = np.eye(A.shape[0])
    out = term.copy()
    for k in range(1, 20):
        term = term @ B / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return (out * d[:, None]) / d[None, :]


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _unit(i: int) -> np.ndarray:
    v = np.zeros(NSTATE)
    v[i] = 1.0
    return v


# ----------------------------------------------------------------------------- channels


class _Channel:
    """A discontinuous force acting along ``beta`` (dy/dt += beta * F)."""

    kind: str = "damper"
    beta: np.ndarray
    surfaces: list[np.ndarray]

    def force_form(self, signs: Sequence[int]) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


class _LawChannel(_Channel):
    """The SA damper: condition-function factors plus damper break velocities."""

    def __init__(self, law: LawLike, signal_forms: dict[str, np.ndarray], beta: np.ndarray) -> None:
        self.law = law
        self.kind = law.kind
        self.beta = beta
        self.signal_forms = signal_forms
        self.n_factors = len(law.factors)
        # A factor is a signal or, for laws whose switching factor is derived (the clipped
        # demand laws: F* - c vr), a linear combination of signals (``factor_terms``).
        terms = getattr(law, "factor_terms", None)
        self.factor_forms = [
            sum((c * signal_forms[name] for name, c in terms(f).items()), np.zeros(NSTATE)) if terms else signal_forms[f]
            for f in law.factors
        ]
        # The force of every stage: one per sign pattern of the factors (on/off by Table
        # 2.1's product rule for the thesis laws; a law may distinguish more stages).
        patterns = [()]
        for _ in law.factors:
            patterns = [p + (s,) for p in patterns for s in (1, -1)]
        self.stage_specs = {p: law.stage_spec(p) for p in patterns}
        breaks: set[float] = set()
        for spec in self.stage_specs.values():
            if spec.damper is not None:
                breaks.update(spec.damper.breakpoints_m_s())
        self.breakpoints = sorted(breaks)
        vr = signal_forms["vr"]
        self.break_forms = [vr - b * _unit(ONE) for b in self.breakpoints]
        self.surfaces = self.factor_forms + self.break_forms
        self._cache: dict[tuple[int, ...], np.ndarray] = {}

    def is_on(self, signs: Sequence[int]) -> bool:
        return condition_on(self.law.phi_sign, signs[: self.n_factors])

    def _spec_form(self, spec: Any, signs: Sequence[int]) -> np.ndarray:
        form = np.zeros(NSTATE)
        for name, coeff in spec.linear.items():
            form += coeff * self.signal_forms[name]
        if spec.damper is not None:
            v_signs = signs[self.n_factors :]
            # Region among this damper's own breakpoints, from the global break signs.
            own = spec.damper.breakpoints_m_s()
            region = 0
            for b, s in zip(self.breakpoints, v_signs):
                if b in own and s > 0:
                    region += 1
            slope, intercept = spec.damper.piece(region)
            form += slope * self.signal_forms["vr"] + intercept * _unit(ONE)
        return form

    def force_form(self, signs: Sequence[int]) -> np.ndarray:
        key = tuple(signs)
        form = self._cache.get(key)
        if form is None:
            form = self._spec_form(self.stage_specs[key[: self.n_factors]], signs)
            self._cache[key] = form
        return form

    def reference_form(self, signs: Sequence[int]) -> np.ndarray:
        return self._spec_form(self.law.reference_force_spec(), signs)

    def condition_phi(self, y: np.ndarray) -> float:
        phi = self.law.phi_sign
        for f in self.factor_forms:
            phi *= float(f @ y)
        return phi


class _FrictionChannel(_Channel):
    """Coulomb guide friction on one mass, F_f/2 against its velocity (Eqs. 5.3-5.4)."""

    kind = "friction"

    def __init__(self, velocity_index: int, mass_kg: float, level_N: float) -> None:
        self.beta = -_unit(velocity_index) / mass_kg
        self.level = level_N
        self.surfaces = [_unit(velocity_index)]

    def force_form(self, signs: Sequence[int]) -> np.ndarray:
        return self.level * signs[0] * _unit(ONE)


# ----------------------------------------------------------------------------- system


@dataclass(frozen=True)
class _Mode:
    """One branch of every discontinuous force, with its precomputed propagators."""

    key: tuple[int, ...]
    M: np.ndarray
    powers: np.ndarray  # (n_max + 1, 9, 9): expm(M h)^k, k = 0..n_max = min(n_steps, _SCAN_STEPS)
    taylor: np.ndarray  # (K, 7, 7): M^k / k!
    forces: tuple[np.ndarray, ...]  # per channel force form
    guards: np.ndarray  # (n_guards, 7)
    guard_ids: tuple[tuple[str, int, int], ...]  # ("surface", j, 0) or ("exit", channel, +-1)
    sliding: tuple[int, ...]  # indices of channels in a sliding mode
    guard_rates: np.ndarray  # (n_guards, 7): d/dt of each guard, guards @ M
    surface_signs: np.ndarray  # (n_guards,): the side each surface guard must keep (key[j]); 0 for exit guards


class QuarterCarSystem:
    """Eqs. 2.7-2.8 (+ Eqs. 5.3-5.4) under harmonic base motion, for one (w, A)."""

    def __init__(
        self,
        params: QuarterCarParams,
        law: LawLike,
        omega_rad_s: float,
        amplitude_m: float,
        *,
        steps_per_period: int | None = None,
        min_steps_per_period: int = 64,
        step_s: float | None = None,
        base_at_rest: bool = False,
        base_input: str = "harmonic",
    ) -> None:
        """Mode-independent part ``M0`` of y' = M y, the channels, and the step grid.

        ``step_s``: a fixed external step (the plant's control period), split until the
        Taylor series is accurate; otherwise the grid divides the excitation period.
        ``base_at_rest``: the base does not move (x3 = 0; the plant before and between
        excitation segments): Eq. 2.8 loses its base term.  ``omega_rad_s`` and
        ``amplitude_m`` then only choose the step grid, as they would for a shaken base.
        ``base_input``: ``harmonic`` (x3 = A sin wt: the slots S, C hold sin wt, cos wt)
        or ``ramp`` -- a base displacement linear in time over each step (a road
        profile interpolated linearly between its samples, ``saq_plant.model.road``):
        S holds x3 and C its slope x3', constant over a step and set by the caller at
        each step start; ``amplitude_m`` is then unused and ``omega_rad_s`` only sets
        the velocity scale.
        """
        if base_input not in BASE_INPUTS:
            raise ValueError(f"base_input must be one of {', '.join(BASE_INPUTS)} (got {base_input!r})")
        if not (math.isfinite(omega_rad_s) and omega_rad_s > 0):
            raise ValueError(f"omega_rad_s must be > 0 (got {omega_rad_s!r})")
        if not (math.isfinite(amplitude_m) and amplitude_m > 0):
            raise ValueError(f"amplitude_m must be > 0 (got {amplitude_m!r})")
        self.params = params
        self.law = law
        self.omega = float(omega_rad_s)
        self.amplitude = float(amplitude_m)
        self.period = 2.0 * math.pi / self.omega
        m1, m2, k1, k2 = params.m1_kg, params.m2_kg, params.k1_N_m, params.k2_N_m
        A, w = self.amplitude, self.omega

        # Eqs. 2.7-2.8 (omega1^2 = K1/m1, omega2^2 = K2/m2), multiplied out:
        #
        #     m1 x1'' = -K1 (x1 - x2)                 - F_d             (2.7)
        #     m2 x2'' =  K1 (x1 - x2) - K2 (x2 - x3)  + F_d             (2.8)
        #     x3 = A sin wt  (the harmonic base input; (sin, cos)' = w (cos, -sin))
        #
        # F_d > 0 pulls the sprung mass down and the unsprung mass up (F_d = c (x1' - x2')
        # for a viscous damper).  M0 holds every term but F_d; each discontinuous force F
        # of a channel enters as dy/dt += beta F with F = form . y, so a mode's matrix is
        # M = M0 + sum beta form^T (``mode``).  The damper's beta is (-1/m1, +1/m2) on
        # (x1', x2'); guide friction adds -F_f/2 sgn(x') on each mass (Eqs. 5.3-5.4).
        M0 = np.zeros((NSTATE, NSTATE))
        M0[X1, V1] = 1.0
        M0[V1, X1] = -k1 / m1
        M0[V1, X2] = k1 / m1
        M0[X2, V2] = 1.0
        M0[V2, X1] = k1 / m2
        M0[V2, X2] = -(k1 + k2) / m2
        self.base_input = base_input
        if base_input == "ramp":
            M0[V2, S] = k2 / m2  # x3 itself in slot S; x3' (slot C) constant over a step
            M0[S, C] = 1.0
        else:
            M0[V2, S] = k2 * A / m2
            M0[S, C] = w
            M0[C, S] = -w
        self.M0 = M0

        self.signal_forms: dict[str, np.ndarray] = {
            "z": _unit(X1) - _unit(X2),
            "vr": _unit(V1) - _unit(V2),
            "v1": _unit(V1),
            "v2": _unit(V2),
            "u": _unit(U),
            "u2": _unit(U2),
        }
        self.base_at_rest = bool(base_at_rest)
        if base_input == "ramp":
            self.x3_form, self.v3_form = _unit(S), _unit(C)
        else:
            self.x3_form = (0.0 if base_at_rest else A) * _unit(S)
            self.v3_form = (0.0 if base_at_rest else A * w) * _unit(C)
        self.tire_form = _unit(X2) - self.x3_form
        self.signal_forms["zt"] = self.tire_form  # x2 - x3 (signals.SIGNALS["zt"])
        damper_beta = np.zeros(NSTATE)
        damper_beta[V1] = -1.0 / m1
        damper_beta[V2] = 1.0 / m2

        self.law_channel = _LawChannel(law, self.signal_forms, damper_beta)
        self.channels: list[_Channel] = [self.law_channel]
        if params.friction_N > 0.0:
            if getattr(law, "needs_frictionless", False):
                raise ValueError(f"friction_N: Coulomb guide friction is not supported with law {law.name!r} "
                                 "(its rule reads x1'', which guide friction makes discontinuous)")
            clash = friction_conflict(tuple(law.factors))
            if clash is not None:
                raise ValueError(
                    f"friction_N: Coulomb guide friction is not supported with law {law.name!r} "
                    f"(its switching surface {SIGNALS[clash].symbol} = 0 coincides with the friction surface)"
                )
            half = 0.5 * params.friction_N
            self.channels.append(_FrictionChannel(V1, m1, half))
            self.channels.append(_FrictionChannel(V2, m2, half))
        self.surface_owner: list[tuple[int, int]] = []
        self.surface_forms: list[np.ndarray] = []
        for ci, ch in enumerate(self.channels):
            for li, form in enumerate(ch.surfaces):
                self.surface_owner.append((ci, li))
                self.surface_forms.append(form)
        self.n_surfaces = len(self.surface_forms)
        self._channel_offsets = []
        off = 0
        for ch in self.channels:
            self._channel_offsets.append(off)
            off += len(ch.surfaces)

        # Grid: aligned to the period; fine enough for the Taylor series (scaled norm).
        self._scale = np.array([1.0, max(w, params.omega2_rad_s), 1.0, max(w, params.omega2_rad_s)] + [1.0] * (NSTATE - 4))
        rate = self._scaled_norm(self._probe_matrix())
        if step_s is not None:
            # Fixed external step (plant node): split it until the Taylor series is accurate.
            sub = max(1, int(math.ceil(step_s * rate / 0.5)))
            self.n_steps = sub
            self.h = step_s / sub
        else:
            n = max(min_steps_per_period, int(math.ceil(self.period * rate / 0.5)))
            if steps_per_period is not None:
                n = max(n, int(steps_per_period))
            self.n_steps = n
            self.h = self.period / n
        if base_at_rest:
            # Only after the grid is chosen: a base at rest steps on the grid (and with
            # the step count) of the excitation given.
            self.M0[V2, S] = 0.0
        self._modes: dict[tuple[int, ...], _Mode] = {}
        self._equivalent: dict[tuple[int, ...], tuple[tuple[np.ndarray, ...], tuple[int, ...]]] = {}
        self._side_forms: dict[tuple[tuple[int, ...], int], tuple[np.ndarray, np.ndarray]] = {}

    # -- helpers -------------------------------------------------------------------------

    def _scaled_norm(self, M: np.ndarray) -> float:
        d = self._scale
        Ms = (M * d[None, :]) / d[:, None]
        return float(np.max(np.sum(np.abs(Ms), axis=1)))

    def _probe_matrix(self) -> np.ndarray:
        """A matrix as 'fast' as the fastest mode: M0 plus the largest damper/law gains."""
        M = self.M0.copy()
        ch = self.law_channel
        worst = np.zeros(NSTATE)
        for spec in ch.stage_specs.values():
            for signs in self._all_break_regions():
                form = ch._spec_form(spec, signs)
                if np.abs(form[:4]).sum() > np.abs(worst[:4]).sum():
                    worst = form
        M += np.outer(ch.beta, worst)
        return M

    def _all_break_regions(self) -> list[tuple[int, ...]]:
        ch = self.law_channel
        nb = len(ch.breakpoints)
        out = []
        for r in range(nb + 1):
            out.append(tuple([1] * ch.n_factors + [1] * r + [-1] * (nb - r)))
        return out

    def channel_signs(self, signs: Sequence[int], ci: int) -> tuple[int, ...]:
        """The part of ``signs`` that belongs to channel ``ci``'s surfaces."""
        off = self._channel_offsets[ci]
        return tuple(signs[off : off + len(self.channels[ci].surfaces)])

    def sliding_surface(self, signs: Sequence[int], ci: int) -> int:
        """Index into ``signs`` of the surface channel ``ci`` slides on (its sign is 0)."""
        return self._channel_offsets[ci] + self.channel_signs(signs, ci).index(0)

    def initial_signs(self, y: np.ndarray) -> tuple[int, ...]:
        """Signs of every surface at ``y``; an exact zero is resolved by its derivative."""
        out = []
        for form in self.surface_forms:
            v = float(form @ y)
            if v == 0.0:
                v = float(form @ (self.M0 @ y))
            out.append(1 if v >= 0.0 else -1)
        return tuple(out)

    # -- modes -------------------------------------------------------------------------

    def _forces_for(self, signs: Sequence[int]) -> list[np.ndarray | None]:
        forces: list[np.ndarray | None] = []
        for ci, ch in enumerate(self.channels):
            cs = self.channel_signs(signs, ci)
            if 0 in cs:
                forces.append(None)  # sliding: equivalent force solved below
            else:
                forces.append(ch.force_form(cs))
        return forces

    def side_forms(self, signs: Sequence[int], ci: int) -> tuple[np.ndarray, np.ndarray]:
        """Force forms of channel ``ci`` on the + and - side of its sliding surface (once
        per sign pattern and channel: every switching asks for them)."""
        key = (tuple(signs), ci)
        cached = self._side_forms.get(key)
        if cached is None:
            cached = self._side_forms[key] = self._side_forms_of(key[0], ci)
        return cached

    def _side_forms_of(self, signs: tuple[int, ...], ci: int) -> tuple[np.ndarray, np.ndarray]:
        cs = list(self.channel_signs(signs, ci))
        j = cs.index(0)
        plus = list(cs)
        plus[j] = 1
        minus = list(cs)
        minus[j] = -1
        ch = self.channels[ci]
        return ch.force_form(plus), ch.force_form(minus)

    def equivalent_forces(self, signs: Sequence[int]) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
        """Force forms of every channel; sliding ones by equivalent control.

        A function of ``signs`` alone (the forms are linear in y), so it is computed once
        per sign pattern: event handling asks for it at every switching."""
        key = tuple(signs)
        cached = self._equivalent.get(key)
        if cached is None:
            cached = self._equivalent[key] = self._solve_equivalent_forces(key)
        return cached

    def _solve_equivalent_forces(self, signs: tuple[int, ...]) -> tuple[tuple[np.ndarray, ...], tuple[int, ...]]:
        forces = self._forces_for(signs)
        sliding = [ci for ci, f in enumerate(forces) if f is None]
        if not sliding:
            return tuple(f for f in forces if f is not None), ()
        M_rest = self.M0.copy()
        for ci, f in enumerate(forces):
            if f is not None:
                M_rest += np.outer(self.channels[ci].beta, f)
        # sigma_j . (M_rest y + sum_k beta_k F_k) = 0 for each sliding surface j.
        sig = []
        for ci in sliding:
            cs = self.channel_signs(signs, ci)
            j = cs.index(0)
            sig.append(self.channels[ci].surfaces[j])
        Sg = np.array(sig)  # (m, 7)
        B = np.array([self.channels[ci].beta for ci in sliding]).T  # (7, m)
        K = Sg @ B
        rhs = -(Sg @ M_rest)  # (m, 7)
        sol = np.linalg.solve(K, rhs)  # (m, 7): F_k = sol[k] . y
        for k, ci in enumerate(sliding):
            forces[ci] = sol[k]
        return tuple(f for f in forces if f is not None), tuple(sliding)  # type: ignore[misc]

    def mode(self, signs: tuple[int, ...]) -> _Mode:
        cached = self._modes.get(signs)
        if cached is not None:
            return cached
        forces, sliding = self.equivalent_forces(signs)
        M = self.M0.copy()
        for ch, f in zip(self.channels, forces):
            M += np.outer(ch.beta, f)
        E = expm(M * self.h, self._scale)
        # E^0 .. E^n_max: the longest run of grid steps taken at once (``_SCAN_STEPS``).
        n_max = min(self.n_steps, _SCAN_STEPS)
        powers = np.empty((n_max + 1, NSTATE, NSTATE))
        powers[0] = np.eye(NSTATE)
        powers[1] = E
        filled = 1  # powers[0..filled] hold E^0..E^filled; double until n_max
        while filled < n_max:
            m = min(filled, n_max - filled)
            powers[filled + 1 : filled + 1 + m] = powers[1 : m + 1] @ powers[filled]
            filled += m
        taylor = np.empty((_TAYLOR_TERMS, NSTATE, NSTATE))
        taylor[0] = np.eye(NSTATE)
        for i in range(1, _TAYLOR_TERMS):
            taylor[i] = taylor[i - 1] @ M / i
        guards = []
        ids: list[tuple[str, int, int]] = []
        for j, form in enumerate(self.surface_forms):
            if signs[j] != 0:
                guards.append(form)
                ids.append(("surface", j, 0))
        for ci in sliding:
            plus, minus = self.side_forms(signs, ci)
            guards.append(forces[ci] - plus)
            ids.append(("exit", ci, 1))
            guards.append(forces[ci] - minus)
            ids.append(("exit", ci, -1))
        mode = _Mode(
            key=signs,
            M=M,
            powers=powers,
            taylor=taylor,
            forces=tuple(forces),
            guards=np.array(guards).reshape(len(guards), NSTATE),
            guard_ids=tuple(ids),
            sliding=tuple(sliding),
            guard_rates=np.array(guards).reshape(len(guards), NSTATE) @ M,
            surface_signs=_read_only(np.array([float(signs[idx]) if kind == "surface" else 0.0
                                               for kind, idx, _ in ids])),
        )
        self._modes[signs] = mode
        return mode

    def sliding_consistent(self, signs: tuple[int, ...], y: np.ndarray) -> tuple[bool, list[tuple[int, int]]]:
        """Whether each sliding channel's equivalent force lies strictly inside its range.

        Returns (ok, violations) with violations [(channel, side)], side the bound crossed.
        """
        forces, sliding = self.equivalent_forces(signs)
        bad = []
        for ci in sliding:
            feq = float(forces[ci] @ y)
            plus, minus = self.side_forms(signs, ci)
            fp, fm = float(plus @ y), float(minus @ y)
            lo, hi = min(fp, fm), max(fp, fm)
            tol = 1e-12 * max(1.0, abs(fp), abs(fm))
            if not (lo + tol < feq < hi - tol):
                # Which side does the flow leave to: the bound it is beyond (or nearer).
                side = 1 if abs(feq - fp) <= abs(feq - fm) else -1
                bad.append((ci, side))
        return (not bad), bad

    def release_inconsistent_sliding(self, signs: tuple[int, ...], y: np.ndarray) -> tuple[int, ...]:
        """``signs`` with every sliding mode released whose equivalent force at ``y`` has
        left the range the channel can produce.

        The lock-up of §2.5 lasts while the force Eq. 2.16 requires lies between the
        forces on the two sides of vr = 0 (stick under guide friction likewise, Eq. 5.2);
        a channel that violates this leaves towards the bound it crossed
        (:meth:`sliding_consistent`).  Releasing one channel changes the equivalent force
        of the others, so the check repeats until the remaining ones are consistent (at
        most once per channel).  Used after an event inside a period (``Simulator``) and
        when a sliding mode is carried into a period under a new held command (the plant:
        a new F* can put the required force outside [0, F*] right at the period start,
        where the exit guard, signed at the segment start, would never fire).
        """
        new = list(signs)
        for _ in range(len(self.channels)):
            cand = tuple(new)
            if 0 not in cand:
                break
            ok, bad = self.sliding_consistent(cand, y)
            if ok:
                break
            for ci, side in bad:
                new[self.sliding_surface(cand, ci)] = side
        return tuple(new)


# ----------------------------------------------------------------------------- simulator


@dataclass
class Segment:
    """A piece of trajectory in one mode: grid samples plus exact end points."""

    mode: _Mode
    t0: float
    y0: np.ndarray
    times: np.ndarray  # sample times (start, grid points inside, end)
    states: np.ndarray  # (len(times), 7)


@dataclass
class _RunState:
    """Mutable bookkeeping of one ``Simulator.run_steps`` call."""

    y: np.ndarray
    signs: tuple[int, ...]
    J: np.ndarray
    record: bool
    want_jacobian: bool
    segments: list[Segment] = field(default_factory=list)
    n_events: int = 0
    sliding_time: dict[str, float] = field(default_factory=dict)


@dataclass
class PeriodResult:
    y_end: np.ndarray
    signs_end: tuple[int, ...]
    jacobian: np.ndarray
    segments: list[Segment]
    n_events: int
    sliding_time: dict[str, float] = field(default_factory=dict)


def swings_through_zero(g: np.ndarray, dg: np.ndarray) -> np.ndarray:
    """Per step (rows ``i`` to ``i + 1`` of ``g``): whether some guard, on its expected
    side (> 0) at both ends, may swing through zero inside.

    ``g``: guard values times their expected signs at the step ends, (n + 1, m);
    ``dg``: their time derivatives times the step length, likewise.  A swing needs an
    interior minimum (slope < 0 at the start, > 0 at the end) and the cubic Hermite
    interpolant of the end values and slopes -- O(h^4) accurate -- coming within a
    quarter of the smaller end value of zero (sampled at 1/4, 1/2, 3/4); the caller
    decides on the exact Taylor series (``Simulator._find_event``).
    """
    return _swing_pairs(g[:-1], g[1:], dg[:-1], dg[1:])


def _swing_pairs(a: np.ndarray, b: np.ndarray, da: np.ndarray, db: np.ndarray) -> np.ndarray:
    """``swings_through_zero`` for steps given by their end values ``a``, ``b`` and
    scaled slopes ``da``, ``db`` (each (k, m))."""
    swing = (da < 0.0) & (db > 0.0) & (a > 0.0) & (b > 0.0)
    if not swing.any():
        return np.zeros(len(a), dtype=bool)
    low = np.full(a.shape, np.inf)
    for s_ in (0.25, 0.5, 0.75):
        h00, h10 = 2 * s_**3 - 3 * s_**2 + 1, s_**3 - 2 * s_**2 + s_
        h01, h11 = -2 * s_**3 + 3 * s_**2, s_**3 - s_**2
        low = np.minimum(low, h00 * a + h10 * da + h01 * b + h11 * db)
    return (swing & (low < 0.25 * np.minimum(a, b))).any(axis=1)


def poly_eval(coeffs: np.ndarray | Sequence[float], tau: float) -> float:
    """Horner's rule on plain floats (``coeffs`` ascending): the loop runs on Python
    floats, several times faster than on numpy scalars, with the same IEEE results."""
    acc = 0.0
    for c in reversed(coeffs.tolist() if isinstance(coeffs, np.ndarray) else coeffs):
        acc = acc * tau + c
    return acc


def poly_root(coeffs: np.ndarray, a: float, b: float, fa: float, fb: float) -> float:
    """Root of the Taylor polynomial in [a, b] with fa*fb <= 0: Newton safeguarded by bisection.

    Terms whose size on [a, b] is below 1e-18 of the largest are left out (they cannot
    change a double); on a grid step (|M h| <= 0.5, ``QuarterCarSystem``) that is about
    the last ten of the 26."""
    span = max(abs(a), abs(b))
    sizes = np.abs(coeffs) * span ** np.arange(len(coeffs))
    keep = int(np.nonzero(sizes > 1e-18 * sizes.max())[0][-1]) + 1 if sizes.max() > 0.0 else 1
    cs = coeffs[:keep].tolist()
    dcs = [k * c for k, c in enumerate(cs)][1:]
    x = a + (b - a) * abs(fa) / (abs(fa) + abs(fb)) if fa != fb else 0.5 * (a + b)
    lo, hi, flo = a, b, fa
    for _ in range(100):
        fx = poly_eval(cs, x)
        if fx == 0.0:
            return x
        if (fx > 0) == (flo > 0):
            lo, flo = x, fx
        else:
            hi = x
        d = poly_eval(dcs, x)
        xn = x - fx / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) < _ROOT_TOL_S or hi - lo < _ROOT_TOL_S:
            return xn
        x = xn
    return x


class Simulator:
    """Integrates one ``QuarterCarSystem`` period by period."""

    def __init__(self, system: QuarterCarSystem, zero_finder: str = "exact", max_events_per_period: int = 400) -> None:
        if zero_finder not in ZERO_FINDERS:
            raise ValueError(f"zero_finder must be one of {', '.join(ZERO_FINDERS)} (got {zero_finder!r})")
        self.sys = system
        self.zero_finder = zero_finder
        self.max_events = max_events_per_period

    # Taylor-series propagation inside one grid step ----------------------------------

    @staticmethod
    def _taylor_stack(mode: _Mode, y: np.ndarray) -> np.ndarray:
        return mode.taylor @ y  # (K, 7): y(tau) = sum tau^k W_k

    @staticmethod
    def _eval_stack(W: np.ndarray, tau: float) -> np.ndarray:
        p = tau ** np.arange(W.shape[0])
        return p @ W

    @staticmethod
    def _taylor_matrix(mode: _Mode, tau: float) -> np.ndarray:
        K = mode.taylor.shape[0]
        p = tau ** np.arange(K)
        return (p @ mode.taylor.reshape(K, NSTATE * NSTATE)).reshape(NSTATE, NSTATE)

    def _after_event(
        self, signs: tuple[int, ...], guard: tuple[str, int, int], y: np.ndarray, mode: _Mode
    ) -> tuple[int, ...]:
        """New signs after the guard ``guard`` of ``mode`` fired at state ``y``."""
        sysm = self.sys
        new = list(signs)
        kind, idx, side = guard
        if kind == "surface":
            j = idx
            ci, _ = sysm.surface_owner[j]
            flipped = list(signs)
            flipped[j] = -signs[j]
            # Does the force of the owning channel jump across this surface?
            before = sysm.channels[ci].force_form(sysm.channel_signs(signs, ci)) if 0 not in sysm.channel_signs(signs, ci) else None
            after_cs = sysm.channel_signs(flipped, ci)
            if before is not None and 0 not in after_cs:
                after = sysm.channels[ci].force_form(after_cs)
                jump = abs(float((after - before) @ y))
                scale = max(abs(float(after @ y)), abs(float(before @ y)), 1e-300)
                if jump > 1e-9 * scale and jump > 0.0:
                    candidate = list(signs)
                    candidate[j] = 0
                    cand = tuple(candidate)
                    try:
                        ok, _ = sysm.sliding_consistent(cand, y)
                    except np.linalg.LinAlgError:
                        ok = False
                    if ok:
                        return cand
            new = flipped
            # A crossing is real only if the new side's field carries the state into the
            # new side.  If it pushes back (and no sliding mode exists: the old side's field
            # does not point at the surface either), the trajectory merely touched the
            # surface (grazing): keep the old side instead of flipping back and forth.
            sigma = sysm.surface_forms[j]
            cand_new = tuple(new)
            if 0 not in sysm.channel_signs(cand_new, ci):
                rate_new = float(sigma @ (sysm.mode(cand_new).M @ y)) * cand_new[j]
                if rate_new < 0.0:
                    rate_old = float(sigma @ (mode.M @ y)) * signs[j]
                    if rate_old >= -1e-12 * max(1.0, abs(rate_new)):
                        return tuple(signs)
        else:  # sliding exit of channel idx towards ``side``
            new[sysm.sliding_surface(signs, idx)] = side
        # Remaining sliding channels must stay consistent; release the ones that are not.
        return sysm.release_inconsistent_sliding(tuple(new), y)

    def run_period(
        self,
        y0: np.ndarray,
        signs: tuple[int, ...],
        *,
        record: bool = False,
        want_jacobian: bool = True,
    ) -> PeriodResult:
        """Integrate exactly one excitation period from t = 0 (mod T)."""
        res = self.run_steps(y0, signs, record=record, want_jacobian=want_jacobian)
        # Re-anchor the harmonic clock exactly (one period): removes round-off drift.
        res.y_end[S], res.y_end[C], res.y_end[ONE] = y0[S], y0[C], 1.0
        return res

    def run_steps(
        self,
        y0: np.ndarray,
        signs: tuple[int, ...],
        *,
        record: bool = False,
        want_jacobian: bool = True,
    ) -> PeriodResult:
        """Integrate ``system.n_steps`` grid steps (one period, or one plant step)."""
        sysm = self.sys
        n, h = sysm.n_steps, sysm.h
        run = _RunState(
            y=np.array(y0, dtype=float),
            signs=signs,
            J=np.eye(NSTATE) if want_jacobian else np.empty(0),
            record=record,
            want_jacobian=want_jacobian,
        )
        k = 0  # grid index of the current step start
        tau0 = 0.0  # offset inside step k where the current segment starts
        skip_surface: int | None = None  # surface just crossed (the state sits on it)
        while k < n:
            mode = sysm.mode(run.signs)
            if tau0 > 0.0:
                # Finish the partial step we are in (after an event) on the Taylor series.
                W = self._taylor_stack(mode, run.y)
                rem = h - tau0
                y_end = self._eval_stack(W, rem)
                ev = self._find_event(mode, W, 0.0, rem, run.y, y_end, run.signs, skip_surface, partial=True)
                if ev is None:
                    self._advance(run, mode, k * h + tau0, rem, y_end)
                    k, tau0, skip_surface = k + 1, 0.0, None
                    continue
                t_start = k * h + tau0
            else:
                # Whole grid steps with the precomputed powers of expm(M h), scanned a block
                # of at most _SCAN_STEPS at a time: after an event only the steps up to the
                # next one are computed, not every step to the period's end again.
                ahead = min(n - k, _SCAN_STEPS)
                # states at grid k .. k + ahead (row 0: run.y), as one matrix-vector product:
                # the stacked (m, 9, 9) @ (9,) product loops matrix by matrix, slower.
                Ys = (mode.powers.reshape(-1, NSTATE)[: (ahead + 1) * NSTATE] @ run.y).reshape(ahead + 1, NSTATE)
                Y = Ys[1:]
                r = self.first_violation(mode, run.signs, Ys, skip_surface)
                if r is None:
                    self._advance_grid(run, mode, k * h, Ys)
                    k, skip_surface = k + ahead, None
                    continue
                if r > 0:
                    self._advance_grid(run, mode, k * h, Ys[: r + 1])
                    k, skip_surface = k + r, None
                W = self._taylor_stack(mode, run.y)
                ev = self._find_event(mode, W, 0.0, h, run.y, Y[r], run.signs, skip_surface, partial=False)
                if ev is None:
                    # Crossing lost in refinement (grazing): take the step and carry on.
                    self._advance_grid(run, mode, k * h, Ys[r : r + 2])
                    k, skip_surface = k + 1, None
                    continue
                t_start = k * h
            tau_ev, gi, y_ev = ev
            self._advance(run, mode, t_start, tau_ev, y_ev)
            run.signs, run.J, skip_surface = self._handle_event(mode, run.signs, gi, y_ev, run.J, want_jacobian)
            run.n_events += 1
            if run.n_events > self.max_events:
                raise ChatteringError(f"more than {self.max_events} switchings in one period")
            tau0 += tau_ev
            if tau0 >= h * (1.0 - 1e-12):
                k, tau0 = k + 1, 0.0
        return PeriodResult(run.y.copy(), run.signs, run.J, run.segments, run.n_events, run.sliding_time)

    def first_violation(
        self, mode: _Mode, signs: tuple[int, ...], states: np.ndarray, skip_surface: int | None = None
    ) -> int | None:
        """Index ``r`` of the first grid step (from ``states[r]`` to ``states[r + 1]``) in
        which some guard changes sign or may swing through zero and back.

        ``states``: the grid states of ``mode`` (with ``signs``), the starting state first
        (row 0) and then the states after 1, 2, ... steps; None: no guard of the mode
        changes sign at any of them and none can swing through zero inside a step, so no
        event falls in these steps.  ``skip_surface``: a surface the state starts on (just
        crossed).
        """
        if not mode.guards.size:
            return None
        G = states @ mode.guards.T  # (n + 1, m): every guard at every grid point
        expected = self._expected_signs(mode, signs, G[0], skip_surface)
        gs = G * expected[None, :]
        rows = np.nonzero((gs[1:] < 0.0).any(axis=1))[0]
        first = int(rows[0]) if rows.size else None
        # A guard can cross twice inside one step and be back on its side at the step's
        # end (a grazing swing through zero: vr dipping below 0 for a fraction of a
        # step).  Screen every step before ``first`` for it: both end values on the
        # expected side but the slopes pointing into each other (an interior extremum),
        # and the cubic Hermite interpolant of the end values and slopes reaching the
        # other side; ``_find_event`` then locates the zeros on the step's Taylor series
        # (a false alarm is a step taken as usual).
        upto = len(states) - 1 if first is None else first
        if upto > 0:
            gs = gs[: upto + 1]
            # A swing inside step i puts the grid values' minimum at point i or i + 1:
            # only steps next to a discrete local minimum of some guard are screened
            # (their slopes computed), the rest cannot hold one.
            # At the two ends the neighbour is missing: the slope there decides.
            falling_in = np.empty(gs.shape, dtype=bool)
            falling_in[0] = (mode.guard_rates @ states[0]) * expected < 0.0
            falling_in[1:] = gs[1:] <= gs[:-1]  # point j is no higher than j - 1
            rising_out = np.empty(gs.shape, dtype=bool)
            rising_out[:-1] = gs[:-1] <= gs[1:]  # point j is no higher than j + 1
            rising_out[-1] = (mode.guard_rates @ states[upto]) * expected > 0.0
            steps = np.nonzero((falling_in[:-1] & rising_out[1:]).any(axis=1))[0]
            if steps.size:
                rows = np.unique(np.concatenate([steps, steps + 1]))
                ds_rows = (states[rows] @ mode.guard_rates.T) * (expected[None, :] * self.sys.h)
                ia, ib = np.searchsorted(rows, steps), np.searchsorted(rows, steps + 1)
                hit = np.nonzero(_swing_pairs(gs[steps], gs[steps + 1], ds_rows[ia], ds_rows[ib]))[0]
                if hit.size:
                    return int(steps[hit[0]])
        return first

    def _advance_grid(self, run: "_RunState", mode: _Mode, t0: float, states: np.ndarray) -> None:
        """Move along ``len(states) - 1`` whole grid steps of ``mode`` starting at time
        ``t0``; ``states``: the grid states, ``run.y`` first."""
        m = len(states) - 1
        if run.want_jacobian:
            run.J = mode.powers[m] @ run.J
        if run.record:
            times = t0 + self.sys.h * np.arange(0, m + 1)
            run.segments.append(Segment(mode, t0, run.y.copy(), times, states))
        self._account_sliding(mode, m * self.sys.h, run.sliding_time)
        run.y = states[-1]

    def _advance(self, run: "_RunState", mode: _Mode, t0: float, dt: float, y_end: np.ndarray) -> None:
        """Move ``dt`` (inside one grid step) along ``mode`` to ``y_end``."""
        if run.want_jacobian:
            run.J = self._taylor_matrix(mode, dt) @ run.J
        if run.record:
            run.segments.append(Segment(mode, t0, run.y.copy(), np.array([t0, t0 + dt]), np.array([run.y, y_end])))
        self._account_sliding(mode, dt, run.sliding_time)
        run.y = y_end

    def _account_sliding(self, mode: _Mode, dt: float, acc: dict[str, float]) -> None:
        for ci in mode.sliding:
            kind = self.sys.channels[ci].kind
            acc[kind] = acc.get(kind, 0.0) + dt

    def _expected_signs(
        self, mode: _Mode, signs: tuple[int, ...], g_start: np.ndarray, skip_surface: int | None
    ) -> np.ndarray:
        """The sign each guard of ``mode`` must keep: a surface its side (``signs``, which
        is the mode's key); an exit guard g = F_eq - F_side its sign at entry (strictly
        inside the range; -side when it starts on the bound)."""
        if not mode.sliding:
            return mode.surface_signs
        exp = mode.surface_signs.copy()
        for i, (kind, idx, side) in enumerate(mode.guard_ids):
            if kind != "surface":
                exp[i] = 1.0 if g_start[i] > 0 else -1.0
                if g_start[i] == 0.0:
                    exp[i] = -side
        return exp

    def _find_event(
        self,
        mode: _Mode,
        W: np.ndarray,
        a: float,
        b: float,
        y_a: np.ndarray,
        y_b: np.ndarray,
        signs: tuple[int, ...],
        skip_surface: int | None,
        partial: bool,
    ) -> tuple[float, int, np.ndarray] | None:
        """First guard crossing in (a, b] of a step; returns (tau, guard row, state)."""
        if not mode.guards.size:
            return None
        g_a = mode.guards @ y_a
        expected = self._expected_signs(mode, signs, g_a, skip_surface)
        fas = (g_a * expected).tolist()
        fbs = ((mode.guards @ y_b) * expected).tolist()
        best: tuple[float, int] | None = None
        coeff_all = W @ mode.guards.T  # (K, n_guards): Taylor coefficients of each guard
        slopes = (coeff_all[1] * expected).tolist()  # d(guard)/dtau at the step start
        rates_b: np.ndarray | None = None  # guard slopes at the step end, when needed
        for i, (kind, idx, side) in enumerate(mode.guard_ids):
            fa, fb = fas[i], fbs[i]
            just_crossed = kind == "surface" and idx == skip_surface
            if fb >= 0.0 and not just_crossed and not (fa > 0.0 and slopes[i] < 0.0):
                continue  # on its side at both ends, not heading into the surface at the start
            e = expected[i]
            coeffs = coeff_all[:, i] * e
            if just_crossed:
                # The step starts on this surface (round-off may put it a hair on the old
                # side): a new crossing needs the guard to go positive and then negative.
                ts = a + (b - a) * _SIXTEENTHS
                vals = (np.vander(ts, len(coeffs), increasing=True) @ coeffs).tolist()
                first_pos = next((q for q, v in enumerate(vals) if v > 0.0), None)
                if first_pos is None:
                    continue
                first_neg = next((q for q in range(first_pos + 1, len(vals)) if vals[q] < 0.0), None)
                if first_neg is None:
                    continue
                tau = poly_root(coeffs, float(ts[first_neg - 1]), float(ts[first_neg]), vals[first_neg - 1], vals[first_neg])
            elif fb >= 0.0:
                # both ends on the expected side: a swing through zero inside the step?
                # (slope into the surface at the start, out of it at the end)
                if rates_b is None:
                    rates_b = mode.guard_rates @ y_b
                if not rates_b[i] * e > 0.0:
                    continue
                ts = a + (b - a) * _THIRTY_SECONDS
                vals = (np.vander(ts - a, len(coeffs), increasing=True) @ coeffs).tolist()
                first_neg = next((q for q, v in enumerate(vals) if v < 0.0), None)
                if first_neg is None:
                    continue
                lo_t = a if first_neg == 0 else float(ts[first_neg - 1])
                lo_v = fa if first_neg == 0 else vals[first_neg - 1]
                tau = poly_root(coeffs, lo_t - a, float(ts[first_neg]) - a, lo_v, vals[first_neg]) + a
            elif self.zero_finder == "exact" or kind == "exit":
                tau = poly_root(coeffs, a, b, max(fa, 0.0), fb)
            else:
                tau = self._approximate_time(mode, W, a, b, y_a, y_b)
            if best is None or tau < best[0]:
                best = (tau, i)
        if best is None:
            return None
        tau, i = best
        return tau, i, self._eval_stack(W, tau)

    def _approximate_time(self, mode: _Mode, W: np.ndarray, a: float, b: float, y_a: np.ndarray, y_b: np.ndarray) -> float:
        """Thesis-style switching time: secant on Phi (Eq. 2.14), or the step end ('none')."""
        if self.zero_finder == "none":
            return b
        phi_a = self.sys.law_channel.condition_phi(y_a)
        phi_b = self.sys.law_channel.condition_phi(y_b)
        denom = abs(phi_a) + abs(phi_b)
        if denom == 0.0:
            return b
        return a + abs(phi_a) / denom * (b - a)

    def _handle_event(
        self,
        mode: _Mode,
        signs: tuple[int, ...],
        gi: int,
        y_ev: np.ndarray,
        J: np.ndarray,
        want_jacobian: bool,
    ) -> tuple[tuple[int, ...], np.ndarray, int | None]:
        guard = mode.guard_ids[gi]
        new_signs = self._after_event(signs, guard, y_ev, mode)
        if want_jacobian:
            new_mode = self.sys.mode(new_signs)
            f_a = mode.M @ y_ev
            f_b = new_mode.M @ y_ev
            g = mode.guards[gi]
            denom = float(g @ f_a)
            if denom != 0.0 and self.zero_finder == "exact":
                J = (np.eye(NSTATE) + np.outer(f_b - f_a, g) / denom) @ J
        skip = guard[1] if guard[0] == "surface" else self.sys.sliding_surface(signs, guard[1])
        return new_signs, J, skip
