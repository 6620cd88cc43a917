"""Baselines of AUVInformative-v0 (baselines.informative): every baseline reaches the end
on fixed missions, the certified bound is above every agent, plans respect their budget
and stay off land."""

from __future__ import annotations

import numpy as np
import pytest

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_fields import draw_endpoints, make_bank
from auv_gym.fields import UncertaintyField
from auv_gym.planning import default_endpoints
from baselines.informative.agents import GreedyAgent, WaypointTracker
from baselines.informative.evaluate import (
    Mission,
    calibrated_plan,
    plan_tracker,
    rollout,
    straight_reference,
)
from baselines.informative.guard import GUARD
from baselines.informative.paths import (
    CLEARANCE,
    LegModel,
    crosses_land,
    information_along,
    land_distance,
    meets_land,
    sample_polyline,
)
from baselines.informative.planner import (
    DOCK_CLEARANCE,
    PLAN_SPACING,
    adaptive_plan,
    clear_of_land,
    dock_approach,
    land_free_detour,
    paper_plan,
    plan_budgeted,
)

SEEDS = [0, 1, 2, 3]


@pytest.fixture(scope="module")
def setting():
    """A random-field mission whose budget fits the paper's plan (1.4 E[T] + 5): field 0
    of the training bank (land-free) with endpoints drawn from seed 2012."""
    base = InformativeConfig()
    bank = make_bank("random", base)
    _, s, e = draw_endpoints(np.random.default_rng(2012), bank, base, index=0)
    mission = Mission("random", bank.fields[0], s, e)
    model = LegModel.for_physics(base.physics)
    pp = paper_plan(mission.field, mission.start, mission.end)
    cfg = base.replace(time_budget=round(1.4 * model.path_time(pp) + 5.0))
    return cfg, mission, model, pp


@pytest.fixture(scope="module")
def results(setting):
    cfg, m, model, pp = setting
    plan, _ = calibrated_plan(m, cfg, model, rounds=3, episodes=4, iterations=400)
    agents = {
        "paper": plan_tracker(model, pp, len(SEEDS), cfg),
        "adaptive": plan_tracker(model, adaptive_plan(m.field, m.start, m.end), len(SEEDS), cfg),
        "budget": plan_tracker(model, plan, len(SEEDS), cfg),
        "greedy": GreedyAgent(model),
    }
    return {name: rollout(m, cfg, agent, SEEDS) for name, agent in agents.items()}


def test_every_baseline_reaches_the_end(results):
    for name, rec in results.items():
        assert rec["reached"].all(), (name, rec["reason"])
        assert np.all(rec["delivered"] == rec["information"])


def test_bound_is_above_every_agent(results):
    for name, rec in results.items():
        assert np.all(rec["information"] <= rec["bound"]), name
    bounds = [rec["bound"] for rec in results.values()]
    assert all(np.array_equal(bounds[0], b) for b in bounds)  # common noise: one bound


def test_detours_pay_off(setting, results):
    cfg, m, _, _ = setting
    straight = straight_reference(m, cfg)
    assert max(rec["delivered"].mean() for rec in results.values()) >= 1.5 * straight


def test_budget_plan_respects_its_estimate_and_stays_off_land():
    cfg = InformativeConfig(time_budget=40.0)
    model = LegModel.for_physics(cfg.physics)
    field = UncertaintyField.default()
    s, e = default_endpoints(field)
    assert crosses_land(field, sample_polyline(np.stack([s, e]), 0.02), np.stack([s, e]), 0.2)
    detour = land_free_detour(field, s, e, cfg.harbour_radius)
    plan = plan_budgeted(field, s, e, cfg, model, iterations=300)
    assert GUARD.need(model.path_time(plan)) <= 40.0
    ends = plan[[0, -1]]
    assert not crosses_land(field, sample_polyline(plan, 0.02), ends, 0.2, CLEARANCE)
    samples = sample_polyline(detour, 0.02)
    assert (
        information_along(field, sample_polyline(plan, 0.02), 0.3)[0]
        > information_along(field, samples, 0.3)[0]
    )


def test_guard_skips_waypoints_when_late(setting):
    """A plan far too long for the budget: the plain tracker runs out of time, the guarded
    one skips waypoints and comes home."""
    cfg, m, model, _ = setting
    budget = round(1.3 * model.path_time(np.stack([m.start, m.end])) + 5.0)
    loop = np.clip(m.start + np.array([(0, 0), (0, 1.5), (1.5, 1.5), (1.5, 0)]), 0.3, 4.7)
    far = np.concatenate([loop, m.end[None]])
    assert model.path_time(far) > budget
    short = cfg.replace(time_budget=float(budget))
    guarded = WaypointTracker(model, [far] * 2, cfg.physics.delta, guard=GUARD)
    plain = WaypointTracker(model, [far] * 2, cfg.physics.delta)
    assert rollout(m, short, guarded, [0, 1])["reached"].all()
    assert not rollout(m, short, plain, [0, 1])["reached"].any()


