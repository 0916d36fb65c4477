"""Predicted switch timing (saq_controller.node, saq_plant.node): the controller's
extrapolated switch instant, its force-step-aware x1' integral, and the plant's split
control period -- without ROS."""

from __future__ import annotations

import math

import numpy as np

from saq_controller.node import ControllerConfig, ControllerCore
from saq_plant.core import PlantConfig, PlantCore, command_from_data, switch_from_data
from saq_plant.model.engine import V1, V2, X1, X2
from saq_plant.model.params import preset
from saq_plant.model.stepper import DamperCommand
from saq_plant.shared.protocol import SWITCH_SUBSTEPS

DT = 1e-3
NS = 1_000_000


def _core(timing: str, **replace_config) -> ControllerCore:
    from dataclasses import replace

    config = ControllerConfig.from_values({"law": "type2star", "switch_timing": timing, "v1_source": "accelerometer"})
    return ControllerCore(replace(config, **replace_config))


def test_predicted_switch_instant_and_exact_integral_across_the_force_steps():
    """Type 2* (Phi = x1' vr, §3.4.2).  Sample k: x1' = +eps falling at a0 = -2 m/s^2,
    vr > 0, the damper 'off' until now: the controller turns it 'on' and, as x1' reaches
    zero at eps/|a0| inside the period, sends that instant (on the dt/64 grid) with the
    'off' stage.  The acceleration is then a0 - c vr/m1 on [0, tau) and a0 after (Eq. 2.7:
    a force step dF makes x1'' jump by -dF/m1); the controller's x1' integral over the
    period, from the samples a0 and a0 alone, equals the exact a0 dt - (c vr/m1) tau.
    (m2 = 0 here switches off the second-order kink term, tested separately below.)"""
    core = _core("predicted", m2_kg=0.0)
    c, c0 = core.law.c_Ns_m, core.law.c0_Ns_m
    m1 = core.config.m1_kg
    a0, vr, eps = -2.0, 0.05, 3e-4
    first = core.command(0, 0.0, vr, a0)  # x1' = 0: Phi = 0, 'off'; no rates yet
    assert first[0] == 0.0 and first[4] == -1.0
    core.v1 = eps - a0 * DT  # prime the estimator's state: the trapezoid step adds a0 dt
    data = core.command(NS, 0.0, vr, a0)
    assert math.isclose(core.v1, eps, rel_tol=1e-12)
    q = round(eps / -a0 / DT * SWITCH_SUBSTEPS)
    assert data[0] == 1.0 and data[1] == c + c0  # on now
    assert data[4] == q * DT / SWITCH_SUBSTEPS and data[5] == 0.0 and data[6] == c0  # off at tau
    tau = data[4]
    data2 = core.command(2 * NS, 0.0, vr, a0)
    exact = eps + a0 * DT - c * vr / m1 * tau
    assert math.isclose(core.v1, exact, rel_tol=1e-12, abs_tol=1e-15)
    assert data2[0] == 0.0  # the sample confirms the stage the plant switched to
    # Without the corrections the trapezoid would give eps + a0 dt: off by c vr tau / m1.
    assert abs(exact - (eps + a0 * DT)) > 1e-5


def test_kink_correction_makes_the_integral_exact_for_a_slope_change():
    """Type 2* with x1' > 0 rising and vr = +eps falling at r: vr reaches zero at
    tau = eps/|r| (chosen on the dt/64 grid, so the force has no step there), the stage
    goes from c + c0 to c0 and dF/dt from (c + c0) r to c0 r: x1'' kinks by
    dS = c r / m1 (Eq. 2.7).  For any piecewise-linear x1'' with that kink the
    controller's integral over the period is exact."""
    core = _core("predicted")
    c, m1 = core.law.c_Ns_m, core.config.m1_kg
    q = 23
    tau = q * DT / SWITCH_SUBSTEPS
    r = -40.0
    eps = -r * tau
    a0, s = 1.5, 300.0  # x1'' at t_k and its slope before the kink (arbitrary)
    core.v1 = 0.02  # x1' > 0: 'on' from the first sample, no force step at t_k
    assert core.command(0, 0.0, eps - r * DT, a0)[0] == 1.0
    data = core.command(NS, 0.0, eps, a0)
    assert data[0] == 1.0 and data[4] == tau and data[5] == 0.0
    v1_k = core.v1
    kink = c * r / m1
    a_next = a0 + s * DT + kink * (DT - tau)
    core.command(2 * NS, 0.0, eps + r * DT, a_next)
    exact = v1_k + a0 * DT + s * DT**2 / 2 + kink * (DT - tau) ** 2 / 2
    assert math.isclose(core.v1, exact, rel_tol=1e-10), (core.v1, exact)
    plain = v1_k + 0.5 * (a0 + a_next) * DT
    assert abs(plain - exact) > 1e-7  # the trapezoid alone misses it


