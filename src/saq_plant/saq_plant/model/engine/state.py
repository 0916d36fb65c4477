"""The exact engine's augmented state y = [x1, x1', x2, x2', sin wt, cos wt, 1, u, u2], its
indices, and the matrix exponential every mode is solved with (package docstring)."""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from saq_plant.model.kinds import SLIDING_ACCOUNTS, DeviceKind, KindLike

__all__ = ["X1", "V1", "X2", "V2", "S", "C", "ONE", "U", "U2", "NSTATE", "ZERO_FINDERS", "BASE_INPUTS", "LawLike", "KindLike", "DeviceKind", "SLIDING_ACCOUNTS", "ChatteringError"]

X1, V1, X2, V2, S, C, ONE, U, U2 = range(9)
NSTATE = 9
ZERO_FINDERS = ("exact", "secant", "none")

#: How the base moves: ``harmonic`` (x3 = A sin wt) or ``ramp`` (linear over each step).
BASE_INPUTS = ("harmonic", "ramp")

TAYLOR_TERMS = 26
#: Sample points inside a step where ``Simulator._find_event`` looks for a sign change
#: of a guard that starts on its surface (16ths, the end included) or may swing through
#: zero inside (32nds, both ends excluded).
SIXTEENTHS = np.arange(1, 17) / 16.0
THIRTY_SECONDS = np.arange(1, 32) / 32.0
SIXTEENTHS.setflags(write=False)
THIRTY_SECONDS.setflags(write=False)
#: Grid steps computed and screened for events at a time (``Simulator.run_steps``).
SCAN_STEPS = 256
ROOT_TOL_S = 1e-13


class ChatteringError(RuntimeError):
    """Events accumulate (Zeno behaviour): too many switchings in one period."""


class LawLike(Protocol):
    """What the engine needs of a control law (see ``saq_controller.laws``)."""

    name: str
    kind: KindLike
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


def read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def unit_vector(i: int) -> np.ndarray:
    v = np.zeros(NSTATE)
    v[i] = 1.0
    return v
