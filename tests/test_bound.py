"""The semi-active bound (issue 28, ``saq_sweep.bound``): the bracket's orderings, the
transcription's convergence, the exact re-simulation, and ``saq bound``'s contract.

Short roads (0.5 s at 1 kHz) keep the NLPs small; ``saq bound`` itself runs on the
roads of the issue (``docs``/note)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")

from saq_controller.laws import LAWS, LawChoice  # noqa: E402
from saq_plant.model.params import preset  # noqa: E402
from saq_plant.model.road import make_profile, parse_road, ride  # noqa: E402
from saq_sweep.bound.nlp import bound_on_road, bounds_on_roads  # noqa: E402
from saq_sweep.bound.periodic import periodic_limit  # noqa: E402
from saq_sweep.bound.problem import (BoundError, BoundProblem, exact_objective, objective_of_ride,  # noqa: E402
                                     passive_optimum)
from saq_sweep.bound.receding import receding_horizon  # noqa: E402
from saq_sweep.bound.objectives import OBJECTIVES  # noqa: E402

CAR = preset("chalasani")
#: Laws whose force lies in the viscous range [zeta 0.05, zeta 2] (checked: ``in_set``).
IN_SET = ("passive", "type4", "add", "shadd", "clipped-lqr")


def _problem(road: str, length_m: float, **kw) -> BoundProblem:
    return BoundProblem(CAR, make_profile(parse_road(road), length_m, 0, dx_m=0.02), 20.0,
                        CAR.c_from_zeta(0.05), CAR.c_from_zeta(2.0), **kw)


@pytest.fixture(scope="module", params=["iso8608:C", "bump:0.05:2"])
def solved(request):
    problem = _problem(request.param, 10.0)
    return problem, bound_on_road(problem, [LawChoice.of(n) for n in IN_SET + ("type1",)])


@pytest.fixture(scope="module", params=[("iso8608:C", "comfort"), ("iso8608:C", "road-holding"),
                                        ("bump:0.05:2", "comfort"), ("bump:0.05:2", "road-holding")])
def weighted(request):
    """The issue's two weightings (``OBJECTIVES``) on both roads, with every registry law."""
    road, name = request.param
    o = OBJECTIVES[name]
    problem = _problem(road, 10.0, rho_a=o.rho_a, rho_t=o.rho_t, rho_z=o.rho_z)
    return problem, bound_on_road(problem, [LawChoice.of(n) for n in LAWS])


def test_the_bracket_holds_active_below_bound_below_every_law_and_the_best_passive(solved):
    """Must-show 1: J_active <= J_bound <= J_law for every law whose force is in the set,
    each a warm start; J_bound <= J_passive-optimal -- and the bound is a real gain over
    the best passive damper, not the passive point returned."""
    problem, res = solved
    assert res.active.converged and res.best is not None and res.best.converged
    assert res.status == "converged" and res.grid.converged
    assert res.active.J <= res.J_bound
    assert res.J_bound < 0.95 * res.J_passive
    in_set = [r for r in res.laws if r.in_set]
    assert {r.law for r in in_set} >= set(IN_SET) - {"passive"}, [(r.law, r.outside_share) for r in res.laws]
    for r in in_set:
        assert res.J_bound <= r.J, (r.law, r.J, res.J_bound)
        assert res.efficiency(r.J) <= 1.0
    # type 1 commands a force sky-hook cannot keep within a viscous range: flagged, not ordered
    assert not next(r for r in res.laws if r.law == "type1").in_set
    # every warm start converged, none to a point worse than the best passive damper
    assert all(s.converged and s.J_exact <= res.J_passive for s in res.solves), [
        (s.label, s.status, s.J_exact) for s in res.solves]


