"""saq_plant.model.peaks: the continuous maxima of |x1''|, |x1 - x2|, |x2 - x3| (§3.2) -- the
ideal engine's exact refinement and the plant node's Hermite refinement agree."""

from __future__ import annotations

import numpy as np
import pytest

from saq_controller.laws import make_law
from saq_plant.model.engine import QuarterCarSystem, Simulator
from saq_plant.model.params import preset
from saq_plant.model.peaks import continuous_peaks, hermite_max, hermite_peaks, peak_forms, sample_peaks
from saq_plant.model.steady import passive_guess


def test_hermite_max_of_a_parabola_and_of_monotone_data() -> None:
    assert hermite_max(0.0, 0.0, 4.0, -4.0) == pytest.approx(1.0, rel=1e-15)  # 4 s (1 - s)
    assert hermite_max(-1.0, 2.0, 3.0, 3.0) == 2.0  # a straight line: the larger end


@pytest.mark.parametrize("law_name", ["passive", "type1", "type3", "type4"])
def test_exact_and_hermite_refinements_agree(law_name: str) -> None:
    """One period (lock-up and switchings included): both refinements find the same
    maxima to O(h^4) of the grid (64+ steps a period), and neither is below the sampled maxima."""
    p = preset("chalasani")
    law = make_law(law_name, {}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    system = QuarterCarSystem(p, law, 8.16, 0.01)  # type: ignore[arg-type]
    sim = Simulator(system)
    y = passive_guess(system)
    signs = system.initial_signs(y)
    for _ in range(30):
        res = sim.run_period(y, signs, record=True, want_jacobian=False)
        y, signs = res.y_end, res.signs_end

    def forms(mode):
        F = np.vstack(peak_forms(system, mode))
        return np.ascontiguousarray(F.T), np.ascontiguousarray((F @ mode.M).T)

    exact = continuous_peaks(system, res.segments)
    hermite = np.array(hermite_peaks([(s.mode, s.times, s.states) for s in res.segments], forms))
    sampled = sample_peaks(system, res.segments)
    # not below the sampled maxima, to round-off: where the maximum is at a sample point
    # the refinement evaluates it by another product (observed 1 ulp below: -1.1e-16 of
    # 0.94 for type 4, numpy 2.4.6)
    floor = sampled * (1.0 - 8.0 * np.finfo(float).eps)
    assert np.all(exact >= floor) and np.all(hermite >= floor)
    np.testing.assert_allclose(hermite, exact, rtol=1e-5)  # observed: <= 3.5e-6 (x2 - x3)
