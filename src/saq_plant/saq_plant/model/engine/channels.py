"""Channels of the exact engine: each discontinuous force (the SA law, Coulomb guide
friction) as guards -- linear forms g . y whose signs select its affine branch."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from saq_plant.model.signals import condition_on
from saq_plant.model.engine.state import LawLike, NSTATE, ONE, unit_vector


# ----------------------------------------------------------------------------- channels


class Channel:
    """A discontinuous force acting along ``beta`` (dy/dt += beta * F)."""

    #: What a sliding mode on this channel's surfaces is accounted as (``SLIDING_ACCOUNTS``).
    sliding_account: str = "none"
    beta: np.ndarray
    surfaces: list[np.ndarray]

    def force_form(self, signs: Sequence[int]) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


class LawChannel(Channel):
    """The SA damper: condition-function factors plus damper break velocities."""

    def __init__(self, law: LawLike, signal_forms: dict[str, np.ndarray], beta: np.ndarray) -> None:
        self.law = law
        self.sliding_account = law.kind.sliding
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
        # A break on a surface a factor already has (vr = 0 under type 4's factor vr) is
        # read from that factor's sign, not guarded twice: two guards on one surface may be
        # crossed one at a time, and the stroke's coefficient then lags the stroke.
        self.break_sign_index: list[int] = []  # per breakpoint: its sign's index in the channel's signs
        self.break_forms: list[np.ndarray] = []
        for b in self.breakpoints:
            form = vr - b * unit_vector(ONE)
            same = [i for i, f in enumerate(self.factor_forms) if np.array_equal(f, form)]
            if same:
                self.break_sign_index.append(same[0])
            else:
                self.break_sign_index.append(self.n_factors + len(self.break_forms))
                self.break_forms.append(form)
        self.surfaces = self.factor_forms + self.break_forms
        self._cache: dict[tuple[int, ...], np.ndarray] = {}

    def is_on(self, signs: Sequence[int]) -> bool:
        return condition_on(self.law.phi_sign, signs[: self.n_factors])

    def _spec_form(self, spec: Any, signs: Sequence[int]) -> np.ndarray:
        form = np.zeros(NSTATE)
        for name, coeff in spec.linear.items():
            form += coeff * self.signal_forms[name]
        if spec.damper is not None:
            # Region among this damper's own breakpoints, from the channel's break signs.
            own = spec.damper.breakpoints_m_s()
            region = 0
            for b, k in zip(self.breakpoints, self.break_sign_index):
                if b in own and signs[k] > 0:
                    region += 1
            slope, intercept = spec.damper.piece(region)
            form += slope * self.signal_forms["vr"] + intercept * unit_vector(ONE)
        return form

    def region_signs(self) -> list[tuple[int, ...]]:
        """One sign pattern per velocity region of the breakpoints (factors otherwise +)."""
        out = []
        for r in range(len(self.breakpoints) + 1):
            signs = [1] * self.n_factors + [-1] * len(self.break_forms)
            for k, index in enumerate(self.break_sign_index):
                signs[index] = 1 if k < r else -1
            out.append(tuple(signs))
        return out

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


class FrictionChannel(Channel):
    """Coulomb guide friction on one mass, F_f/2 against its velocity (Eqs. 5.3-5.4)."""

    sliding_account = "stick"

    def __init__(self, velocity_index: int, mass_kg: float, level_N: float) -> None:
        self.beta = -unit_vector(velocity_index) / mass_kg
        self.level = level_N
        self.surfaces = [unit_vector(velocity_index)]

    def force_form(self, signs: Sequence[int]) -> np.ndarray:
        return self.level * signs[0] * unit_vector(ONE)
