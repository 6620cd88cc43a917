"""Tests of auv_gym.planning: R_tot (eq. 1-2), constraints (eq. 6-8), the annealer."""

from __future__ import annotations

import itertools
import json
import os

import numpy as np
import pytest

from auv_gym.fields import UncertaintyField
from auv_gym.planning import (
    AnnealingSchedule,
    Mission,
    constraint_violations,
    default_endpoints,
    greedy_waypoints,
    is_feasible,
    plan_waypoints,
    random_feasible_mission,
    repair_initial_guess,
    straight_initial_guess,
    total_reduction,
)


def _brute_force_total_reduction(field, p, d_r):
    """Eq. 1-2 as written: R(p_1) + sum_i R(p_i) prod_{k<i} phi(p_i, p_k)."""
    total = 0.0
    for i in range(len(p)):
        prod = 1.0
        for k in range(i):
            prod *= 0.0 if np.hypot(*(p[i] - p[k])) <= d_r else 1.0
        total += float(field(p[i])) * prod
    return total


@pytest.fixture(scope="module")
def default_field() -> UncertaintyField:
    return UncertaintyField.default()


def _sine_field() -> UncertaintyField:
    lon, lat = np.linspace(0, 3, 61), np.linspace(0, 2, 41)
    x, y = np.meshgrid(lon, lat)
    return UncertaintyField(lon, lat, 1.5 + np.sin(3 * x) * np.cos(2 * y))


def test_total_reduction_matches_a_brute_force_loop_for_single_and_batched_paths():
    field = _sine_field()
    rng = np.random.default_rng(0)
    paths = rng.uniform([0, 0], [3, 2], size=(20, 9, 2))
    paths[:, 3] = paths[:, 1]  # duplicates: always within D_R
    for d_r in (0.0, 0.3, 0.8):
        batched = total_reduction(field, paths, d_r)
        assert batched.shape == (20,)
        expected = [_brute_force_total_reduction(field, p, d_r) for p in paths]
        np.testing.assert_allclose(batched, expected, rtol=1e-12)
        assert total_reduction(field, paths[0], d_r) == pytest.approx(expected[0], rel=1e-12)


def test_a_point_exactly_at_d_r_from_an_earlier_one_adds_nothing_and_order_matters():
    lon, lat = np.linspace(-1, 1, 3), np.linspace(-1, 1, 3)
    x, _ = np.meshgrid(lon, lat)
    field = UncertaintyField(lon, lat, 2.0 + x)  # R = 2 + lon
    a, b = np.array([0.0, 0.0]), np.array([0.3, 0.0])
    assert total_reduction(field, np.stack([a, b]), 0.3) == pytest.approx(2.0)  # b is at D_R
    assert total_reduction(field, np.stack([b, a]), 0.3) == pytest.approx(2.3)  # earlier counts
    just_out = np.array([0.3 + 1e-9, 0.0])
    assert total_reduction(field, np.stack([a, just_out]), 0.3) == pytest.approx(4.3 + 1e-9)


def test_constraints_of_eq_6_to_8_are_checked_strictly():
    s, e = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    ok = np.array([[0.0, 0.0], [1.9, 0.0], [3.0, 0.0], [4.0, 0.0]])
    assert is_feasible(ok, s, e, 2.0)
    at_v_r = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]])
    assert any("eq. 6" in v for v in constraint_violations(at_v_r, s, e, 2.0))
    moved_end = ok.copy()
    moved_end[-1] = [4.0, 0.1]
    assert any("eq. 8" in v for v in constraint_violations(moved_end, s, e, 2.0))


