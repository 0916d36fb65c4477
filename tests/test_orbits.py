"""Issue 14: subharmonics (period multiple m > 1), stepped-sine sweeps, ``--probe``
starts and the eight-column transmissibility CSV (old six-column CSVs still read)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import make_law
from saq_plant.model.engine import QuarterCarSystem, Simulator
from saq_plant.model.params import preset
from saq_plant.model.peaks import continuous_peaks
from saq_plant.model.steady import (SteadyState, Transmissibility, carried_start, distinct_orbits, log_omegas,
                                    passive_guess, probe_states, start_state, steady_state, sweep_iter,
                                    sweep_order)

P = preset("chalasani")
A = 0.01


def law(name: str, **gains):
    return make_law(name, gains, omega1_rad_s=P.omega1_rad_s, m1_kg=P.m1_kg)


@pytest.mark.parametrize("omega,m", [(3.5, 2), (float(log_omegas(1.0, 150.0, 40)[10]), 4)])
def test_type3_subharmonic_is_converged_and_checked_over_20_m_periods(omega, m):
    """Type 3 (Eq. 2.11, alpha = 1) from rest settles on a subharmonic: the response
    repeats after m excitation periods, not one.  Reported converged with its m, maxima
    over the m periods, a stable m-period map (Floquet radius < 1); plain integration
    from its final state over 20 m periods repeats with period m within 1e-12 (observed
    <= 6.0e-14; and not with any shorter one), and every block of m periods has the
    reported maxima within 1e-11 (observed <= 8.2e-13)."""
    lw = law("type3")
    r = steady_state(P, lw, omega, A)
    assert r.converged and r.period_multiple == m, (r.status, r.period_multiple, r.reason)
    assert 0.0 < r.floquet_radius < 1.0
    system = QuarterCarSystem(P, lw, omega, A)
    sim = Simulator(system, "exact")
    y = start_state(system, r.final_state)
    signs = system.initial_signs(y)
    ends, blocks, segs = [], [], []
    for k in range(20 * m):
        res = sim.run_period(y, signs, record=True, want_jacobian=False)
        segs.extend(res.segments)
        y, signs = res.y_end, res.signs_end
        ends.append(y[:4].copy())
        if (k + 1) % m == 0:
            blocks.append(continuous_peaks(system, segs))
            segs = []
    ends = np.array(ends)
    scale = np.max(np.abs(ends))
    assert np.max(np.abs(ends[m:] - ends[:-m])) <= 1e-12 * scale
    for d in range(1, m):
        if m % d == 0:
            assert np.max(np.abs(ends[d:] - ends[:-d])) > 1e-4 * scale, d
    want = np.array([r.T_acc, r.T_susp, r.T_tire]) * A * omega
    for b in blocks:
        np.testing.assert_allclose(b, want, rtol=1e-11)


def test_newton_off_finds_the_same_subharmonic():
    lw = law("type3")
    a = steady_state(P, lw, 3.5, A)
    b = steady_state(P, lw, 3.5, A, newton=False, tol=1e-11, max_periods=3000)
    assert a.period_multiple == b.period_multiple == 2
    assert abs(a.T_susp / b.T_susp - 1.0) < 2e-12  # observed 2.1e-13 (the plain run's tol 1e-11)
    assert math.isnan(b.floquet_radius)


def test_start_state_and_bad_starts():
    system = QuarterCarSystem(P, law("type1"), 10.0, A)
    rest = start_state(system, "rest")
    assert list(rest[:4]) == [0.0] * 4 and rest[4] == 0.0 and rest[5] == 1.0 and rest[6] == 1.0
    np.testing.assert_array_equal(start_state(system, "passive"), passive_guess(system))
    for bad in ("sideways", (1.0, 2.0), (0.0, 0.0, math.nan, 0.0)):
        with pytest.raises(ValueError, match="start"):
            start_state(system, bad)
    with pytest.raises(ValueError, match="tol"):
        steady_state(P, law("type1"), 10.0, A, tol=-1.0)
    with pytest.raises(ValueError, match="max_multiple"):
        steady_state(P, law("type1"), 10.0, A, max_multiple=0)


def test_probe_states_are_deterministic_and_spread():
    """Probe 1 is the passive zeta = 0.25 start used before issue 14; probes 2.. are the
    scaled linear response at R2 low-discrepancy phases and amplitudes (1/4 .. 4 x)."""
    system = QuarterCarSystem(P, law("type3"), 5.0, A)
    a, b = probe_states(system, 6), probe_states(system, 6)
    assert len(a) == 6 and all(np.array_equal(x, y) for x, y in zip(a, b))
    np.testing.assert_allclose(a[0], passive_guess(system), rtol=0, atol=1e-15)
    assert len({tuple(np.round(x[:4], 12)) for x in a}) == 6
    assert probe_states(system, 0) == []
    with pytest.raises(ValueError, match="probe"):
        probe_states(system, -1)


def test_stepped_sine_carries_the_state_on():
    """``up``/``down``: ascending / descending, each frequency from the previous one's
    final state (the first from rest)."""
    lw = law("type4")
    ws = [20.0, 10.0, 15.0]
    assert sweep_order(ws, "up") == [10.0, 15.0, 20.0] and sweep_order(ws, "down") == [20.0, 15.0, 10.0]
    assert sweep_order(ws, "rest") == ws
    with pytest.raises(ValueError, match="start"):
        sweep_order(ws, "sideways")
    got = list(sweep_iter(P, lw, ws, A, start="down"))
    assert [r.omega_rad_s for r in got] == [20.0, 15.0, 10.0]
    prev = None
    for r in got:
        ref = steady_state(P, lw, r.omega_rad_s, A, start=carried_start(prev))
        assert (r.T_acc, r.periods) == (ref.T_acc, ref.periods)
        assert len(r.final_state) == 4
        prev = r
    assert carried_start(None) == "rest"
    assert carried_start(SteadyState(1.0, A, "chattering", 3, *(math.nan,) * 3, final_state=(1, 2, 3, 4))) == "rest"


def test_distinct_orbits_groups_by_response():
    def ss(t: float, m: int = 1, status: str = "converged") -> SteadyState:
        return SteadyState(5.0, A, status, 10, t, 0.1, 0.01, period_multiple=m, floquet_radius=0.5)

    found = [("rest", ss(2.0)), ("probe 1", ss(2.0 * (1 + 1e-9))), ("probe 2", ss(3.0)),
             ("probe 3", ss(2.0, m=2)), ("probe 4", ss(math.nan, status="not_converged"))]
    orbits = distinct_orbits(found)
    assert [o.found_by for o in orbits] == [("rest", "probe 1"), ("probe 2",), ("probe 3",)]
    assert [o.period_multiple for o in orbits] == [1, 1, 2]


def test_csv_has_eight_columns_and_old_six_column_csvs_still_read():
    lw = law("type3")
    rs = [steady_state(P, lw, w, A) for w in (3.0, 3.5)]
    rs.append(SteadyState(4.1, A, "not_converged", 400, *(math.nan,) * 3, reason="x"))
    t = Transmissibility.from_results(rs)
    text = t.to_csv()
    lines = text.splitlines()
    assert lines[0] == "omega_rad_s,T_acc,T_susp,T_tire,status,periods,period_multiple,orbits"
    assert lines[1].endswith(",1,1") and lines[2].endswith(",2,1") and lines[3].endswith("not_converged,400,,0")
    back = Transmissibility.from_csv(text)
    assert list(back.period_multiple) == [1, 2, 0] and list(back.orbits) == [1, 1, 0]
    np.testing.assert_array_equal(back.T_acc[:2], t.T_acc[:2])
    old = ("omega_rad_s,T_acc,T_susp,T_tire,status,periods\n"
           "1.0,1.5,0.1,0.01,converged,3\n2.0,,,,not_converged,400\n")
    o = Transmissibility.from_csv(old)
    assert list(o.status) == ["converged", "not_converged"] and list(o.period_multiple) == [1, 0]
    assert list(o.orbits) == [1, 0] and o.T_acc[0] == 1.5 and math.isnan(o.T_acc[1])
    with pytest.raises(ValueError, match="header"):
        Transmissibility.from_csv("omega,T\n1,2\n")
    with pytest.raises(ValueError, match="fields"):
        Transmissibility.from_csv(lines[0] + "\n1.0,1.5,0.1,0.01,converged,3\n")
