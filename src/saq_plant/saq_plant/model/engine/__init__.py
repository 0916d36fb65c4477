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

from saq_plant.model.engine.state import X1, V1, X2, V2, S, C, ONE, U, U2, NSTATE, ZERO_FINDERS, BASE_INPUTS, LawLike, KindLike, DeviceKind, SLIDING_ACCOUNTS, ChatteringError, expm
from saq_plant.model.engine.system import QuarterCarSystem
from saq_plant.model.engine.simulator import Simulator, PeriodResult, Segment, swings_through_zero, poly_eval, poly_root

__all__ = ["X1", "V1", "X2", "V2", "S", "C", "ONE", "U", "U2", "NSTATE", "ZERO_FINDERS", "BASE_INPUTS", "LawLike", "KindLike", "DeviceKind", "SLIDING_ACCOUNTS", "QuarterCarSystem", "Simulator", "PeriodResult", "Segment", "ChatteringError", "swings_through_zero", "expm", "poly_eval", "poly_root"]