def test_infeasible_problems_and_bad_arguments_raise_clear_errors(default_field):
    with pytest.raises(ValueError, match="infeasible"):
        plan_waypoints(default_field, [0.0, 0.0], [28.0, 0.0], n=15, v_r=2.0)
    with pytest.raises(ValueError, match="method"):
        plan_waypoints(default_field, method="magic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="cooling"):
        AnnealingSchedule(cooling=1.0)
    with pytest.raises(ValueError, match="max_attempts"):
        AnnealingSchedule(max_attempts=0)
    with pytest.raises(ValueError, match="n must be"):
        plan_waypoints(default_field, n=1)


def test_initial_guesses_and_random_missions_are_feasible_even_when_tight():
    rng = np.random.default_rng(3)
    s = np.array([0.0, 0.0])
    for dist in (0.0, 1.0, 27.9):  # up to just below (n - 1) V_R = 28
        e = np.array([dist, 0.0])
        assert is_feasible(straight_initial_guess(s, e, 15, 2.0), s, e, 2.0)
        for _ in range(20):
            p = random_feasible_mission(s, e, 15, 2.0, rng, bounds=(-5.0, 33.0, -5.0, 5.0))
            assert is_feasible(p, s, e, 2.0)
            assert np.all(p[:, 1] >= -5.0) and np.all(p[:, 1] <= 5.0)


SHORT = AnnealingSchedule.short()


def test_every_planned_mission_satisfies_the_constraints(default_field):
    s, e = default_endpoints(default_field)
    for method in ("paper", "adaptive", "greedy", "random"):
        m = plan_waypoints(
            default_field, s, e, schedule=SHORT, seed=1, method=method, chains=2, restarts=20
        )
        assert m.waypoints.shape == (15, 2)
        assert is_feasible(m.waypoints, s, e, 2.0), (
            method,
            constraint_violations(m.waypoints, s, e),
        )
        assert m.total_reduction == pytest.approx(total_reduction(default_field, m.waypoints, 0.3))
        lo0, lo1, la0, la1 = default_field.bounds
        assert np.all((m.waypoints[:, 0] >= lo0) & (m.waypoints[:, 0] <= lo1))
        assert m.method == method and m.field_name == default_field.name


def test_allow_land_false_keeps_interior_points_off_land(default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(
        default_field, s, e, schedule=SHORT, seed=2, method="adaptive", chains=2, allow_land=False
    )
    assert not default_field.land_at(m.waypoints[1:-1]).any()
    with pytest.raises(ValueError, match="on land"):
        land_guess = straight_initial_guess(s, e, 15)
        land_guess[5] = [-121.5, 37.0]  # inland
        plan_waypoints(default_field, s, e, schedule=SHORT, initial=land_guess, allow_land=False)


def test_random_baseline_with_allow_land_false_keeps_interior_points_off_land(default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(default_field, s, e, seed=0, method="random", restarts=50, allow_land=False)
    assert not default_field.land_at(m.waypoints[1:-1]).any()
    assert is_feasible(m.waypoints, s, e, 2.0)
    # And every one of the random missions, not just the best: a direct draw.
    rng = np.random.default_rng(1)
    for _ in range(30):
        p = random_feasible_mission(
            s, e, 15, 2.0, rng, bounds=default_field.bounds, land=default_field.land_at
        )
        assert is_feasible(p, s, e, 2.0) and not default_field.land_at(p[1:-1]).any()


def test_random_mission_raises_when_no_sea_point_is_reachable():
    lon, lat = np.linspace(0, 4, 41), np.linspace(0, 4, 41)
    land = np.ones((41, 41), bool)  # all land
    field = UncertaintyField(lon, lat, np.zeros((41, 41)), land)
    with pytest.raises(ValueError, match="no admissible point 2 of 5"):
        random_feasible_mission(
            [0.5, 0.5],
            [3.5, 0.5],
            5,
            2.0,
            np.random.default_rng(0),
            bounds=field.bounds,
            land=field.land_at,
        )


@pytest.mark.parametrize("method", ["greedy", "paper", "adaptive", "random"])
@pytest.mark.parametrize("n", [3, 5])
def test_no_method_puts_points_on_land_when_only_land_is_reachable(method, n):
    """A land strip x in [0.8, 3.3] between start (0.3) and end (3.6): with V_R = 2 no
    sea point is admissible (the old greedy planner put its fallback step on land)."""
    lon, lat = np.linspace(0, 4, 41), np.linspace(0, 4, 41)
    land = np.zeros((41, 41), bool)
    land[:, 8:34] = True
    field = UncertaintyField(lon, lat, np.ones((41, 41)), land)
    kw = dict(n=n, method=method, allow_land=False, seed=1, restarts=5, schedule=SHORT, chains=2)
    with pytest.raises(ValueError, match="land|admissible"):
        plan_waypoints(field, [0.3, 1.7], [3.6, 2.2], **kw)
    with pytest.raises(ValueError, match="allow_land=False"):
        greedy_waypoints(field, [0.3, 1.7], [3.6, 2.2], n, allow_land=False)
    # with land allowed every method plans the same problem
    m = plan_waypoints(field, [0.3, 1.7], [3.6, 2.2], **dict(kw, allow_land=True))
    assert is_feasible(m.waypoints, [0.3, 1.7], [3.6, 2.2], 2.0)


def test_default_paper_call_with_allow_land_false_repairs_the_straight_guess(default_field):
    """The straight start-end segment of the default field crosses land (2 of its 13
    interior points); the default call repairs them instead of raising."""
    s, e = default_endpoints(default_field)
    straight = straight_initial_guess(s, e, 15)
    assert default_field.land_at(straight[1:-1]).sum() == 2  # the case being tested
    fixed = repair_initial_guess(default_field, straight, 2.0)
    assert is_feasible(fixed, s, e, 2.0) and not default_field.land_at(fixed[1:-1]).any()
    moved = np.any(fixed != straight, axis=1)
    np.testing.assert_array_equal(moved[1:-1], default_field.land_at(straight[1:-1]))
    # Each moved point went to the nearest admissible sea node (brute force over all nodes).
    cx, cy = np.meshgrid(default_field.lon, default_field.lat)
    nodes = np.stack([cx.ravel(), cy.ravel()], -1)[~default_field.land.ravel()]
    for i in np.flatnonzero(moved):
        ok = (np.hypot(*(nodes - fixed[i - 1]).T) < 2.0) & (
            np.hypot(*(nodes - e).T) < (14 - i) * 2.0
        )
        d = np.hypot(*(nodes[ok] - straight[i]).T)
        assert np.hypot(*(fixed[i] - straight[i])) == pytest.approx(d.min(), abs=1e-12)
    m = plan_waypoints(default_field, *default_endpoints(default_field), allow_land=False)
    assert m.info["repaired_initial_points"] == 2
    assert not default_field.land_at(m.waypoints[1:-1]).any()
    assert is_feasible(m.waypoints, s, e, 2.0)
    # allow_land=True (the paper's default) leaves Algorithm 1's guess as it is.
    lit = plan_waypoints(default_field, s, e, schedule=SHORT, seed=0)
    assert lit.info["repaired_initial_points"] == 0


def test_same_seed_gives_the_same_mission_and_another_seed_another(default_field):
    s, e = default_endpoints(default_field)
    a = plan_waypoints(default_field, s, e, schedule=SHORT, seed=7)
    b = plan_waypoints(default_field, s, e, schedule=SHORT, seed=7)
    c = plan_waypoints(default_field, s, e, schedule=SHORT, seed=8)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert a.history.energy == b.history.energy
    assert not np.array_equal(a.waypoints, c.waypoints)


def test_incremental_annealing_is_the_same_chain_as_full_re_evaluation(default_field):
    """Scalar O(N) deltas and batched speculative evaluation reproduce the sequential
    algorithm with O(N^2) re-evaluation of R_tot move for move."""
    s, e = default_endpoints(default_field)
    init = greedy_waypoints(default_field, s, e)
    # hot enough for scalar steps, cold enough for long rejection runs (batched)
    sched = AnnealingSchedule(t0=1e-2, cooling=0.6, t_min=1e-7, max_attempts=400)
    fast = plan_waypoints(default_field, s, e, schedule=sched, seed=3, initial=init)
    ref = plan_waypoints(
        default_field, s, e, schedule=sched, seed=3, initial=init, incremental=False
    )
    assert 0 < fast.info["batched_attempts"] < fast.info["attempts"]
    assert fast.info["attempts"] == ref.info["attempts"]
    np.testing.assert_array_equal(fast.waypoints, ref.waypoints)
    np.testing.assert_allclose(fast.history.energy, ref.history.energy, rtol=1e-12)


def test_history_follows_the_cooling_schedule(default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(default_field, s, e, schedule=SHORT, seed=4)
    t = np.array(m.history.temperature)
    assert len(t) == SHORT.n_levels + 1  # the level below t_min gets one attempt (Algorithm 1)
    np.testing.assert_allclose(t[1:] / t[:-1], SHORT.cooling, rtol=1e-12)
    assert t[-2] >= SHORT.t_min > t[-1]
    att = np.array(m.history.attempts)
    assert np.all(att[:-1] <= SHORT.max_attempts - 1) and att[-1] == 1
    acc = np.array(m.history.acceptance)
    assert np.all(acc * att <= SHORT.max_successes + 1e-9)
    assert sum(m.history.attempts) == m.info["attempts"]


def test_mission_json_round_trip_is_exact_and_atomic(tmp_path, default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(default_field, s, e, schedule=SHORT, seed=5)
    path = tmp_path / "mission.json"
    m.to_json(path)
    back = Mission.from_json(path)
    np.testing.assert_array_equal(back.waypoints, m.waypoints)
    assert back.total_reduction == m.total_reduction and back.seed == 5 and back.method == "paper"
    assert back.history.temperature == m.history.temperature
    assert (back.d_r, back.v_r, back.field_name) == (0.3, 2.0, default_field.name)
    assert os.listdir(tmp_path) == ["mission.json"]
    assert json.loads(path.read_text())["waypoints"][0] == s.tolist()


def _bumps_problem():
    """Four narrow bumps: A, B, C on an arc (each reachable from the previous) and a
    higher decoy D that a myopic planner takes first, after which A-B-C is out of reach."""
    lon, lat = np.arange(-0.5, 5.5001, 0.025), np.arange(-2.0, 3.0001, 0.025)
    centers = np.array([[1.2, 1.4], [2.5, 2.2], [3.8, 1.4], [1.5, -1.0]])
    heights = np.array([1.0, 1.0, 1.0, 1.3])
    field = UncertaintyField.from_gaussians(lon, lat, centers, heights, [0.15] * 4)
    return field, np.array([0.0, 0.0]), np.array([5.0, 0.0]), centers, heights


def _brute_force_best_bump_value(centers, heights, start, end, n, v_r):
    """Best sum of distinct bump heights over bump sequences the constraints allow, with
    fillers (points worth ~0) anywhere between: k fillers span a gap < (k + 1) V_R."""
    best = 0.0
    m = n - 2
    for k in range(m + 1):
        for seq in itertools.permutations(range(len(centers)), k):
            fillers = m - k
            fixed = [start, *centers[list(seq)], end]
            gaps = [np.hypot(*(b - a)) for a, b in itertools.pairwise(fixed)]
            # distribute fillers over the gaps: feasible iff sum over gaps of the fillers
            # each gap needs, ceil(d / V_R) - 1, fits in the budget
            need = sum(max(int(np.ceil(g / v_r - 1e-12)) - 1, 0) for g in gaps)
            if need <= fillers:
                best = max(best, float(heights[list(seq)].sum()))
    return best


def test_the_strong_planner_finds_the_known_optimum_that_greedy_misses():
    field, s, e, centers, heights = _bumps_problem()
    optimum = _brute_force_best_bump_value(centers, heights, s, e, 5, 2.0)
    assert optimum == pytest.approx(3.0)  # A, B, C -- not the decoy
    greedy = plan_waypoints(field, s, e, n=5, method="greedy")
    assert greedy.total_reduction < 0.6 * optimum
    strong = plan_waypoints(field, s, e, n=5, schedule=SHORT, seed=0, method="adaptive")
    assert strong.total_reduction == pytest.approx(optimum, rel=0.01)
    np.testing.assert_allclose(np.sort(strong.waypoints[1:-1, 0]), centers[:3, 0], atol=0.05)


def test_paper_annealing_beats_the_random_baseline_on_the_default_field(default_field):
    """One run of the paper's full schedule (~2 s) against the best of 200 random missions."""
    s, e = default_endpoints(default_field)
    sa = plan_waypoints(default_field, s, e, seed=0)
    assert len(sa.history) == AnnealingSchedule.paper().n_levels + 1
    rand = plan_waypoints(default_field, s, e, seed=0, method="random", restarts=200)
    assert sa.total_reduction > 1.5 * rand.total_reduction


def test_adaptive_returns_the_best_state_each_chain_saw_and_beats_greedy(default_field):
    """Greedy (8.11) beats the paper's literal schedule (~6.0) on the default field; the
    adaptive planner starts chain 0 from the greedy path and keeps each chain's best state,
    so it can never end below greedy (with final states, chain 0 of seed 0 ends at 7.89)."""
    s, e = default_endpoints(default_field)
    greedy = plan_waypoints(default_field, s, e, seed=0, method="greedy")
    one = plan_waypoints(default_field, s, e, seed=0, method="adaptive", chains=1)
    assert one.total_reduction >= greedy.total_reduction - 1e-12
    # The best state seen is at least as good as every level-end state of the chain.
    assert one.total_reduction >= max(-np.array(one.history.energy)) - 1e-9
    assert one.info["chain_values"][0] >= one.info["chain_final_values"][0]
    full = plan_waypoints(default_field, s, e, seed=0, method="adaptive")
    assert full.total_reduction >= greedy.total_reduction
    assert full.total_reduction == pytest.approx(max(full.info["chain_values"]), rel=1e-12)


def test_paper_returns_its_final_state_and_reports_the_best_seen(default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(default_field, s, e, schedule=SHORT, seed=3)
    assert m.total_reduction == pytest.approx(-m.history.energy[-1], rel=1e-9)  # final state
    best = np.array(m.info["best_seen_waypoints"])
    assert is_feasible(best, s, e, 2.0)
    assert m.info["best_seen_reduction"] == pytest.approx(total_reduction(default_field, best))
    assert m.info["best_seen_reduction"] >= max(-np.array(m.history.energy)) - 1e-9


def test_adaptive_chains_widen_steps_when_hot_and_narrow_them_when_cold(default_field):
    s, e = default_endpoints(default_field)
    m = plan_waypoints(default_field, s, e, schedule=SHORT, seed=6, method="adaptive", chains=1)
    std = np.array(m.history.step_std)
    assert std.max() == pytest.approx(1.0)  # V_R / 2 while everything is accepted
    assert std[-1] < SHORT.step_std  # below the paper's step once cold
    paper = plan_waypoints(default_field, s, e, schedule=SHORT, seed=6)
    assert set(paper.history.step_std) == {SHORT.step_std}
