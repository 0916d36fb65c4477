"""Steady-state rule on per-period peak windows (saq_sweep.analysis.windows), on synthetic peak
sequences whose limit is known exactly: the graph engine and ``saq report`` accept a
frequency only when its peaks are near their limit, not when they merely change slowly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_sweep.analysis.windows import WindowCriteria, _to_go, judge_windows

#: criteria as recorded in a segment marker before the drift / extrapolation tests
LEGACY = WindowCriteria.from_mapping({"tol": 1e-4, "block": 10, "block_tol": 2e-3, "block_spread": 0.02,
                                      "settle_periods": 2, "max_periods": 400})
NEW = WindowCriteria()
OMEGA, AMP = 30.0, 0.01


def _first_decision(values, criteria, omega=OMEGA):
    """Feed the windows one by one, as the sweep node does; (windows used, result)."""
    peaks = []
    for v in values:
        peaks.append(np.broadcast_to(np.asarray(v, dtype=float), (3,)).copy())
        res = judge_windows(peaks, [0] * len(peaks), omega, AMP, criteria)
        if res is not None:
            return len(peaks), res
    return len(peaks), None


def _error(res, limit=1.0):
    assert res is not None and res.status == "converged", res
    return abs(res.T_acc * AMP * OMEGA / limit - 1.0)


def test_legacy_mapping_keeps_the_old_two_window_rule():
    assert (LEGACY.drift_blocks, LEGACY.periodic_windows, LEGACY.min_segment_s) == (2, 2, 0.0)
    assert math.isinf(LEGACY.extrapolated_tol)
    assert WindowCriteria.from_mapping(NEW.as_dict()) == NEW  # recorded criteria round-trip


@pytest.mark.parametrize("r", [-0.9, -0.3, 0.5, 0.95, 0.999])
def test_aitken_distance_to_go_is_exact_for_a_geometric_decay(r):
    """P_n = 1 + c r^n: the distance still to go, |P_n - 1| / P_n, from three windows."""
    c = 0.02
    P = [np.array([1.0 + c * r**n, 2.0 + 2 * c * r**n, 3.0]) for n in range(30, 33)]
    exact = abs(c * r**32) / (1.0 + c * r**32)
    assert _to_go(P, 1e-4) == pytest.approx(exact, rel=1e-6)


def test_growing_or_alternating_growth_never_counts_as_settling():
    P = [np.full(3, 1.0 + 1e-3 * 1.1**n) for n in range(3)]
    assert math.isinf(_to_go(P, 1e-4))
    P = [np.full(3, 1.0 + 1e-3 * (-1.2) ** n) for n in range(3)]
    assert math.isinf(_to_go(P, 1e-4))


def test_slow_monotone_transient_is_not_taken_for_steady():
    """A transient decaying by 3 % a period (the sprung mode seen at 150 rad/s) changes
    the peaks by < 1e-4 a window while still 0.3 % off: the two-window rule stops there,
    the extrapolation waits until less than 0.1 % is left."""
    values = [1.0 + 0.05 * 0.97**n for n in range(400)]
    n_old, old = _first_decision(values, LEGACY)
    n_new, new = _first_decision(values, NEW)
    assert _error(old) > 2e-3
    assert _error(new) < 1.05e-3 and n_new > n_old


def test_two_coinciding_windows_of_a_wild_transient_are_not_steady():
    """Window 19 of a type 3 sweep at 95 rad/s: two windows agreed within 2.5e-5 while
    the response still swung by 100 % from window to window.  Three in a row do not."""
    rng = np.random.default_rng(3)
    values = list(1.0 + rng.uniform(-1.0, 1.0, 17)) + [1.8, 1.8 * (1 + 2.5e-5), 0.9]
    values += list(1.0 + rng.uniform(-1.0, 1.0, 5))
    n_old, old = _first_decision(values, LEGACY)
    assert n_old == 19 and old.status == "converged"
    n_new, new = _first_decision(values, NEW)
    assert new is None, (n_new, new)


def test_beating_transient_needs_five_agreeing_blocks():
    """A decaying transient that beats against the forced response (type 3's undamped
    'off' stage: 1/e in ~140 periods) spreads the peaks inside a block like a
    quasi-periodic response.  Two successive block maxima agree within 2e-3 while the
    envelope is still ~2 % above its limit; five blocks hold it back to < 1 %."""
    n = np.arange(400)[:, None]
    phase = np.array([0.0, 1.0, 2.0])  # each peak beats with its own phase (no coinciding windows)
    values = 1.0 + 0.05 * np.exp(-n / 140.0) * 0.5 * (1.0 + np.cos(2 * math.pi * n * 0.3137 + phase))
    _, old = _first_decision(values, LEGACY)
    _, new = _first_decision(values, NEW)
    assert old.reason.startswith("quasi-periodic") and _error(old) > 0.015
    assert new.reason.startswith("quasi-periodic") and _error(new) < 0.01


def test_stationary_quasi_periodic_peaks_are_accepted_as_their_envelope():
    """Peaks that wander in a fixed 0.8 % band (type 2* at 150 rad/s, 1 kHz) never drift:
    accepted after five blocks, reporting the band's top."""
    n = np.arange(400)
    values = 1.0 + 0.004 * np.cos(2 * math.pi * n * (math.sqrt(5) - 1) / 2)
    used, res = _first_decision(values, NEW)
    assert used == 5 * NEW.block + NEW.settle_periods
    assert _error(res, limit=1.004) < 2e-4