def test_the_bracket_holds_for_comfort_and_road_holding_with_every_law(weighted):
    """Must-show 1 on the other objectives: every registry law ridden and used as a warm
    start; J_active <= J_bound <= J_law for each whose force is in the set, J_bound below
    the best passive damper; the bound's schedule re-simulated within 1 % of the
    transcription's J (must-show 2) and its force dissipative (F vr >= 0)."""
    problem, res = weighted
    assert res.active.converged and res.best is not None and res.status == "converged", (res.status, res.grid)
    assert len(res.laws) == len(LAWS) and len(res.solves) == len(LAWS) + 1
    assert res.active.J <= res.J_bound < 0.95 * res.J_passive
    in_set = [r for r in res.laws if r.in_set]
    assert len(in_set) >= 4, [(r.law, r.outside_share) for r in res.laws]
    for r in in_set:
        assert res.J_bound <= r.J, (r.law, r.J, res.J_bound)
    assert abs(res.best.J - res.J_bound) <= 0.01 * res.J_bound, (res.best.J, res.J_bound)
    vr = res.best.states[:-1, 2] - res.best.states[:-1, 3]
    assert np.all(res.best.force_N * vr >= 0.0)


def test_the_optimal_schedule_resimulated_exactly_gives_the_same_J(solved):
    """Must-show 2 (second half): the solver's c(t), piecewise constant, re-simulated
    without the transcription (Van Loan, exact per interval) gives J within 1 %; the
    states agree too."""
    problem, res = solved
    J, states = exact_objective(problem, res.best.c_N_s_m)
    assert J == res.J_bound  # the bound is its schedule's exact J
    assert abs(J - res.best.J) <= 0.01 * J
    scale = np.abs(states).max(axis=0)
    assert np.all(np.abs(states - res.best.states).max(axis=0) <= 0.01 * scale)


def test_the_bound_converges_when_the_grid_is_halved():
    """Must-show 2 (first half): J_bound changes by <= 1 % with two intervals per sample
    -- solved from all its starts on each grid, and the bound's own grid check (its best
    schedule re-solved on the halved grid) agrees with that."""
    coarse = _problem("iso8608:C", 10.0)
    fine = _problem("iso8608:C", 10.0, substeps=2)
    a = bound_on_road(coarse, [LawChoice.of("add")])
    b = bound_on_road(fine, [LawChoice.of("add")], grid_check=False)
    assert a.J_bound is not None and b.J_bound is not None and b.grid is None
    assert abs(a.J_bound - b.J_bound) <= 0.01 * b.J_bound, (a.J_bound, b.J_bound)
    assert a.status == "converged" and a.grid.converged and a.grid.substeps == 2
    assert abs(a.grid.J_halved - b.J_bound) <= 0.01 * b.J_bound


def test_a_bound_whose_grid_has_not_converged_reports_no_number(monkeypatch, tmp_path, capsys):
    """Where the halved grid moves J by more than the bar, no J_bound and no efficiency
    are reported -- the status says why and the command tells the user what to rerun
    (the bar made tiny here to force it), exiting 1."""
    from saq_sweep.bound import nlp
    from saq_sweep.cli import main

    monkeypatch.setattr(nlp, "GRID_TOL", 1e-12)
    res = bound_on_road(_problem("iso8608:C", 4.0), [LawChoice.of("add")])
    assert res.status == "grid_not_converged" and res.J_bound is None and not res.grid.converged
    assert res.grid.relative_change > 1e-12 and res.efficiency(res.laws[0].J) is None
    out = tmp_path / "g"
    assert main(["bound", "--road", "iso8608:C", "--speed", "20", "--length", "4", "--laws", "add",
                 "--out", str(out)]) == 1
    assert "no bound reported: the grid has not converged" in capsys.readouterr().out
    rows = {r.split(",")[0]: r.split(",") for r in (out / "bound.csv").read_text().splitlines()[1:]}
    assert rows["sa-bound"][2] == "" and rows["sa-bound"][-1] == "grid_not_converged" and rows["add"][3] == ""
    assert not (out / "optimal.csv").exists() and "grid_not_converged" in (out / "run.yaml").read_text()


