"""Engine internals: the matrix exponential, the plant stepper and controller commands."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from saq_controller.laws import make_law
from saq_plant.model.engine import V1, V2, X1, X2, expm
from saq_plant.model.params import preset
from saq_plant.model.stepper import DamperCommand, PlantStepper
from saq_plant.model.steady import steady_state


@pytest.mark.parametrize("scale", [1e-3, 1.0, 40.0])
def test_expm_matches_scipy(scale: float) -> None:
    rng = np.random.default_rng(7)
    A = rng.normal(size=(8, 8)) * scale
    d = np.abs(rng.normal(size=8)) + 0.1
    ref = scipy.linalg.expm(A)
    assert np.max(np.abs(expm(A, d) - ref)) <= 1e-12 * np.max(np.abs(ref))


def _lockstep_tacc(law_name: str, settings: dict, omega: float, dt: float, periods: int) -> float:
    """Pure-Python lockstep loop: controller samples every dt, plant integrates exactly."""
    p = preset("chalasani")
    law = make_law(law_name, settings, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    stepper = PlantStepper(p, dt)
    stepper.set_excitation(omega, 0.01)
    y = stepper.initial_state()
    n = int(round(2 * math.pi / omega / dt))
    peak = 0.0
    for period in range(periods):
        peak = 0.0
        for _ in range(n):
            signals = {"z": y[X1] - y[X2], "vr": y[V1] - y[V2], "v1": y[V1]}
            kind, value, damper = law.command(signals)
            if kind == "force":
                cmd = DamperCommand("force", force_N=value)
            else:
                cmd = DamperCommand("viscous", coefficient_Ns_m=value)
            out = stepper.step(y, cmd)
            y = out.y
            peak = max(peak, abs(out.x1ddot_m_s2))
    return peak / (0.01 * omega)


def test_sky_hook_lockstep_approaches_ideal_as_control_rate_rises() -> None:
    """Type 1 at w1 (lock-up present, Eq. 2.16): a sampled controller sending the demanded
    force converges to the ideal engine as the control period shrinks (observed T_acc
    off by 2.0e-3 at 1 kHz, 5.0e-4 at 4 kHz; bar 1 % at 1 kHz)."""
    p = preset("chalasani")
    w = p.omega1_rad_s
    ideal = steady_state(p, make_law("type1", {"zeta": 0.707}, omega1_rad_s=w, m1_kg=p.m1_kg), w, 0.01).T_acc
    err_1k = abs(_lockstep_tacc("type1", {"zeta": 0.707}, w, 1e-3, 30) / ideal - 1.0)
    err_4k = abs(_lockstep_tacc("type1", {"zeta": 0.707}, w, 2.5e-4, 30) / ideal - 1.0)
    assert err_1k < 0.01
    assert err_4k < err_1k


def test_passive_stepper_matches_ideal() -> None:
    p = preset("chalasani")
    w = 20.0
    ideal = steady_state(p, make_law("passive", {"zeta": 0.25}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg), w, 0.01).T_acc
    # end-of-step samples at 10 kHz: within the sampling error of the peak, at most
    # 1 - cos(w dt / 2) = 5e-7 (observed 2.1e-7)
    assert abs(_lockstep_tacc("passive", {"zeta": 0.25}, w, 1e-4, 40) / ideal - 1.0) < 1e-6


def test_commands_follow_law_kind() -> None:
    p = preset("chalasani")
    sig = {"z": -0.01, "vr": -0.1, "v1": 0.2}  # type 1 "off" stage (v1 * vr < 0)
    t1 = make_law("type1", {"zeta": 0.707}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    kind, value, _ = t1.command(sig)
    assert kind == "force" and value == pytest.approx(t1.c_Ns_m * 0.2)  # demanded force, even when off
    assert t1.force(sig) == 0.0  # while the ideal law's force is zero
    t4 = make_law("type4", {"zeta_on": 0.707, "zeta_off": 0.05}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    kind, value, _ = t4.command(sig)  # -z*vr = -0.001 < 0: off
    assert kind == "viscous" and value == pytest.approx(t4.c_off_Ns_m)


def _force_system(friction_N: float = 0.0):
    """The plant's engine system for a force command F* > 0 (Phi = vr, F = F* while on)."""
    stepper = PlantStepper(preset("chalasani").with_friction(friction_N), 1e-3)
    stepper.set_excitation(10.0, 0.01)
    return stepper.system_for(DamperCommand("force", force_N=1.0))[1]


def test_release_inconsistent_sliding_lockup_breakaway() -> None:
    """Lock-up (vr = 0, §2.5) under a force device: kept while the force Eq. 2.16 needs lies
    in (0, F*), released towards the side whose bound it crossed once F* is too small."""
    from saq_plant.model.engine import C, NSTATE, ONE, U

    system = _force_system()
    y = np.zeros(NSTATE)
    y[X1], y[C], y[ONE] = -0.01, 1.0, 1.0  # z < 0: the springs need a positive holding force
    locked = (0,)
    y[U] = 1e6
    assert system.release_inconsistent_sliding(locked, y) == locked  # F* large: stays locked
    y[U] = 1.0
    assert system.sliding_consistent(locked, y) == (False, [(0, 1)])
    assert system.release_inconsistent_sliding(locked, y) == (1,)  # breaks away into vr > 0
    assert system.release_inconsistent_sliding((1,), y) == (1,)  # nothing slides: unchanged
    assert system.sliding_surface(locked, 0) == 0


