"""The named objectives of the semi-active bound (``saq_sweep.bound.nlp``'s J): a home
of their own, light enough for the CLI to list them without importing the solver.

J = (1/T) int [rho_a x1''^2 + rho_t (K2 zt / m1)^2 + rho_z (w1^2 z)^2] dt: comfort and
road-holding as the two ends of the trade-off on which semi-active benchmarks are stated
(Poussot-Vassal, Spelta, Sename, Savaresi & Dugard 2012, Annu. Rev. Control 36(1):148,
Sec. 2: comfort from the sprung mass's acceleration, road-holding from the tyre's load
variation), and ``lqr`` as the registry's LQR laws weigh the states.  ``comfort`` keeps
1 % of weight on the tyre force (``COMFORT_TYRE_WEIGHT``): with none the problem is
nearly singular (the active optimum of acceleration alone is close to 0) and its
semi-active optimum does not settle as the grid is refined; ``acceleration`` is that
objective, for those who want it, with the grid check watching.
"""

from __future__ import annotations

from dataclasses import dataclass

from saq_controller.laws.lqr import ClippedLQR

__all__ = ["Objective", "OBJECTIVES", "DEFAULT_OBJECTIVE", "COMFORT_TYRE_WEIGHT"]


@dataclass(frozen=True)
class Objective:
    """The weights of J (module docstring): body acceleration, dynamic tyre force,
    deflection, each as an acceleration squared."""

    name: str
    rho_a: float
    rho_t: float
    rho_z: float
    about: str
    wk: bool = False    # the acceleration ISO 2631-1 Wk-weighted (the filter's states join the model)


#: The comfort objectives' small weight on the dynamic tyre force.  The body's
#: acceleration alone (``acceleration``) leaves the wheel free to ring: its optimum on
#: the 10 s class-C road kept moving by more than the grid check's 1 % at each halving
#: of the grid (1 and 2 kHz), where with this weight it settled within it (issue 28's
#: closing note has the runs) -- an optimum that keeps moving with the grid is not one,
#: and ``saq bound``'s grid check refuses to report it.
COMFORT_TYRE_WEIGHT = 0.01

#: The named weightings of ``saq bound --objective`` (module docstring).
OBJECTIVES: dict[str, Objective] = {o.name: o for o in (
    Objective("lqr", 1.0, ClippedLQR.rho_t, ClippedLQR.rho_z, "the registry's LQR weights (clipped-lqr, active-lqr)"),
    Objective("comfort", 1.0, COMFORT_TYRE_WEIGHT, 0.0,
              "the body's acceleration, with 1 % weight on the dynamic tyre force"),
    Objective("comfort-wk", 1.0, COMFORT_TYRE_WEIGHT, 0.0,
              "as comfort, the acceleration ISO 2631-1 Wk-weighted (a_w)", wk=True),
    Objective("acceleration", 1.0, 0.0, 0.0, "the body's acceleration alone (see the module docstring)"),
    Objective("road-holding", 0.0, 1.0, 0.0, "the dynamic tyre force alone"),
)}
DEFAULT_OBJECTIVE = "lqr"