def test_decoupled_plans_are_made_flyable_off_land():
    """The paper's plan on the coastal mission has a waypoint 0.05 off the coast near
    Santa Cruz (3 of the suite's 32 vehicles ran aground there): it is dropped, and every
    leg keeps CLEARANCE off land outside the harbours; a clear plan is unchanged."""
    from auv_gym.planning import plan_waypoints

    field = UncertaintyField.default()
    s, e = default_endpoints(field)
    raw = plan_waypoints(field, s, e, method="paper", seed=0, allow_land=False).waypoints
    ends = raw[[0, -1]]
    near = [crosses_land(field, p[None], ends, 0.2, CLEARANCE) for p in raw[1:-1]]
    assert any(near)  # the raw plan has a waypoint near land (power)
    plan = paper_plan(field, s, e)
    assert np.array_equal(plan[[0, -1]], ends) and len(plan) < len(raw)
    for a, b in zip(plan[:-1], plan[1:], strict=True):
        leg = sample_polyline(np.stack([a, b]), 0.02)
        assert not crosses_land(field, leg, ends, 0.2, CLEARANCE)
    assert np.array_equal(clear_of_land(field, plan, 0.2), plan)


def test_a_dock_is_approached_from_its_water_side():
    """The coastal random-1 mission of informative-v2: the adaptive plan's last leg (1.19
    long, from the south-east) keeps 0.17 off the coast 0.25 from the dock, where 2 of the
    suite's 32 vehicles ran aground east of the harbour. dock_approach puts one waypoint
    2 harbour before the dock, at the most water of the directions whose legs are clear
    (checked here by brute force over a finer circle); a plan whose end is clear, or a
    land-free field, is left as it is."""
    from auv_gym.benchmark.informative_suite import load_informative_suite

    tier = load_informative_suite()[0]["informative"]
    m = next(x for x in tier.missions if x.name == "random-1")
    h = tier.config.harbour_radius
    plan = np.stack([m.start, [2.46694173, 4.02835776], [2.0, 5.125]])  # the shipped tail
    ends = plan[[0, -1]]
    assert np.array_equal(plan[-1], m.end)
    assert not meets_land(m.field, plan[-2:], ends, h, PLAN_SPACING)  # clear at DEPART ...
    assert meets_land(m.field, plan[-2:], ends, h, PLAN_SPACING, DOCK_CLEARANCE)  # ... not here
    out = dock_approach(m.field, plan, h)
    assert len(out) == len(plan) + 1
    assert np.array_equal(out[:-2], plan[:-1]) and np.array_equal(out[-1], plan[-1])
    p = out[-2]
    assert np.hypot(*(p - m.end)) == pytest.approx(2 * h, rel=1e-12)
    assert not meets_land(m.field, out[-3:], ends, h, PLAN_SPACING)
    # the most water: no clear direction of a 360-point circle has more (the 72 of the
    # planner are a subset, so they tie at best)
    a = np.arange(360) * (2 * np.pi / 360)
    ring = m.end + 2 * h * np.stack([np.cos(a), np.sin(a)], axis=1)
    ring = ring[m.field.contains(ring)]
    clear = [
        q
        for q in ring
        if not meets_land(m.field, np.stack([plan[-2], q, m.end]), ends, h, PLAN_SPACING)
    ]
    best = max(land_distance(m.field, np.array(clear)))  # fmt: skip
    assert land_distance(m.field, p[None])[0] == pytest.approx(best, abs=0.02)
    assert p[0] < m.end[0]  # west of the dock, away from the coast the current sets onto
    assert np.array_equal(dock_approach(m.field, out, h), out)  # the new last leg is clear
    dry = next(x for x in tier.missions if x.name == "random-0")
    straight = np.stack([dry.start, dry.end])
    assert np.array_equal(dock_approach(dry.field, straight, h), straight)


def test_mission_is_a_plain_record():
    f = UncertaintyField.default()
    s, e = default_endpoints(f)
    m = Mission("x", f, s, e)
    assert m.name == "x" and np.array_equal(m.start, s)


def test_planner_rule_equals_the_env_rule_along_a_flown_path():
    """information_along (what the planners optimise) on the positions an env episode
    recorded gives the env's own information and sites."""
    from auv_gym.envs.informative import AUVInformativeEnv

    env = AUVInformativeEnv(field="random", start=(2.0, 2.0), end=(3.0, 3.5), time_budget=25.0)
    obs, info = env.reset(seed=7)
    positions = [info["position"]]
    done = False
    while not done:
        obs, _, done, _, info = env.step(np.array([np.clip(3 * obs[1], -1, 1)]) * 0.3)
        positions.append(info["position"])
    total, sites = information_along(env.field, np.array(positions), env.config.d_r)
    assert total == pytest.approx(info["information"], rel=1e-12)
    assert np.array_equal(sites, env.sites)