def test_release_inconsistent_sliding_leaves_only_consistent_modes() -> None:
    """Guide friction (Eq. 5.2) on both masses, both sticking: after the release every
    channel still sliding is consistent -- releasing one changes the other's force."""
    from saq_plant.model.engine import C, NSTATE, ONE, S

    system = _force_system(friction_N=300.0)
    stuck = tuple(0 if ci > 0 else 1 for ci, _ in system.surface_owner)
    rng = np.random.default_rng(3)
    released = 0
    for _ in range(200):
        y = np.zeros(NSTATE)
        y[X1], y[X2] = rng.normal(0.0, 0.005, 2)
        ph = rng.uniform(0.0, 2 * math.pi)
        y[S], y[C], y[ONE] = math.sin(ph), math.cos(ph), 1.0
        out = system.release_inconsistent_sliding(stuck, y)
        released += out != stuck
        if 0 in out:
            assert system.sliding_consistent(out, y)[0]
        assert all(s == t for s, t in zip(out, stuck) if t != 0)  # only sliding signs change
    assert 0 < released < 200


def test_base_at_rest_drops_the_base_term_only() -> None:
    """``base_at_rest``: Eq. 2.8 without its base term K2 x3 / m2 (x3 = 0 in every form),
    on the step grid the excitation given would have -- the plant before any segment."""
    from saq_plant.model.engine import NSTATE, ONE, S, QuarterCarSystem

    p = preset("chalasani")
    rest = PlantStepper(p, 1e-3).system_for(DamperCommand("force", force_N=1.0))[1]  # no excitation yet
    assert rest.base_at_rest
    shaken = QuarterCarSystem(p, rest.law, 1.0, 1e-3, step_s=1e-3)  # the stepper's stand-in (w, A)
    assert (rest.n_steps, rest.h) == (shaken.n_steps, shaken.h)
    assert shaken.M0[V2, S] != 0.0 and rest.M0[V2, S] == 0.0
    expected = shaken.M0.copy()
    expected[V2, S] = 0.0
    np.testing.assert_array_equal(rest.M0, expected)
    assert not rest.x3_form.any() and not rest.v3_form.any()
    np.testing.assert_array_equal(rest.tire_form, np.eye(NSTATE)[X2])
    # the plant at rest stays at rest whatever the phase of the (absent) harmonic
    stepper = PlantStepper(p, 1e-3)
    y = stepper.initial_state(0.7)
    for _ in range(50):
        y = stepper.step(y, DamperCommand("viscous", coefficient_Ns_m=500.0)).y
    assert not y[:4].any() and y[ONE] == 1.0


def test_forget_signs_steps_like_a_fresh_stepper() -> None:
    """``PlantStepper.forget_signs``: the next step takes its surface signs from the state,
    exactly as a fresh stepper would (the plant's split control periods rely on it)."""
    p = preset("chalasani")
    used, fresh = PlantStepper(p, 1e-3), PlantStepper(p, 1e-3)
    for st in (used, fresh):
        st.set_excitation(8.16, 0.01)
    y = used.initial_state()
    for k in range(200):  # lock-ups included: F* held from a stale sample
        y = used.step(y, DamperCommand("force", force_N=300.0 * math.sin(0.05 * k))).y
    used.forget_signs()
    cmd = DamperCommand("force", force_N=-120.0)
    a, b = used.step(y, cmd), fresh.step(y, cmd)
    np.testing.assert_array_equal(a.y, b.y)
    assert (a.damper_force_N, a.x1ddot_m_s2, a.locked) == (b.damper_force_N, b.x1ddot_m_s2, b.locked)
    assert PlantStepper.device_key(cmd) == ("force", -1.0)



def test_a_damper_break_on_a_factor_surface_is_that_surface() -> None:
    """Type 4 with Table A.4 dampers: the damper's break at vr = 0 lies on the law's factor
    vr, so it is read from that factor's sign instead of being a second guard -- with two,
    a crossing could switch one of them only and keep the other stroke's coefficient for
    the rest of the step (found by ``tests/test_reference_friction.py``, which checks the
    motion).  The breaks at -vb_comp and vb_ext stay surfaces of their own."""
    from saq_plant.model.dampers import damper_model
    from saq_plant.model.engine import NSTATE, ONE, QuarterCarSystem

    p = preset("rig")
    firm, soft = damper_model("firm"), damper_model("soft")
    law = make_law("type4", omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg, dampers={"damper_on": firm, "damper_off": soft})
    system = QuarterCarSystem(p, law, 8.0, 6.35e-3)
    ch = system.law_channel
    assert 0.0 in ch.breakpoints and len(ch.surfaces) == len(law.factors) + len(ch.breakpoints) - 1
    assert ch.break_sign_index[ch.breakpoints.index(0.0)] == law.factors.index("vr")
    for vr, damper in ((0.01, soft), (-0.01, firm), (0.3, soft), (-0.3, firm)):  # z > 0: "on" where vr < 0
        y = np.zeros(NSTATE)
        y[X1], y[V1], y[ONE] = 1e-3, vr, 1.0
        signs = system.channel_signs(system.initial_signs(y), 0)
        assert float(ch.force_form(signs) @ y) == pytest.approx(damper.force(vr), rel=1e-14), (vr, signs)
