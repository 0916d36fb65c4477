"""The clipped-demand laws (``saq_controller.laws.clipped``, ``.lqr``): ADD, mixed SH-ADD,
PDD, clipped-optimal LQR and the active LQR bound, on the Table 3.1 (chalasani) car.

Independent references: the literal two-state ADD / SH-ADD rules integrated by
``solve_ivp`` with a lagging, smoothly switched valve (their Filippov limit is what the
engine computes), the Riccati equation solved by scipy for the LQR gain, and the
closed-form frequency response of the linear closed loop for ``active-lqr``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from saq_controller.laws import LawChoice
from saq_controller.laws.base import LawError
from saq_plant.model.engine import QuarterCarSystem
from saq_plant.model.params import preset
from saq_plant.model.steady import STATUSES, log_omegas, steady_state

P = preset("chalasani")
T_NAMES = ("T_acc", "T_susp", "T_tire")
NEW_LAWS = ("add", "shadd", "pdd", "clipped-lqr", "active-lqr")
SA_LAWS = ("add", "shadd", "pdd", "clipped-lqr")
OMEGAS = (3.0, 8.16, 20.0, 30.0, 60.0)


def build(name: str, **gains: float):
    return LawChoice.of(name, gains).build(P)


def max_rel(a, b) -> float:
    return max(abs(getattr(a, k) / getattr(b, k) - 1.0) for k in T_NAMES)


def random_signals(rng: np.random.Generator) -> dict[str, float]:
    v1, v2 = rng.normal(0.0, 0.3, 2)
    return {"z": float(rng.normal(0.0, 0.02)), "zt": float(rng.normal(0.0, 0.003)), "v1": float(v1),
            "v2": float(v2), "vr": float(v1 - v2)}


@pytest.mark.parametrize("name", SA_LAWS)
def test_force_is_the_demand_projected_on_the_damper_range(name):
    """F lies in [c_min vr, c_max vr] (so F vr >= 0), equals F* wherever F* does, and is
    the end of the range nearest F* otherwise -- at 2 000 random states."""
    law = build(name)
    rng = np.random.default_rng(7)
    inside = 0
    for _ in range(2000):
        sig = random_signals(rng)
        f = law.force(sig)
        demand = law.reference_force_spec().evaluate(sig)
        lo, hi = sorted((law.c_min_Ns_m * sig["vr"], law.c_max_Ns_m * sig["vr"]))
        assert lo - 1e-9 <= f <= hi + 1e-9
        assert f * sig["vr"] >= 0.0
        assert f == pytest.approx(min(max(demand, lo), hi), rel=1e-12, abs=1e-9)
        inside += lo < demand < hi
    assert inside > 100  # the demand stage (ADD: the Filippov sliding) is reached


def test_add_and_pdd_coincide_and_shadd_without_crossover_is_add():
    """PDD's published three-case rule is the projection of -K1 z, ADD's Filippov
    solution: identical numbers; SH-ADD with alpha = 0 never takes the sky-hook branch's
    sliding edge away from x1'' = 0, so it is ADD."""
    add, pdd, shadd0 = build("add"), build("pdd"), build("shadd", crossover=0.0)
    for w in OMEGAS:
        a, b, c = (steady_state(P, lw, w, 0.01) for lw in (add, pdd, shadd0))
        assert a.converged and b.converged and c.converged, w
        assert [getattr(a, k) for k in T_NAMES] == [getattr(b, k) for k in T_NAMES]
        assert max_rel(a, c) <= 1e-12, w


@pytest.mark.parametrize("name", NEW_LAWS)
def test_forty_frequency_sweep_converges_or_says_why(name):
    """A 40-frequency 1-150 rad/s sweep: every point converged, or not_converged with its
    reason and no numbers (at the time of writing all 40 converge for each law)."""
    law = build(name)
    results = [steady_state(P, law, float(w), 0.01) for w in log_omegas(1.0, 150.0, 40)]
    for r in results:
        assert r.status in STATUSES
        if r.converged:
            assert all(math.isfinite(getattr(r, k)) and getattr(r, k) > 0 for k in T_NAMES)
        else:
            assert r.reason and all(math.isnan(getattr(r, k)) for k in T_NAMES), (r.omega_rad_s, r.reason)
    assert sum(r.converged for r in results) == 40, [(r.omega_rad_s, r.reason) for r in results if not r.converged]


@pytest.mark.parametrize("name", NEW_LAWS)
def test_grid_convergence_and_amplitude_homogeneity(name):
    """Doubling the steps per period changes no T by more than 5e-13 (observed <= 3.8e-14,
    round-off); the law is positively homogeneous (F* linear, the range linear in vr),
    so T at A = 1 mm and 50 mm agree within 3e-12 (observed <= 3.0e-13)."""
    law = build(name)
    for w in OMEGAS:
        n0 = QuarterCarSystem(P, law, w, 0.01).n_steps
        a = steady_state(P, law, w, 0.01)
        b = steady_state(P, law, w, 0.01, steps_per_period=2 * n0)
        assert a.converged and b.converged, (w, a.reason, b.reason)
        assert max_rel(a, b) <= 5e-13, (w, max_rel(a, b))
        small, big = steady_state(P, law, w, 0.001), steady_state(P, law, w, 0.05)
        assert small.converged and big.converged, w
        assert max_rel(small, big) <= 3e-12, (w, max_rel(small, big))


@pytest.mark.parametrize("name", NEW_LAWS)
def test_energy_flow(name):
    """Every semi-active law only dissipates, F_d vr >= 0 at every history sample; the
    active LQR force does not (it feeds energy in somewhere in the period)."""
    law = build(name)
    worst = []
    for w in (0.5 * P.omega1_rad_s, P.omega1_rad_s, 20.0, 60.0):
        r = steady_state(P, law, w, 0.02, history=True)
        assert r.converged, (w, r.reason)
        h = r.history
        power = h.fd_N * h.vr_m_s
        scale = float(np.max(np.abs(h.fd_N)) * max(float(np.max(np.abs(h.vr_m_s))), 0.02 * w))
        worst.append(float(power.min()) / scale)
    if name == "active-lqr":
        assert min(worst) < -1e-3
    else:
        assert min(worst) >= -1e-9, worst


def test_stage_fractions_report_the_filippov_sliding():
    """ADD at 30 rad/s spends part of the period in the demand stage (the sliding on
    x1'' = 0 of its Filippov solution), where x1'' is zero to round-off."""
    law = build("add")
    r = steady_state(P, law, 30.0, 0.01, history=True)
    assert r.converged and r.stage_fractions is not None
    assert set(r.stage_fractions) <= {"firm", "soft", "demand"}
    assert sum(r.stage_fractions.values()) == pytest.approx(1.0, abs=1e-12)
    assert 0.05 < r.stage_fractions["demand"] < 0.95
    h = r.history
    demand = np.isclose(h.fd_N, -P.k1_N_m * h.z_m, rtol=1e-9, atol=1e-9)
    assert demand.any()
    assert np.max(np.abs(h.x1ddot_m_s2[demand])) <= 1e-9 * np.max(np.abs(h.x1ddot_m_s2))


def _two_state_with_lagging_valve(name: str, law, omega: float, tau_s: float, eps: float, periods: int) -> float:
    """T_acc of the *literal* two-state rule (ADD: c_max where x1'' vr > 0; SH-ADD:
    sky-hook where x1''^2 <= alpha^2 x1'^2, else ADD), with a valve that follows its
    setting with lag tau (F' = (c vr - F) / tau) and switches smoothly over eps
    (tanh) -- the regularisation whose limit tau, eps -> 0 is the Filippov solution.
    From rest, ``periods`` periods, peak of |x1''| over the last (2 001 samples)."""
    from scipy.integrate import solve_ivp

    m1, m2, k1, k2 = P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m
    cmin, cmax, alpha, A = law.c_min_Ns_m, law.c_max_Ns_m, getattr(law, "alpha_rad_s", 0.0), 0.01

    def smooth_step(x: float) -> float:
        return 0.5 * (1.0 + math.tanh(x / eps))

    def rhs(t: float, y: np.ndarray) -> list[float]:
        x1, v1, x2, v2, force = y
        a1 = (-k1 * (x1 - x2) - force) / m1
        vr = v1 - v2
        on = smooth_step(a1 * vr)
        if name == "shadd":
            sky = smooth_step(-(a1 * a1 - alpha * alpha * v1 * v1))
            on = sky * smooth_step(v1 * vr) + (1.0 - sky) * on
        c = cmin + (cmax - cmin) * on
        return [v1, a1, v2, (k1 * (x1 - x2) - k2 * (x2 - A * math.sin(omega * t)) + force) / m2, (c * vr - force) / tau_s]

    T = 2.0 * math.pi / omega
    y = np.zeros(5)
    sol = solve_ivp(rhs, (0.0, (periods - 1) * T), y, method="LSODA", rtol=1e-8, atol=1e-10)
    last = solve_ivp(rhs, ((periods - 1) * T, periods * T), sol.y[:, -1], method="LSODA", rtol=1e-8, atol=1e-10,
                     t_eval=np.linspace((periods - 1) * T, periods * T, 2001))
    acc = (-k1 * (last.y[0] - last.y[2]) - last.y[4]) / m1
    return float(np.max(np.abs(acc)) / (A * omega))


@pytest.mark.parametrize("name,omega,bar,shrink", [("add", 8.16, 2.5e-3, 5.0), ("shadd", 20.0, 2.5e-4, 1.2)])
def test_filippov_solution_is_the_limit_of_a_lagging_two_state_valve(name, omega, bar, shrink):
    """The engine's ADD / SH-ADD (the projection of -K1 z [+ alpha m1 x1']) is the limit
    of the published two-state rule realised by a real valve: as the lag tau and the
    switching width shrink, T_acc of this integration approaches the engine's.  Observed:
    ADD at 8.16 rad/s 7.9e-3 and 8.0e-4 for tau = 1 and 0.1 ms (linear in tau: bar 2.5e-3
    at 0.1 ms, and at least 5x smaller than at 1 ms); SH-ADD at 20 rad/s 7.3e-5 and 4.5e-5
    (bar 2.5e-4, and at least 1.2x smaller).  The limit itself is checked to 1e-9 at five
    frequencies each by ``tests/test_independent_reference.py`` (the fast-valve limit of
    the same rules, ``tests/reference_valves.py``)."""
    law = build(name)
    engine = steady_state(P, law, omega, 0.01).T_acc
    errors = [abs(_two_state_with_lagging_valve(name, law, omega, tau, tau / 10.0, 40) / engine - 1.0)
              for tau in (1e-3, 1e-4)]
    assert errors[-1] <= bar, errors
    assert errors[-1] * shrink <= errors[0], errors


def test_lqr_gain_solves_the_riccati_equation():
    """K = R^-1 (B'P + N') with P from scipy's continuous-time Riccati solver (cross
    weight N: x1'' depends on F), for the documented cost; the closed loop is stable."""
    from scipy.linalg import solve_continuous_are

    from saq_controller.laws.lqr import lqr_gain

    m1, m2, k1, k2 = P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m
    rho_z, rho_t, rho_f = 0.3, 0.2, 0.05
    A = np.array([[0, 1, 0, -1], [-k1 / m1, 0, 0, 0], [0, 0, 0, 1], [k1 / m2, 0, -k2 / m2, 0]], dtype=float)
    B = np.array([[0.0], [-1 / m1], [0.0], [1 / m2]])
    acc_row, acc_d = np.array([-k1 / m1, 0, 0, 0]), -1.0 / m1
    Q = (np.outer(acc_row, acc_row) + rho_z * np.outer([k1 / m1, 0, 0, 0], [k1 / m1, 0, 0, 0])
         + rho_t * np.outer([0, 0, k2 / m1, 0], [0, 0, k2 / m1, 0]))
    R = np.array([[acc_d**2 + rho_f / m1**2]])
    N = (acc_row * acc_d).reshape(4, 1)
    Pm = solve_continuous_are(A, B, Q, R, s=N)
    K_ref = np.linalg.solve(R, B.T @ Pm + N.T).ravel()
    K = np.array(lqr_gain(P, rho_z, rho_t, rho_f))
    np.testing.assert_allclose(K, K_ref, rtol=1e-12)  # observed 1.2e-14
    assert np.all(np.linalg.eigvals(A - B @ K.reshape(1, 4)).real < 0)


def test_active_lqr_equals_the_linear_closed_loop_frequency_response():
    """active-lqr is linear: its T are the closed-form harmonic response of
    x' = (A - BK) x + E x3' (zt' = x2' - x3'), within 5e-13 (observed 4.8e-14)."""
    law = build("active-lqr")
    m1, m2, k1, k2 = P.m1_kg, P.m2_kg, P.k1_N_m, P.k2_N_m
    A = np.array([[0, 1, 0, -1], [-k1 / m1, 0, 0, 0], [0, 0, 0, 1], [k1 / m2, 0, -k2 / m2, 0]], dtype=float)
    B = np.array([0.0, -1 / m1, 0.0, 1 / m2])
    K = np.array(law.k_gain)
    Acl = A - np.outer(B, K)
    E = np.array([0.0, 0.0, -1.0, 0.0])  # base velocity enters the tire deflection rate
    for w in OMEGAS:
        X = np.linalg.solve(1j * w * np.eye(4) - Acl, E * (1j * w))  # per unit base displacement
        acc = abs((Acl[1] @ X))
        r = steady_state(P, law, w, 0.01)
        assert r.converged
        assert r.T_acc == pytest.approx(acc / w, rel=5e-13)
        assert r.T_susp == pytest.approx(abs(X[0]) / w, rel=5e-13)
        assert r.T_tire == pytest.approx(abs(X[2]) / w, rel=5e-13)


def test_saq_sweep_refuses_bad_gains_and_friction_in_one_line(tmp_path):
    """The CLI: exit status 2, one line naming the parameter, nothing written."""
    import subprocess
    import sys

    for args, needle in ((["--law", "add", "--zeta-min", "0.9"], "zeta_min: must be <= zeta"),
                         (["--law", "shadd", "--crossover", "-2"], "crossover: must be >= 0"),
                         (["--law", "add", "--friction", "8.6"], "--friction"),
                         (["--law", "clipped-lqr", "--rho-t", "nan"], "rho")):
        out = tmp_path / "out"
        proc = subprocess.run([sys.executable, "-m", "saq_sweep.cli", "sweep", *args, "--omega", "1:10:3",
                               "--out", str(out)], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, (args, proc.stderr)
        assert proc.stderr.count("\n") == 1 and needle in proc.stderr, (args, proc.stderr)
        assert not out.exists()


def test_bad_gains_and_unsupported_combinations_give_one_clear_line():
    with pytest.raises(LawError, match=r"^zeta_min: must be >= 0"):
        LawChoice.of("add", {"zeta_min": -1.0})
    with pytest.raises(LawError, match=r"^crossover: must be >= 0"):
        LawChoice.of("shadd", {"crossover": -1.0})
    with pytest.raises(LawError, match=r"^zeta_min: must be <= zeta"):
        build("add", zeta=0.1, zeta_min=0.5)
    with pytest.raises(LawError, match=r"^damper: "):
        LawChoice.of("add", damper="firm")
    with pytest.raises(ValueError, match=r"^friction_N: .*x1''"):
        QuarterCarSystem(P.with_friction(8.6), build("add"), 10.0, 0.01)


def _lockstep_commands(name: str, omega: float, windows: int) -> list[tuple[float, ...]]:
    """Every command the controller core sends the plant core over ``windows`` windows of
    the graph's exchange without ROS (1 kHz, predicted timing, from rest)."""
    from saq_controller.node import ControllerConfig, ControllerCore
    from saq_plant.core import PlantConfig, PlantCore, command_from_data, switch_from_data
    from saq_plant.model.engine import V1, V2, X1, X2

    cfg = PlantConfig.from_values({"preset": "chalasani", "control_period_s": 1e-3, "switch_time_s": 0.0})
    plant, fs = PlantCore(cfg), cfg.failsafe_command()
    ctl = ControllerCore(ControllerConfig.from_values({"law": name, "preset": "chalasani"}))
    plant.start_segment(0, omega, 0.01, 0.0)
    sent = []
    for _ in range(windows * plant.window_len):
        y = plant.y
        zt = float(y[X2] - plant.stepper.x3(y))  # the five channels the plant node sends
        data = ctl.command(plant.stamp_ns, float(y[X1] - y[X2]), float(y[V1] - y[V2]), float(plant.last_acc),
                           float(y[V1]), zt)
        sent.append(tuple(data))
        plant.advance(command_from_data(data, cfg.damper_model, fs), switch=switch_from_data(data, cfg.damper_model, fs))
    return sent


@pytest.mark.parametrize("omega", [8.16, 30.0])
def test_pdd_controller_sends_adds_commands(omega):
    """The controller core computes PDD's three-case rule from the measured signals and
    sends, sample for sample, ADD's commands (the two coincide: see
    test_add_and_pdd_coincide_and_shadd_without_crossover_is_add), so ADD's graph run
    below stands for PDD's (dropped for suite time: it gave the same numbers to the last
    printed digit)."""
    add, pdd = _lockstep_commands("add", omega, 8), _lockstep_commands("pdd", omega, 8)
    assert len(add) > 1000 and pdd == add  # (SH-ADD's differ in 1615 of 1680 at 30 rad/s)


@pytest.mark.timeout(900)
@pytest.mark.parametrize("name", [n for n in NEW_LAWS if n != "pdd"])  # pdd: the test above
def test_graph_matches_the_ideal_engine(name, ros_context):
    """The controller node computes each law from measured signals (z, zt, vr, x1' of
    ``v1_source``); the graph at 1 kHz matches the ideal engine at 8.16 and 30 rad/s:
    T_acc within 3 % (observed at most 8.6e-3, clipped-lqr and active-lqr at 30 rad/s:
    the held force steps x1''; the former 1 % bar was too thin), T_susp within 3e-3
    (observed <= 7.3e-4) and T_tire within 1.5e-2 (observed <= 3.5e-3, add/pdd at 30)."""
    from saq_sweep.nodes.graph import run_graph

    run = run_graph(P, LawChoice.of(name), [8.16, 30.0], 0.01, context=ros_context, timeout_s=800)
    law = build(name)
    for g in run.results:
        ideal = steady_state(P, law, g.omega_rad_s, 0.01)
        assert ideal.converged and g.converged, (g.omega_rad_s, g.status, g.reason)
        rel = {k: abs(getattr(g, k) / getattr(ideal, k) - 1.0) for k in T_NAMES}
        assert rel["T_acc"] < 3e-2 and rel["T_susp"] < 3e-3 and rel["T_tire"] < 1.5e-2, (g.omega_rad_s, rel)
