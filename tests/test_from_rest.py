"""Issue 14, must-show 1 (CI subset): the ideal engine's default steady state starts from
rest (x = x' = 0, x3 = A sin wt) and Newton shooting only accelerates the from-rest
transient, so its result equals long plain integration from rest (no Newton) within
1e-6 -- thesis laws of Table 2.1 / §3.4.2 at their Fig. 3.25 / Fig. 4.4 gains on
``chalasani`` (Table 3.1), A = 10 mm.

CI runs every 4th of the 40 log-spaced frequencies of 1-150 rad/s, plus type 3's
subharmonic at 3.614 rad/s (m = 4) and type 2's bounded non-periodic response at
28.2 rad/s, for all six laws (72 points).  Neither settling is accepted only where
named (type 2 at 28.2 rad/s, the plain run using all its 6000 periods), type 3 at
3.614 rad/s must converge with m = 4, and statuses must match everywhere (observed: the
other 71 converge in both, largest difference 3.5e-9, type 1).
``benchmarks/check_from_rest.py`` checks all 240 points with a 20 000-period reference
(at the time of writing: 240/240 agree in 353 s on 2 loaded cores; largest difference
6.8e-7, type 3 at 1.137 rad/s, where the default accepted the plain test's orbit;
5 points settle in neither: type 2 at 28.2 and 32.1, type 3 at 4.11, 6.87 and
32.1 rad/s).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from check_from_rest import THESIS_LAWS, compare  # noqa: E402

from saq_controller.laws import make_law
from saq_plant.model.params import preset
from saq_plant.model.steady import log_omegas, steady_state

P = preset("chalasani")
ALL = [float(w) for w in log_omegas(1.0, 150.0, 40)]
SUBSET = sorted(set(ALL[::4]) | {ALL[10], ALL[26]})  # 3.614 (type 3, m = 4), 28.23 (type 2 not periodic)
PLAIN_PERIODS = 6000
#: The points of SUBSET that settle in neither (named above): bounded, never periodic.
#: Only there may both report no numbers; anywhere else "neither converged" compares
#: nothing and fails.
NEITHER = {("type2", ALL[26])}
#: Converged points the docstring names, with their period multiple.
STATED = {("type3", ALL[10]): 4}


@pytest.mark.parametrize("name", THESIS_LAWS)
def test_default_equals_long_plain_integration_from_rest(name):
    law = make_law(name, {}, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)
    bad = []
    for w in SUBSET:
        a = steady_state(P, law, w, 0.01)
        b = steady_state(P, law, w, 0.01, newton=False, tol=1e-11, max_periods=PLAIN_PERIODS)
        ok, d = compare(a, b)
        why = "" if ok else "differ"
        if ok and not a.converged:  # same status, no numbers from either
            if (name, w) not in NEITHER:
                ok, why = False, "neither converged: nothing compared"
            elif b.periods < PLAIN_PERIODS:
                ok, why = False, f"plain reference stopped after {b.periods} periods ({b.status}), not its budget"
        if (name, w) in STATED and not (a.converged and a.period_multiple == STATED[name, w]):
            ok, why = False, f"stated converged with m = {STATED[name, w]}"
        if not ok:
            bad.append((w, why, a.status, a.period_multiple, b.status, b.period_multiple, d))
    assert not bad, (name, bad)
