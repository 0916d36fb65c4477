"""Where a steady-state computation starts: from rest, the passive linear response, a
carried state, or probe states spread over the passive orbit (coexisting orbits)."""

from __future__ import annotations

import math
from collections.abc import Sequence
import numpy as np
from saq_plant.model.engine import C, NSTATE, ONE, S, QuarterCarSystem

__all__ = ["passive_guess", "rest_state", "start_state", "probe_states", "START_NAMES", "MAX_MULTIPLE"]


def _linear_response(system: QuarterCarSystem) -> tuple[np.ndarray, np.ndarray]:
    """(P, Q): the forced linear response x(t) = P sin wt + Q cos wt (x1, x1', x2, x2') of
    the car with a passive damper -- the law's own for a passive law, else zeta = 0.25 --
    plus the static part for a constant input (added to Q)."""
    if not system.law_channel.law.kind.switches:
        M = system.mode(tuple(1 for _ in range(system.n_surfaces))).M
    else:
        p = system.params
        c_guess = p.c_from_zeta(0.25)
        M = system.M0 + np.outer(system.law_channel.beta, c_guess * system.signal_forms["vr"])
    w = system.omega
    # y4(t) = P sin + Q cos: solve (M4 - derivative) for the forced response.
    A4 = M[:4, :4]
    bs, bc, b1 = M[:4, S], M[:4, C], M[:4, ONE]
    # d/dt (P s + Q c) = w (P c - Q s) = A4 (P s + Q c) + bs s + bc c + b1
    n = 4
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = A4
    big[:n, n:] = w * np.eye(n)
    big[n:, n:] = A4
    big[n:, :n] = -w * np.eye(n)
    rhs = -np.concatenate([bs, bc])
    zero = np.zeros(n)
    try:
        sol = np.linalg.solve(big, rhs)
        P, Q = sol[:n], sol[n:]
        if np.any(np.abs(b1) > 0):
            Q = Q + np.linalg.lstsq(A4, -b1, rcond=None)[0]
    except np.linalg.LinAlgError:
        return zero, zero
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        return zero, zero
    return P, Q


def passive_guess(system: QuarterCarSystem) -> np.ndarray:
    """A starting point only: the linear steady state of a passive damper at t = 0.

    For a passive law that is its own (exact) steady state; for an SA law, a passive
    zeta = 0.25 car.  The start of :func:`steady_state` before issue 14 (now
    ``start="passive"`` and probe 1 of :func:`probe_states`) and of the transient
    studies in ``saq_sweep.thesis.findings``; returns the state at t = 0 (sin = 0,
    cos = 1).
    """
    y = rest_state(system)
    y[:4] = _linear_response(system)[1]
    return y


#: Starting states of :func:`steady_state` by name: ``rest`` (x = x' = 0 at t = 0, the
#: thesis' simulations and a rig) and ``passive`` (:func:`passive_guess`, the start used
#: before issue 14; probe 1 of :func:`probe_states`).
START_NAMES = ("rest", "passive")
#: Largest period multiple m (subharmonic of order m) the steady test looks for.
MAX_MULTIPLE = 8
#: Blocks of m periods the from-start trajectory is integrated on after a Newton orbit
#: was found, to check it is heading there (``_Trajectory.accelerate``).
HEADING_BLOCKS = 3
#: Relative distance of the trajectory from a Newton orbit above which no heading check
#: is tried (the period map is far from linear there; the check itself decides below).
HEADING_RADIUS = 0.5
#: The heading check's tolerance: |e_j - J^j e_0| <= HEADING_RTOL |e_0| (plus round-off).
HEADING_RTOL = 0.05


def rest_state(system: QuarterCarSystem) -> np.ndarray:
    """The augmented state at rest at t = 0: x = x' = 0, x3 = A sin(0) = 0 (sin = 0,
    cos = 1) -- how the thesis' simulations (Ch. 3) and a shaker rig (Ch. 4) start."""
    y = np.zeros(NSTATE)
    y[C] = 1.0
    y[ONE] = 1.0
    return y


def start_state(system: QuarterCarSystem, start: str | Sequence[float] | np.ndarray) -> np.ndarray:
    """The augmented state at t = 0 for ``start``: a name of :data:`START_NAMES`, or the
    four numbers (x1, x1', x2, x2') in m and m/s (a stepped sine's previous final state,
    a probe)."""
    if isinstance(start, str):
        if start == "rest":
            return rest_state(system)
        if start == "passive":
            return passive_guess(system)
        raise ValueError(f"start: must be one of {', '.join(START_NAMES)} or four numbers (got {start!r})")
    x = np.asarray(start, dtype=float).reshape(-1)
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ValueError(f"start: four finite numbers x1, x1', x2, x2' expected (got {start!r})")
    y = rest_state(system)
    y[:4] = x
    return y


#: The additive (R2, Roberts 2018) low-discrepancy steps of :func:`probe_states`.
_R2 = (0.7548776662466927, 0.5698402909980532)


def probe_states(system: QuarterCarSystem, n: int) -> list[np.ndarray]:
    """``n`` deterministic starting states for ``--probe`` (a search for coexisting orbits).

    With P sin + Q cos the passive zeta = 0.25 linear steady state (:func:`passive_guess`),
    probe 1 is its state at t = 0 (Q: the start before issue 14) and probe k >= 2 is
    s_k (P sin theta_k + Q cos theta_k) -- the linear response at phase theta_k, scaled --
    with s_k = 4^(2 u_k - 1) in [1/4, 4] and theta_k = 2 pi v_k, where (u_k, v_k) =
    frac(0.5 + k (0.75488, 0.56984)) is the R2 low-discrepancy sequence: amplitudes and
    phases spread evenly whatever n.  Every probe starts at excitation phase 0.
    """
    if n < 0:
        raise ValueError(f"probe: must be >= 0 (got {n!r})")
    p, q = _linear_response(system)
    out = []
    for k in range(1, n + 1):
        if k == 1:
            s, th = 1.0, 0.0
        else:
            u, v = ((0.5 + k * a) % 1.0 for a in _R2)
            s, th = 4.0 ** (2.0 * u - 1.0), 2.0 * math.pi * v
        y = rest_state(system)
        y[:4] = s * (p * math.sin(th) + q * math.cos(th))
        out.append(y)
    return out


def divisors(m: int) -> list[int]:
    return [d for d in range(1, m) if m % d == 0]