def test_sampled_timing_sends_four_values_and_plain_trapezoid():
    core = _core("sampled")
    assert len(core.command(0, 0.0, 0.05, -2.0)) == 4
    core.command(NS, 0.0, 0.05, -1.0)
    assert math.isclose(core.v1, 0.5 * (-2.0 - 1.0) * DT, rel_tol=1e-15)


def test_split_period_with_one_command_equals_the_plain_step():
    """The plant's two sub-steps (q dt/64, then the rest) under one command reproduce
    the single exact step (state and window maxima to round-off)."""
    cfg = PlantConfig.from_values({"preset": "chalasani", "control_period_s": DT, "switch_time_s": 0.0})
    a, b = PlantCore(cfg), PlantCore(cfg)
    for core in (a, b):
        core.start_segment(0, 30.0, 0.01, 0.0)
    on = DamperCommand("viscous", coefficient_Ns_m=3000.0)
    for k in range(150):
        a.advance(on)
        b.y, _, _, peaks = b._split_step(on, on, 1 + (7 * k) % (SWITCH_SUBSTEPS - 1))
        b.k += 1
        scale = np.max(np.abs(a.y[:4]))
        np.testing.assert_allclose(b.y[:4], a.y[:4], rtol=0, atol=1e-12 * scale)


def test_plant_switches_inside_the_period_only_with_an_instant_actuator():
    data = [1.0, 3000.0, 0.0, 0.0, 0.4e-3, 0.0, 600.0]
    for switch_time, expected in ((0.0, 1), (0.18, 0)):
        cfg = PlantConfig.from_values({"preset": "chalasani", "control_period_s": DT, "switch_time_s": switch_time})
        core = PlantCore(cfg)
        core.start_segment(0, 30.0, 0.01, 0.0)
        fs = cfg.failsafe_command()
        core.advance(command_from_data(data, cfg.damper_model, fs), switch=switch_from_data(data, cfg.damper_model, fs))
        assert core.split_periods == expected
        if expected:
            assert core.actuator.current.coefficient_Ns_m == 600.0 and core.actuator.switches == 1
    assert switch_from_data([1.0, 3000.0, 0.0, 0.0], "viscous", DamperCommand()) is None
    assert switch_from_data([1.0, 3000.0, 0.0, 0.0, -1.0, 1.0, 3000.0], "viscous", DamperCommand()) is None


def _lockstep_worst(law_name: str, omega: float, timing: str, windows: int, v1_source: str = "accelerometer") -> float:
    """Largest relative difference of the last 20 window peaks to the ideal engine, in
    the graph's exchange without ROS (PlantCore <-> ControllerCore, 1 kHz)."""
    from saq_controller.laws import make_law
    from saq_plant.model.steady import steady_state

    p = preset("chalasani")
    ideal = steady_state(p, make_law(law_name, {}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg), omega, 0.01)
    assert ideal.converged
    ref = np.array([ideal.T_acc, ideal.T_susp, ideal.T_tire]) * 0.01 * omega
    cfg = PlantConfig.from_values({"preset": "chalasani", "control_period_s": DT, "switch_time_s": 0.0})
    plant, fs = PlantCore(cfg), cfg.failsafe_command()
    ctl = ControllerCore(ControllerConfig.from_values({"law": law_name, "switch_timing": timing, "v1_source": v1_source}))
    measured_v1 = v1_source == "state"
    plant.start_segment(0, omega, 0.01, 0.0)
    peaks = []
    for _ in range(windows * plant.window_len):
        y = plant.y
        data = ctl.command(plant.stamp_ns, y[X1] - y[X2], y[V1] - y[V2], plant.last_acc,
                           float(y[V1]) if measured_v1 else None)
        rep = plant.advance(command_from_data(data, cfg.damper_model, fs),
                            switch=switch_from_data(data, cfg.damper_model, fs))
        if rep is not None:
            peaks.append(rep.peaks)
    return float(np.max(np.abs(np.array(peaks[-20:]) / ref - 1.0)))