def test_exact_objective_of_a_constant_damper_is_the_engines_passive_ride():
    """The re-simulation against an independent one: a constant c through
    ``exact_objective`` and the exact engine's passive ride of the same car and road
    (its J by the trapezoid on the samples, O(h^2)) agree within 1e-3."""
    problem = _problem("iso8608:C", 20.0)
    zeta = 0.3
    J_exact, states = exact_objective(problem, np.full(problem.n_intervals, CAR.c_from_zeta(zeta)))
    history = ride(CAR, LawChoice.of("passive", {"zeta": zeta}).build(CAR), problem.profile, problem.speed_m_s)
    assert abs(objective_of_ride(problem, history) - J_exact) <= 1e-3 * J_exact
    assert np.allclose(states[:, 0], history.z_m, rtol=0.0, atol=1e-12 * np.abs(history.z_m).max())


@pytest.mark.parametrize("kw, message", [
    ({"c_min_N_s_m": -1.0}, "c_min:"), ({"c_max_N_s_m": 10.0, "c_min_N_s_m": 20.0}, "c_max:"),
    ({"rho_t": -0.1}, "rho_t:"), ({"substeps": 0}, "substeps:"), ({"speed_m_s": 0.0}, "speed:")])
def test_a_bad_problem_names_its_parameter(kw, message):
    base = dict(params=CAR, profile=make_profile(parse_road("iso8608:C"), 2.0, 0, dx_m=0.02), speed_m_s=20.0,
                c_min_N_s_m=1.0, c_max_N_s_m=100.0)
    with pytest.raises(BoundError, match=f"^{message}"):
        BoundProblem(**{**base, **kw})
    with pytest.raises(BoundError, match="^friction:"):
        BoundProblem(**{**base, "params": CAR.with_friction(8.6)})


