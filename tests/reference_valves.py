"""The laws whose damper force is continuous in the state, as their papers state them,
for the independent reference of ``tests/reference_ivp.py`` (numpy and scipy only; no
code shared with ``saq_controller`` or ``saq_plant``).

Each law is written the way its source writes it, not the way SAQ implements it:

* ``add`` (Savaresi, Silani & Bittanti 2005, ASME JDSMC 127(2)): a two-state valve,
  c_max where x1''·vr > 0, else c_min.  x1'' = -(K1 z + F)/m1 (Eq. 2.7) depends on the
  setting itself, so the rule is a relay in the force: with an instantaneous valve the
  motion is the Filippov solution, the limit of a valve that follows its setting with a
  lag tau -> 0.  ``fast_valve_force`` computes that limit from the rule as a black box:
  the force moves towards c_max vr while the rule says "firm" and towards c_min vr
  while it says "soft"; its attractor on [c_min vr, c_max vr] is the firm end if the
  rule says firm there, the soft end if it says soft there, or an interior point where
  the rule turns from firm (towards the soft end) to soft (towards the firm end).  The
  candidate interior points are where one of the rule's decision functions vanishes
  (for ADD: x1''(F) = 0); the rule decides which of them attract.  SAQ states the
  result as a projection of -K1 z (``saq_controller.laws.clipped``); this reference
  never uses that formula.
* ``shadd`` (Savaresi & Spelta 2007, ASME JDSMC 129(4)): the same valve, sky-hook's
  rule (firm where x1'·vr > 0) where x1''² <= alpha² x1'², ADD's elsewhere; candidates
  where x1''(F) is 0, alpha x1' or -alpha x1'.
* ``pdd`` (Morselli & Zanasi 2008, Mechatronics 18): the coefficient c = -K1 z / vr that
  neutralises the spring force, limited to [c_min, c_max]; F = c vr.
* ``clipped-lqr`` (Butsuen 1989; Karnopp's clipped-optimal): F* = -K x with K from the
  Riccati equation (``scipy.linalg.solve_continuous_are``, not python-control) of the
  quadratic cost SAQ documents, delivered where cmin vr² <= F* vr <= cmax vr², else
  the nearer end of the range.
* ``active-lqr``: F = F*, any sign.

Every force here is continuous and piecewise linear in the state; ``kink_functions``
are continuous functions whose zeros contain every kink (where the attractor or the
clip changes), so the reference restarts its integrator there and never steps across
one.  Forces are vectorised over columns of ``y`` (shape (4,) or (4, n)).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are

#: The laws this module computes.
VALVE_LAWS = ("add", "shadd", "pdd", "clipped-lqr", "active-lqr")

#: Offset (relative to the range's width) at which the rule is probed on either side of
#: a candidate attractor; far below any distance between two candidates on the orbits tried.
PROBE = 1e-9
#: How far outside [lo, hi] (relative to the width) a candidate still counts as at that end:
#: round-off of a candidate computed by another formula (seen: SH-ADD at 12 rad/s on
#: another BLAS kernel).
ENDS_SLACK = 1e-12


class HysteresisError(Exception):
    """The fast-valve limit has more than one attractor: the Filippov solution is not unique."""


def lqr_gain(m1: float, m2: float, k1: float, k2: float, rho_z: float, rho_t: float, rho_f: float) -> np.ndarray:
    """K of F* = -K x, x = (z, x1', zt, x2') (z = x1 - x2, zt = x2 - x3), minimising
    J = integral of x1''^2 + rho_z (w1^2 z)^2 + rho_t (K2 zt / m1)^2 + rho_f (F / m1)^2
    (``saq_controller.laws.lqr``'s documented cost, written out here again): Q, R and
    the cross term N from the outputs, then the continuous algebraic Riccati equation."""
    a = np.array([[0.0, 1.0, 0.0, -1.0], [-k1 / m1, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [k1 / m2, 0.0, -k2 / m2, 0.0]])
    b = np.array([[0.0], [-1.0 / m1], [0.0], [1.0 / m2]])
    # Each cost term as (row of C, entry of D): the term is (C x + D F)^2 times its weight.
    terms = [(np.array([-k1 / m1, 0.0, 0.0, 0.0]), -1.0 / m1, 1.0),  # x1''
             (np.array([k1 / m1, 0.0, 0.0, 0.0]), 0.0, rho_z),  # w1^2 z
             (np.array([0.0, 0.0, k2 / m1, 0.0]), 0.0, rho_t),  # K2 zt / m1
             (np.zeros(4), 1.0 / m1, rho_f)]  # F / m1
    q = sum(w * np.outer(c, c) for c, _, w in terms)
    r = np.array([[sum(w * d * d for _, d, w in terms)]])
    n = sum(w * d * c for c, d, w in terms).reshape(4, 1)
    p = solve_continuous_are(a, b, q, r, s=n)
    return np.linalg.solve(r, b.T @ p + n.T).ravel()


def fast_valve_force(firm, lo: np.ndarray, hi: np.ndarray, candidates: list[np.ndarray]) -> np.ndarray:
    """The force a two-state valve (``firm(F)``: the rule's choice at force F, a boolean
    array) settles on in the limit of an instantaneous valve (module docstring)."""
    if np.ndim(lo) == 0 and np.ndim(hi) == 0:
        return _fast_valve_scalar(firm, float(lo), float(hi), [float(c) for c in candidates])
    lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
    width = hi - lo
    found = []  # (attracts, force) per candidate; a candidate at an end may repeat that end
    for end, attracts in ((hi, firm(hi)), (lo, ~firm(lo))):
        found.append((attracts, end))
    slack = ENDS_SLACK * np.abs(width)
    for c in candidates:
        # a candidate computed at an end can land a few ulps outside it: in, at that end
        inside = (c >= np.minimum(lo, hi) - slack) & (c <= np.maximum(lo, hi) + slack)
        c = np.clip(c, np.minimum(lo, hi), np.maximum(lo, hi))
        found.append((inside & firm(c - PROBE * width) & ~firm(c + PROBE * width), c))
    low = np.full(lo.shape, np.inf)
    high = np.full(lo.shape, -np.inf)
    for attracts, f in found:
        low = np.where(attracts, np.minimum(low, f), low)
        high = np.where(attracts, np.maximum(high, f), high)
    moving = width != 0.0
    if np.any(moving & ~(high - low <= 1e-12 * np.abs(width))):
        raise HysteresisError("the fast valve has no single attractor at one state "
                              f"({int(np.sum(moving & ~np.isfinite(low)))} without any)")
    return np.where(moving, low, 0.0)


def _fast_valve_scalar(firm, lo: float, hi: float, candidates: list[float]) -> float:
    """``fast_valve_force`` at one state, in plain floats (the integrator's right-hand side)."""
    width = hi - lo
    if width == 0.0:
        return 0.0
    found = [f for f, attracts in ((hi, bool(firm(hi))), (lo, not firm(lo))) if attracts]
    a, b = min(lo, hi), max(lo, hi)
    slack = ENDS_SLACK * abs(width)
    # a candidate computed at an end can land a few ulps outside it: in, at that end
    inside = [min(max(c, a), b) for c in candidates if a - slack <= c <= b + slack]
    found += [c for c in inside if firm(c - PROBE * width) and not firm(c + PROBE * width)]
    if not found or max(found) - min(found) > 1e-12 * abs(width):
        raise HysteresisError(f"the fast valve has {len(found)} attractors at one state")
    return min(found)


class ValveLaw:
    """One of ``VALVE_LAWS`` on a quarter car (SI): ``force(t, y)`` and ``kink_functions``."""

    def __init__(self, law: str, gains: dict[str, float], m1: float, m2: float, k1: float, k2: float,
                 base) -> None:
        if law not in VALVE_LAWS:
            raise ValueError(f"law: {law!r} is not one of {VALVE_LAWS}")
        self.law, self.g = law, gains
        self.m1, self.k1 = m1, k1
        self.base = base  # t -> x3 (m)
        if law.endswith("lqr"):
            self.k_gain = lqr_gain(m1, m2, k1, k2, gains["rho_z"], gains["rho_t"], gains["rho_f"])

    def _accel(self, y: np.ndarray, f: np.ndarray) -> np.ndarray:
        return -(self.k1 * (y[0] - y[2]) + f) / self.m1  # x1'', Eq. 2.7

    def _force_at_accel(self, y: np.ndarray, acc: np.ndarray) -> np.ndarray:
        return -self.k1 * (y[0] - y[2]) - self.m1 * acc  # the F that gives x1'' = acc

    def demand(self, t, y: np.ndarray) -> np.ndarray:
        """F* of the LQR laws: -K (z, x1', zt, x2')."""
        x = np.array([y[0] - y[2], y[1], y[2] - self.base(t), y[3]], dtype=float)
        return -np.tensordot(self.k_gain, x, axes=1)

    def candidates(self, t, y: np.ndarray) -> list[np.ndarray]:
        """Forces where the force law's pieces meet (the attractors' candidates, the
        demanded force)."""
        if self.law == "add" or self.law == "pdd":
            return [self._force_at_accel(y, 0.0 * y[1])]
        if self.law == "shadd":
            a = self.g["alpha"] * y[1]
            return [self._force_at_accel(y, s * a) for s in (0.0, 1.0, -1.0)]
        return [self.demand(t, y)]

    def force(self, t, y: np.ndarray) -> np.ndarray:
        if self.law == "active-lqr":
            return self.demand(t, y)
        vr = y[1] - y[3]
        lo, hi = self.g["c_min"] * vr, self.g["c_max"] * vr
        if self.law == "add":
            return fast_valve_force(lambda f: self._accel(y, f) * vr > 0.0, lo, hi, self.candidates(t, y))
        if self.law == "shadd":
            def firm(f):
                acc = self._accel(y, f)
                sky = acc * acc <= self.g["alpha"] ** 2 * y[1] ** 2
                return np.where(sky, y[1] * vr > 0.0, acc * vr > 0.0)
            return fast_valve_force(firm, lo, hi, self.candidates(t, y))
        if self.law == "pdd":
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.clip(-self.k1 * (y[0] - y[2]) / vr, self.g["c_min"], self.g["c_max"])
            return np.where(vr != 0.0, c * vr, 0.0)
        f_star = self.demand(t, y)
        power = f_star * vr  # the delivered force keeps c_min vr^2 <= F vr <= c_max vr^2
        return np.where(power > hi * vr, hi, np.where(power < lo * vr, lo, f_star))

    def kink_functions(self, t, y: np.ndarray) -> list[float]:
        """Continuous functions of the state whose zeros hold every kink of ``force``."""
        if self.law == "active-lqr":
            return []
        vr = y[1] - y[3]
        lo, hi = self.g["c_min"] * vr, self.g["c_max"] * vr
        out = [vr]
        if self.law == "shadd":
            out.append(y[1])
        for c in self.candidates(t, y):
            out += [c - hi, c - lo]
        return [float(v) for v in out]