def test_continuous_law_holds_the_force_demanded_at_mid_period():
    """Type 3 (Eq. 2.11) at 8.16 rad/s: with ``predicted`` timing the controller holds
    F* extrapolated to the middle of the period (removing the zero-order hold's mean
    delay of dt/2): the difference to the ideal engine drops from ~0.5 % to < 0.005 %
    (observed 4.8e-3 sampled, 6.9e-6 predicted)."""
    sampled = _lockstep_worst("type3", 8.16, "sampled", 60)
    predicted = _lockstep_worst("type3", 8.16, "predicted", 60)
    assert predicted < 5e-5 < 0.002 < sampled, (predicted, sampled)


def test_lockstep_loop_type2star_30_rad_s_matches_the_ideal_engine():
    """Type 2* at 30 rad/s: with predicted timing the window peaks stay within 0.2 % of
    the ideal engine; with sampled timing they do not (O(omega dt) switching delay).
    Observed: predicted 5.6e-4, sampled 4.6e-2."""
    predicted = _lockstep_worst("type2star", 30.0, "predicted", 200)
    sampled = _lockstep_worst("type2star", 30.0, "sampled", 200)
    assert predicted < 0.002 < 0.005 < sampled, (predicted, sampled)


def test_state_velocity_with_predicted_timing_follows_the_ideal_engine():
    """``v1_source`` state (the plant's x1', as the analytical laws assume) with
    predicted timing: sky-hook type 1 at 8.16 rad/s within 0.005 % (observed 9.2e-6; its
    x1' no longer drifts as an integrated accelerometer does: 1.5 %), and type 2* at
    150 rad/s -- 42 samples per excitation period -- within 2 % (observed 0.70 %: the
    quasi-periodic band of the last 20 windows; the bar was 1 %, too thin), where the
    zero-order hold is more than 5 % off (observed 12.6 %)."""
    assert _lockstep_worst("type1", 8.16, "predicted", 60, "state") < 5e-5
    assert _lockstep_worst("type1", 8.16, "predicted", 60, "accelerometer") > 0.005
    predicted = _lockstep_worst("type2star", 150.0, "predicted", 300, "state")
    sampled = _lockstep_worst("type2star", 150.0, "sampled", 300, "state")
    assert predicted < 0.02 < 0.05 < sampled, (predicted, sampled)


def test_a_segment_from_rest_repeats_a_fresh_plant():
    """Issue 14: ``start_segment(..., from_rest=True)`` after a driven segment puts the car
    at rest (state, force, acceleration, the stepper's remembered surface signs), so the
    windows that follow equal those of a fresh plant core, to the bit."""
    cfg = PlantConfig.from_values({"preset": "chalasani", "control_period_s": DT, "switch_time_s": 0.0})
    used, fresh = PlantCore(cfg), PlantCore(cfg)
    on = DamperCommand("viscous", coefficient_Ns_m=3000.0)
    used.start_segment(0, 8.0, 0.01, 0.0)
    for _ in range(500):
        used.advance(on)
    assert np.max(np.abs(used.y[:4])) > 1e-3
    used.start_segment(1, 30.0, 0.01, 0.0, from_rest=True)
    fresh.start_segment(1, 30.0, 0.01, 0.0)
    np.testing.assert_array_equal(used.y, fresh.y)
    reports = {id(c): [] for c in (used, fresh)}
    for _ in range(3 * used.window_len):
        for core in (used, fresh):
            rep = core.advance(on)
            if rep is not None:
                reports[id(core)].append(tuple(rep.peaks))
    assert len(reports[id(used)]) == 3 and reports[id(used)] == reports[id(fresh)]
    np.testing.assert_array_equal(used.y, fresh.y)
