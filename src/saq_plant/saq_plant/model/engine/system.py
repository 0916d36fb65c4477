"""``QuarterCarSystem``: the car, its channels and every mode's y' = M y with the step
grid's precomputed powers of expm(M h) (Eqs. 2.7-2.8)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
import numpy as np
from saq_plant.model.params import QuarterCarParams
from saq_plant.model.signals import friction_refusal
from saq_plant.model.engine.state import BASE_INPUTS, C, LawLike, NSTATE, S, SCAN_STEPS, TAYLOR_TERMS, U, U2, V1, V2, X1, X2, expm, read_only, unit_vector
from saq_plant.model.engine.channels import Channel, FrictionChannel, LawChannel

__all__ = ["QuarterCarSystem"]


# ----------------------------------------------------------------------------- system


@dataclass(frozen=True)
class SystemMode:
    """One branch of every discontinuous force, with its precomputed propagators."""

    key: tuple[int, ...]
    M: np.ndarray
    powers: np.ndarray  # (n_max + 1, 9, 9): expm(M h)^k, k = 0..n_max = min(n_steps, SCAN_STEPS)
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
            "z": unit_vector(X1) - unit_vector(X2),
            "vr": unit_vector(V1) - unit_vector(V2),
            "v1": unit_vector(V1),
            "v2": unit_vector(V2),
            "u": unit_vector(U),
            "u2": unit_vector(U2),
        }
        self.base_at_rest = bool(base_at_rest)
        if base_input == "ramp":
            self.x3_form, self.v3_form = unit_vector(S), unit_vector(C)
        else:
            self.x3_form = (0.0 if base_at_rest else A) * unit_vector(S)
            self.v3_form = (0.0 if base_at_rest else A * w) * unit_vector(C)
        self.tire_form = unit_vector(X2) - self.x3_form
        self.signal_forms["zt"] = self.tire_form  # x2 - x3 (signals.SIGNALS["zt"])
        damper_beta = np.zeros(NSTATE)
        damper_beta[V1] = -1.0 / m1
        damper_beta[V2] = 1.0 / m2

        self.law_channel = LawChannel(law, self.signal_forms, damper_beta)
        self.channels: list[Channel] = [self.law_channel]
        if params.friction_N > 0.0:
            refusal = friction_refusal(law)
            if refusal is not None:
                raise ValueError(f"friction_N: {refusal}")
            half = 0.5 * params.friction_N
            self.channels.append(FrictionChannel(V1, m1, half))
            self.channels.append(FrictionChannel(V2, m2, half))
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
        self._modes: dict[tuple[int, ...], SystemMode] = {}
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
            for signs in ch.region_signs():
                form = ch._spec_form(spec, signs)
                if np.abs(form[:4]).sum() > np.abs(worst[:4]).sum():
                    worst = form
        M += np.outer(ch.beta, worst)
        return M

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

    def mode(self, signs: tuple[int, ...]) -> SystemMode:
        cached = self._modes.get(signs)
        if cached is not None:
            return cached
        forces, sliding = self.equivalent_forces(signs)
        M = self.M0.copy()
        for ch, f in zip(self.channels, forces):
            M += np.outer(ch.beta, f)
        E = expm(M * self.h, self._scale)
        # E^0 .. E^n_max: the longest run of grid steps taken at once (``SCAN_STEPS``).
        n_max = min(self.n_steps, SCAN_STEPS)
        powers = np.empty((n_max + 1, NSTATE, NSTATE))
        powers[0] = np.eye(NSTATE)
        powers[1] = E
        filled = 1  # powers[0..filled] hold E^0..E^filled; double until n_max
        while filled < n_max:
            m = min(filled, n_max - filled)
            powers[filled + 1 : filled + 1 + m] = powers[1 : m + 1] @ powers[filled]
            filled += m
        taylor = np.empty((TAYLOR_TERMS, NSTATE, NSTATE))
        taylor[0] = np.eye(NSTATE)
        for i in range(1, TAYLOR_TERMS):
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
        mode = SystemMode(
            key=signs,
            M=M,
            powers=powers,
            taylor=taylor,
            forces=tuple(forces),
            guards=np.array(guards).reshape(len(guards), NSTATE),
            guard_ids=tuple(ids),
            sliding=tuple(sliding),
            guard_rates=np.array(guards).reshape(len(guards), NSTATE) @ M,
            surface_signs=read_only(np.array([float(signs[idx]) if kind == "surface" else 0.0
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
