"""The late-skip guard shared by every waypoint-tracking baseline of AUVInformative-v0
(baselines.informative.guard): the rule is the stated quantile, the guard keeps a plan
that fits, skips to the first later waypoint that fits with a land-free leg, and on a
suite mission brings home the paper's decoupled plan that the plain tracker cannot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auv_gym.benchmark.informative_suite import load_informative_suite, run_mission
from auv_gym.envs.informative_config import InformativeConfig
from baselines.informative.agents import WaypointTracker
from baselines.informative.evaluate import plan_tracker
from baselines.informative.guard import GUARD, LateSkipGuard, TimeRule
from baselines.informative.paths import LegModel
from baselines.informative.planner import paper_plan


@pytest.fixture(scope="module")
def model() -> LegModel:
    return LegModel.for_physics(InformativeConfig().physics)


def test_the_rule_is_the_stated_quantile_and_checks_its_fields() -> None:
    rule = TimeRule(factor=1.5, spread=2.0, reserve=3.0)
    assert rule.need(16.0) == 1.5 * 16 + 2.0 * 4 + 3.0
    assert np.array_equal(rule.need(np.array([0.0, 4.0, -1.0])), [3.0, 13.0, 3.0])
    with pytest.raises(ValueError, match=r"TimeRule.spread must be finite and >= 0"):
        TimeRule(spread=-1.0)
    with pytest.raises(ValueError, match=r"TimeRule.factor"):
        TimeRule(factor=math.nan)
    with pytest.raises(ValueError, match=r"LateSkipGuard.every must be >= 1"):
        LateSkipGuard(None, every=0)  # type: ignore[arg-type]


def test_the_guard_skips_to_the_first_waypoint_that_fits_off_land(model: LegModel) -> None:
    # start, three interior waypoints, end; the vehicle at the start heading north
    wp = np.array([[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.5], [2.0, 0.0]])
    p, heading = wp[0], math.pi / 2
    g = LateSkipGuard(model)
    need = [float(GUARD.need(g.rest_time(p, heading, wp[j:]))) for j in range(1, 5)]
    assert need == sorted(need, reverse=True)  # each skip shortens the rest
    never = lambda a, b: False  # noqa: E731
    assert g.choose(p, heading, wp, 1, need[0] + 0.01, never) == 1  # fits: no skip
    assert g.choose(p, heading, wp, 1, need[0] - 0.01, never) == 2
    assert g.choose(p, heading, wp, 1, need[2] + 0.01, never) == 3
    # the leg to waypoint 3 crosses land: the next that fits, the end
    to_3 = lambda a, b: bool(np.array_equal(b, wp[3]))  # noqa: E731
    assert g.choose(p, heading, wp, 1, need[2] + 0.01, to_3) == 4
    # nothing fits: the land-free rest of least time, the end, or 3 when the end's leg is land
    assert g.choose(p, heading, wp, 1, 1.0, never) == 4
    to_end = lambda a, b: bool(np.array_equal(b, wp[4]))  # noqa: E731
    assert g.choose(p, heading, wp, 1, 1.0, to_end) == 3
    every = lambda a, b: True  # noqa: E731
    assert g.choose(p, heading, wp, 2, 1.0, every) == 2


def test_the_guard_brings_the_paper_plan_home_where_the_plain_tracker_cannot() -> None:
    """informative-short (T = 40), the coastal default mission, the suite's seeds 0, 1:
    the paper's 15-waypoint plan needs about 55 time units; tracked plainly the vehicle
    runs out of time, with the guard it skips waypoints (off land) and arrives."""
    tiers, _ = load_informative_suite()
    t = tiers["informative-short"]
    m = t.missions[0]
    model = LegModel.for_physics(t.config.physics)
    plan = paper_plan(m.field, m.start, m.end)
    assert model.path_time(plan) > t.config.time_budget
    seeds = [0, 1]
    plain = WaypointTracker(model, [plan] * 2, t.config.physics.delta)
    lost = run_mission(plain.act, t.config, m, seeds)
    assert list(lost["reason"]) == ["budget", "budget"]
    home = run_mission(plan_tracker(model, plan, 2, t.config).act, t.config, m, seeds)
    assert home["reached"].all(), home["reason"]
    assert np.all(home["delivered"] > 0.0)