def test_saq_bound_writes_the_table_and_refuses_bad_input_in_one_line(tmp_path, capsys):
    from saq_sweep.cli import main

    out = tmp_path / "b"
    assert main(["bound", "--road", "iso8608:C", "--speed", "20", "--length", "4", "--laws", "add,type1",
                 "--out", str(out)]) == 0
    rows = (out / "bound.csv").read_text().splitlines()
    assert rows[0] == "name,kind,J,efficiency,in_set,outside_share,stroke_m,force_max_N,status"
    names = [r.split(",")[0] for r in rows[1:]]
    assert names == ["active-optimum", "sa-bound", "passive-optimal", "add", "type1"]
    J = {r.split(",")[0]: float(r.split(",")[2]) for r in rows[1:]}
    assert J["active-optimum"] <= J["sa-bound"] <= min(J["passive-optimal"], J["add"])
    assert "completed: true" in (out / "run.yaml").read_text()
    assert len((out / "optimal.csv").read_text().splitlines()) == 1 + 200 + 1
    assert (out / "bound.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rh = tmp_path / "rh"
    assert main(["bound", "--road", "iso8608:C", "--speed", "20", "--length", "4", "--laws", "add",
                 "--horizon", "0.05", "--preview", "0.1", "--out", str(rh)]) == 0
    J_rh = {r.split(",")[0]: float(r.split(",")[2]) for r in (rh / "bound.csv").read_text().splitlines()[1:]}
    assert J_rh["active-optimum"] <= J_rh["sa-bound"] <= J_rh["passive-optimal"]
    assert "solve_wall_s_per_km:" in (rh / "run.yaml").read_text()
    many = tmp_path / "many"
    assert main(["bound", "--road", "iso8608:C", "--speed", "20", "--length", "2", "--laws", "add",
                 "--objective", "comfort,road-holding", "--seed", "0,1", "--out", str(many)]) == 0
    cases = (many / "cases.csv").read_text().splitlines()
    assert cases[0].startswith("folder,objective,seed,J_active,J_bound,") and cases[0].endswith(",efficiency_add")
    assert [c.split(",")[0] for c in cases[1:]] == ["comfort_seed0", "comfort_seed1", "road-holding_seed0",
                                                    "road-holding_seed1"]
    for c in cases[1:]:
        assert (many / c.split(",")[0] / "bound.csv").is_file() and (many / c.split(",")[0] / "bound.png").is_file()
    capsys.readouterr()
    for argv, line in (
            (["--zeta-min", "0.5", "--zeta-max", "0.2"], "saq bound: error: zeta-max: must be > zeta-min 0.5 (got 0.2)"),
            (["--laws", "sky"], "saq bound: error: laws: unknown law 'sky'"),
            (["--omega", "1:10:3"], "saq bound: error: argument --omega: not allowed with argument --road"),
            (["--objective", "ride"], "saq bound: error: argument --objective: unknown objective 'ride'"),
            (["--seed", "1,1"], "saq bound: error: argument --seed: expected distinct seeds"),
            (["--z-max", "0.0001"], "saq bound: error: z-max: even the firmest damper"),
            (["--f-max", "0.01"], "saq bound: error: f-max: even the softest damper"),
            (["--scheduler", "udp://x"], "saq bound: error: --scheduler: expected none, local or tcp://HOST:PORT")):
        bad = tmp_path / "bad"
        assert main(["bound", "--road", "iso8608:C", "--speed", "20", "--length", "4", *argv, "--out", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(line), err
        assert not bad.exists()


@pytest.mark.parametrize("omega", [3.0, 8.16, 25.0, 68.0])
def test_the_periodic_limit_lies_beneath_the_best_passive_and_the_laws_in_the_set(omega):
    """Must-show 4's ordering at the resonances and between: the periodic optimum of
    T_acc is no higher than the best constant damper at that frequency (closed form) nor
    than the exact engine's passive, type 2* and type 4 (their c(t) stays within
    [zeta 0.05, zeta 2]); and at 8.16 rad/s it is a real gain over the best passive."""
    from saq_plant.model.steady import steady_state

    lo, hi = CAR.c_from_zeta(0.05), CAR.c_from_zeta(2.0)
    lim = periodic_limit(CAR, omega, lo, hi)
    assert lim.converged and lim.T_acc is not None, lim.status
    assert lim.T_acc <= lim.T_acc_passive_best * (1 + 1e-9)
    for name in ("passive", "type2star", "type4"):
        law = LawChoice.of(name).build(CAR)
        ss = steady_state(CAR, law, omega, 0.01)
        assert ss.status == "converged"
        assert lim.T_acc <= ss.T_acc, (name, ss.T_acc, lim.T_acc)
    if omega == 8.16:
        assert lim.T_acc < 0.8 * lim.T_acc_passive_best


def test_the_periodic_transcription_against_the_closed_form_and_a_halved_grid():
    """A collapsed set (c_min = c_max: one passive damper) gives the closed-form T_acc
    within 3e-4 (the transcription's error at 400 intervals per period); the limit moves
    by <= 1 % with 800."""
    from saq_sweep.analysis.ride import passive_transmissibility

    c = CAR.c_from_zeta(0.3)
    fixed = periodic_limit(CAR, 12.0, c, c * (1 + 1e-12))
    exact = passive_transmissibility(CAR, c, np.array([12.0]))[0, 0]
    assert fixed.converged and abs(fixed.T_acc - exact) <= 3e-4 * exact, (fixed.T_acc, exact)
    lo, hi = CAR.c_from_zeta(0.05), CAR.c_from_zeta(2.0)
    a, b = periodic_limit(CAR, 12.0, lo, hi), periodic_limit(CAR, 12.0, lo, hi, n_intervals=800)
    assert a.converged and b.converged and abs(a.T_acc - b.T_acc) <= 0.01 * b.T_acc, (a.T_acc, b.T_acc)
    with pytest.raises(BoundError, match="^omega:"):
        periodic_limit(CAR, -1.0, lo, hi)


def test_receding_horizon_stitches_windows_close_to_the_full_horizon_bound(solved):
    """Must-show 5's method on a road one NLP could still take: 0.1 s windows with 0.3 s
    of preview (a 0.1 s preview costs 2 % on the class-C road: the body's mode takes
    0.8 s), stitched and re-simulated exactly, land within 1e-4 of the one-shot bound
    and below the best passive damper; its windows all converged."""
    problem, res = solved
    c_p, J_p = passive_optimum(problem)
    rh = receding_horizon(problem, 0.1, 0.3, c_p)
    assert rh.converged and len(rh.windows) == 5, rh.windows
    J_full, _ = exact_objective(problem, res.best.c_N_s_m)
    assert J_full * (1 - 1e-6) <= rh.J <= (1 + 1e-4) * J_full, (rh.J, J_full)
    assert rh.J < J_p
    # the active optimum the same way, against its one-shot solve re-simulated exactly
    active = receding_horizon(problem, 0.1, 0.3, 0.0, semi_active=False)
    J_active, _ = exact_objective(problem, np.zeros(problem.n_intervals), force_N=res.active.c_N_s_m)
    assert active.converged and abs(active.J - J_active) <= 1e-3 * J_active and active.J <= rh.J
    with pytest.raises(BoundError, match="^horizon:"):
        receding_horizon(problem, 0.0, 0.1, c_p)


def test_the_working_space_limit_binds_the_bound_and_the_passive_reference():
    """``z_max`` as a constraint: on the bump the unlimited bound strokes further than a
    limit set below that stroke; with the limit the bound's stroke (its schedule
    re-simulated exactly) keeps it, the best passive damper keeps it (a firmer c), a law
    that strokes beyond it is flagged and left out of the ordering -- and the limit costs
    J.  A limit that no constant damper keeps is refused, naming z_max."""
    free = _problem("bump:0.05:2", 10.0)
    laws = [LawChoice.of(n) for n in ("passive", "type4", "add")]
    a = bound_on_road(free, laws)
    stroke_free = float(np.abs(exact_objective(free, a.best.c_N_s_m)[1][:, 0]).max())
    firm = CAR.c_from_zeta(2.0)
    stroke_firm = float(np.abs(exact_objective(free, np.full(free.n_intervals, firm))[1][:, 0]).max())
    z_max = 0.5 * (stroke_free + stroke_firm)
    assert stroke_firm < z_max < stroke_free
    limited = _problem("bump:0.05:2", 10.0, z_max_m=z_max)
    b = bound_on_road(limited, laws)
    assert b.best is not None
    _, states = exact_objective(limited, b.best.c_N_s_m)
    assert np.abs(states[:, 0]).max() <= z_max * (1 + 1e-3)
    c_p, _ = passive_optimum(limited)
    assert np.abs(exact_objective(limited, np.full(limited.n_intervals, c_p))[1][:, 0]).max() <= z_max
    for r in b.laws:
        assert r.in_set == (r.stroke_m <= z_max and next(x for x in a.laws if x.law == r.law).in_set)
        if r.in_set:
            assert b.J_bound <= r.J
    assert b.J_bound > a.J_bound
    with pytest.raises(BoundError, match="^z_max: even the firmest damper"):
        passive_optimum(_problem("bump:0.05:2", 10.0, z_max_m=0.5 * stroke_firm))


def test_the_solves_on_dask_give_what_they_give_in_process():
    """``executor``: the warm-started solves as tasks on a local Dask cluster return the
    same solves (the same J, bit for bit: the same pure function of the same inputs)."""
    from saq_sweep.design.execute import open_executor

    problem = _problem("iso8608:C", 4.0)
    laws = [LawChoice.of(n) for n in ("add", "type4")]
    here = bound_on_road(problem, laws)
    with open_executor("local", 2) as executor:
        there = bound_on_road(problem, laws, executor=executor)
    assert [s.label for s in there.solves] == [s.label for s in here.solves]
    assert [s.J_exact for s in there.solves] == [s.J_exact for s in here.solves]
    assert there.J_bound == here.J_bound
    # several problems: every start of every problem one batch of tasks, each result as it completes
    other = _problem("bump:0.05:2", 8.0)
    with open_executor("local", 2) as executor:
        both = dict(bounds_on_roads([problem, other], laws, executor=executor))
    assert both[0].J_bound == here.J_bound
    assert both[1].J_bound == bound_on_road(other, laws).J_bound


def test_the_wk_filter_state_space_is_iso_2631s_weighting():
    """The Wk filter the bound adds to the model (``wk_state_space``, 8 states) has the
    frequency response of ISO 2631-1 Annex A's Wk (``wk_response``, the product of the
    four sections' transfer functions), 0.01 Hz to 1 kHz, to 1e-10."""
    from saq_sweep.analysis.ride import wk_response, wk_state_space

    A, B, C, D = wk_state_space()
    assert A.shape == (8, 8) and D == 0.0 and np.linalg.eigvals(A).real.max() < 0
    f = np.logspace(-2, 3, 120)
    H = np.array([(C @ np.linalg.solve(2j * np.pi * x * np.eye(8) - A, B))[0, 0] + D for x in f])
    assert np.abs(H / wk_response(f) - 1.0).max() <= 1e-10


def test_the_wk_weighted_comfort_bound_against_the_ride_metrics_weighting():
    """``comfort-wk``: the exact re-simulation with the filter's states (a constant damper)
    against the exact engine's ride weighted as the ride metrics weigh it (FFT times
    Wk(j w)) within 1e-3; then the bracket with the filter in the NLP: J_active <= J_bound
    <= every in-set law, below the best passive damper, the transcription within 1 % of
    the exact J."""
    o = OBJECTIVES["comfort-wk"]
    problem = _problem("iso8608:C", 10.0, rho_a=o.rho_a, rho_t=o.rho_t, rho_z=o.rho_z, wk=o.wk)
    assert problem.n_states == 12
    c = CAR.c_from_zeta(0.3)
    J_exact, _ = exact_objective(problem, np.full(problem.n_intervals, c))
    history = ride(CAR, LawChoice.of("passive", {"zeta": 0.3}).build(CAR), problem.profile, problem.speed_m_s)
    assert abs(objective_of_ride(problem, history) - J_exact) <= 1e-3 * J_exact
    res = bound_on_road(problem, [LawChoice.of(n) for n in ("add", "type4", "shadd")])
    assert res.best is not None and res.active.converged
    assert res.active.J <= res.J_bound < 0.95 * res.J_passive
    for r in res.laws:
        assert r.in_set and res.J_bound <= r.J, (r.law, r.J, res.J_bound)
    assert abs(res.best.J - res.J_bound) <= 0.01 * res.J_bound


def test_the_force_limit_binds_the_bound_the_active_optimum_and_the_passive_reference():
    """``f_max`` (the damper's force limit) as a constraint: set below the unlimited
    bound's peak force on the bump (and above the softest damper's), the bound's force
    keeps it at every node, so does the active optimum's, the best passive damper keeps it
    (a softer c), a law that pushes harder is flagged -- and the limit costs J.  A limit
    below what the softest damper pushes is refused, naming f_max."""
    free = _problem("bump:0.05:2", 10.0)
    laws = [LawChoice.of(n) for n in ("passive", "type4", "add")]
    a = bound_on_road(free, laws)
    peak = float(np.abs(a.best.force_N).max())
    soft = CAR.c_from_zeta(0.05)
    _, soft_states = exact_objective(free, np.full(free.n_intervals, soft))
    soft_peak = float(np.abs(soft * (soft_states[:, 2] - soft_states[:, 3])).max())
    f_max = 0.5 * (peak + soft_peak)
    assert soft_peak < f_max < peak
    limited = _problem("bump:0.05:2", 10.0, f_max_N=f_max)
    b = bound_on_road(limited, laws)
    assert b.best is not None and b.active.converged
    vr = b.best.states[:, 2] - b.best.states[:, 3]
    assert np.abs(b.best.c_N_s_m * vr[:-1]).max() <= f_max * (1 + 1e-6)
    assert np.abs(b.best.c_N_s_m * vr[1:]).max() <= f_max * (1 + 1e-6)
    assert np.abs(b.active.force_N).max() <= f_max * (1 + 1e-6)
    c_p, _ = passive_optimum(limited)
    _, states = exact_objective(limited, np.full(limited.n_intervals, c_p))
    assert np.abs(c_p * (states[:, 2] - states[:, 3])).max() <= f_max
    for r in b.laws:
        assert r.in_set == (r.force_max_N <= f_max * (1 + 1e-6) and next(x for x in a.laws if x.law == r.law).in_set)
        if r.in_set:
            assert b.J_bound <= r.J
    assert a.J_bound < b.J_bound < b.J_passive
    with pytest.raises(BoundError, match="^f_max: even the softest damper"):
        passive_optimum(_problem("bump:0.05:2", 10.0, f_max_N=0.5 * soft_peak))
