"""Periodic steady state under harmonic base input and the transmissibility sweep.

**Start.** For each excitation frequency w the quarter car starts from rest, x = x' = 0
at t = 0 with x3 = A sin wt, as the thesis' simulations (Ch. 3) and a shaker rig
(Ch. 4) do (``start="rest"``, the default; ``"passive"`` or four numbers give other
starts: a stepped sine's previous state, ``--probe``).  It is integrated period by
period (``saq_plant.model.engine``) until the response repeats: the relative change of
the three peaks max|x1''|, max|x1 - x2|, max|x2 - x3| is below ``tol`` (1e-6) and the
state at the period boundaries repeats -- after one period, or after m <= 8 periods
(a **subharmonic** of order m, ``period_multiple``; its maxima are taken over the m
periods, and every proper divisor d of m must leave a lag-d difference above 100 tol).

**Finding the orbit.** Newton shooting on the m-period map (its exact Jacobian, with
saltation matrices, comes from the engine) may only *accelerate* the from-rest
transient towards the orbit it is heading to (``_Trajectory.accelerate``): from the
trajectory's current state y_k it finds an m-periodic orbit z, which is accepted only
if its Floquet multipliers lie inside the unit circle (``floquet_radius`` < 1), y_k lies
within 50 % of it, and the trajectory integrated on for 3 more blocks of m periods
follows the linearisation about z (|e_j - J^j e_0| <= 0.05 |e_0|, e_j = y_{k+jm} - z).
Otherwise the plain integration carries on (attempts at growing intervals, and
whenever the plain test passes -- a slow transient still moves while two periods agree
within tol, so the orbit is then polished by Newton).  The accepted orbit must pass the
plain test itself: two blocks integrated from z one after the other.  For all six
thesis laws on ``chalasani`` at 40 log-spaced frequencies of 1-150 rad/s this equals
long plain integration from rest within 1e-6 (``tests/test_from_rest.py``,
``benchmarks/check_from_rest.py``).

Transmissibilities are those of §3.2 / Fig. 3.2 (ratios to the input velocity A w):

    T_acc = max|x1''| / (A w),   T_susp = max|x1 - x2| / (A w),   T_tire = max|x2 - x3| / (A w)

with maxima of the continuous response (local extrema refined on the exact solution,
one-sided limits at switching instants included), not of samples
(``saq_plant.model.peaks.continuous_peaks``).

A run that does not settle reports its status instead of numbers:
``not_converged`` (bounded, periods still differ after ``max_periods``),
``diverged`` (the response grows without bound or becomes non-finite), or
``chattering`` (more switchings per period than the engine allows -- Zeno).  An on-off
law whose Filippov solution slides on a switching surface (type 2 on x1' = 0) is
``converged``: the numbers are the limit of infinitely fast switching, and
``sliding_fraction`` / ``sliding_surface`` say how much of the period it slides, where.

**Sweeps** (:func:`sweep_iter`): every frequency from rest, or a stepped sine
(``up``/``down``: each frequency starts from the previous one's final state, as a rig
steps its shaker); ``--probe N`` adds N deterministic starts per frequency
(:func:`probe_states`) and lists the distinct stable orbits found
(:func:`distinct_orbits`).
"""

from __future__ import annotations

from saq_plant.model.steady.results import STATUSES, SteadyState, TimeHistory, Orbit, DEFAULT_MAX_PERIODS
from saq_plant.model.steady.starts import passive_guess, rest_state, start_state, probe_states, START_NAMES, MAX_MULTIPLE
from saq_plant.model.steady.shooting import steady_state, distinct_orbits, same_orbit
from saq_plant.model.steady.sweep import sweep, Transmissibility, log_omegas, SWEEP_STARTS, sweep_order, sweep_iter, carried_start, with_probes

__all__ = ["STATUSES", "SteadyState", "TimeHistory", "steady_state", "sweep", "Transmissibility", "log_omegas", "passive_guess", "rest_state", "start_state", "probe_states", "Orbit", "distinct_orbits", "same_orbit", "START_NAMES", "SWEEP_STARTS", "sweep_order", "sweep_iter", "carried_start", "with_probes", "MAX_MULTIPLE", "DEFAULT_MAX_PERIODS"]
