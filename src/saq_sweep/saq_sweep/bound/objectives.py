"""The named objectives of the semi-active bound (``saq_sweep.bound.nlp``'s J): a home
of their own, light enough for the CLI to list them without importing the solver.

J = (1/T) int [rho_a x1''^2 + rho_t (K2 zt / m1)^2 + rho_z (w1^2 z)^2] dt: comfort and
road-holding as the two ends of the trade-off on which semi-active benchmarks are stated
(Poussot-Vassal, Spelta, Sename, Savaresi & Dugard 2012, Annu. Rev. Control 36(1):148,
Sec. 2: comfort from the sprung mass's acceleration, road-holding from the tyre's load
variation), and ``lqr`` as the registry's LQR laws weigh the states.
"""

from __future__ import annotations

from dataclasses import dataclass

from saq_controller.laws.lqr import ClippedLQR

__all__ = ["Objective", "OBJECTIVES", "DEFAULT_OBJECTIVE"]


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


#: The named weightings of ``saq bound --objective`` (module docstring).
OBJECTIVES: dict[str, Objective] = {o.name: o for o in (
    Objective("lqr", 1.0, ClippedLQR.rho_t, ClippedLQR.rho_z, "the registry's LQR weights (clipped-lqr, active-lqr)"),
    Objective("comfort", 1.0, 0.0, 0.0, "the body's acceleration alone"),
    Objective("comfort-wk", 1.0, 0.0, 0.0, "the body's acceleration alone, ISO 2631-1 Wk-weighted (a_w)", wk=True),
    Objective("road-holding", 0.0, 1.0, 0.0, "the dynamic tyre force alone"),
)}
DEFAULT_OBJECTIVE = "lqr"