def test_a_frequency_gets_max_periods_and_min_segment_s_before_not_converged():
    """Non-periodic peaks: at 1 rad/s 400 periods are 42 min and decide; at 150 rad/s 400
    periods are 17 s, and the sweep goes on to 120 s (2 865 periods)."""
    rng = np.random.default_rng(5)
    values = 1.0 + rng.uniform(-0.3, 0.3, 3000)
    used, res = _first_decision(values, NEW, omega=1.0)
    assert used == 400 and res.status == "not_converged"
    used, res = _first_decision(values, NEW, omega=150.0)
    assert used == math.ceil(120.0 * 150.0 / (2 * math.pi)) and res.status == "not_converged"
    used, res = _first_decision(values, LEGACY, omega=150.0)
    assert used == 400


def test_a_period_four_response_is_a_converged_subharmonic_with_its_maxima():
    """Issue 14: windows that repeat after 4 (type 3 at 3.61 rad/s, the ideal engine's
    orbit: per-period T_acc 11.560, 11.371, 11.558, 11.357), approached geometrically:
    converged with period_multiple 4 and the maxima over the four phases; the old
    criteria (no subharmonic rule recorded) leave it to the block rule as before."""
    phases = np.array([11.560, 11.371, 11.558, 11.357])
    n = np.arange(200)
    values = phases[n % 4] * (1.0 + 0.05 * 0.6 ** n)
    used, res = _first_decision(values, NEW)
    assert res is not None and res.status == "converged" and res.period_multiple == 4, res
    assert used < 60  # well before the block rule could decide (5 blocks of 10)
    assert abs(res.T_acc * AMP * OMEGA / 11.560 - 1.0) < 1e-3
    _, old = _first_decision(values, LEGACY)
    assert old is None or old.period_multiple == 1


def test_period_one_with_alternating_decay_is_not_called_a_subharmonic():
    """A period-1 response approached with an alternating transient (r = -0.9 per
    window) has two phases that converge to the same value: period 1, never 2."""
    n = np.arange(400)
    values = 1.0 + 0.05 * (-0.9) ** n
    _, res = _first_decision(values, NEW)
    assert res is not None and res.status == "converged" and res.period_multiple == 1, res
    assert _error(res) < 2e-3


def test_noisy_non_periodic_windows_are_no_subharmonic():
    rng = np.random.default_rng(7)
    values = 1.0 + rng.uniform(-0.3, 0.3, 3000)
    _, res = _first_decision(values, NEW, omega=1.0)
    assert res.status == "not_converged"
