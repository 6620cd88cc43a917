"""The world-frame HJB oracle agent (baselines.oracle): it acts with the feedback of the
running leg in the episode's true current, hands over like the env, is deterministic,
agrees between single and vector envs, and beats the other agents paired on common noise."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig
from auv_gym.hjb.world.solver import solve_leg
from baselines.classical import CurrentCompensatingAgent, HeadingLawAgent
from baselines.hjb_agent import HJBAgent
from baselines.oracle import HJBOracleAgent

ENV_ID = "AUVWaypoint-v0"
COARSE: dict[str, Any] = {"h": 0.05, "n_theta": 32, "cache": False}
TWO_LEGS = np.array([[0.0, 0.0], [0.6, 0.2], [0.9, -0.3]])
STRONG: dict[str, Any] = {
    "current_model": "gradient",
    "current_strength": 0.8,
    "current_grid_size": 256,
}


def _episode(agent, seed: int, mission: np.ndarray, **kw):
    env: Any = gym.make(ENV_ID, mission=mission, **kw)
    getattr(agent, "bind", lambda e: None)(env)
    obs, _ = env.reset(seed=seed)
    actions, cost = [], 0.0
    while True:
        a, _ = agent.predict(obs)
        actions.append(a)
        obs, r, term, trunc, info = env.step(a)
        cost -= float(r)
        if term or trunc:
            return np.array(actions), cost, info


def _vector_costs(agent, seeds: list[int], mission: np.ndarray, **kw):
    venv: Any = gym.make_vec(
        ENV_ID, num_envs=len(seeds), vectorization_mode="vector_entry_point", mission=mission, **kw
    )
    getattr(agent, "bind", lambda e: None)(venv)
    obs, _ = venv.reset(seed=seeds)
    cost = np.zeros(len(seeds))
    done = np.zeros(len(seeds), dtype=bool)
    while not done.all():
        a, _ = agent.predict(obs)
        obs, r, term, trunc, _ = venv.step(a)
        cost[~done] -= r[~done]
        done |= term | trunc
    return cost


def test_oracle_needs_bind_and_a_matching_batch() -> None:
    agent = HJBOracleAgent(**COARSE)
    with pytest.raises(RuntimeError, match="bind"):
        agent.predict(np.zeros(2, dtype=np.float32))
    venv: Any = gym.make_vec(
        ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", mission=TWO_LEGS
    )
    obs, _ = venv.reset(seed=0)
    agent.bind(venv)
    with pytest.raises(ValueError, match="batch"):
        agent.predict(obs[:1])


def test_oracle_acts_with_the_running_legs_solution_and_hands_over() -> None:
    """Its action is solve_leg's feedback for (previous waypoint -> target) in the
    episode's own current (solved here independently), leg by leg."""
    env: Any = gym.make(ENV_ID, mission=TWO_LEGS, **STRONG)
    agent = HJBOracleAgent(**COARSE).bind(env)
    obs, _ = env.reset(seed=5)
    base = env.unwrapped
    config = HJBConfig.from_env_config(base.episode_config)
    current = base.current_function()
    legs = {
        k: solve_leg(config, TWO_LEGS[k - 1], TWO_LEGS[k], current, h=0.05, n_theta=32)
        for k in (1, 2)
    }
    seen = set()
    for _ in range(3000):
        a, _ = agent.predict(obs)
        ws = base.world_state()
        want = legs[ws.target].control_at(float(ws.x), float(ws.y), float(ws.heading))
        assert a[0] == pytest.approx(float(want), abs=1e-6)
        seen.add(ws.target)
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert info["reason"] == "reached" and seen == {1, 2} and agent.solves == 2


def test_outside_or_at_the_edge_of_its_box_the_oracle_steers_by_the_compensating_law() -> None:
    """Clamped queries would give the box edge's control (the solve's absorbing edge); there
    the oracle acts as the current-compensating law (an independent agent on the same
    env), inside as its leg's feedback, and counts the fallback steps."""
    env: Any = gym.make(ENV_ID, mission=TWO_LEGS, **STRONG)
    agent = HJBOracleAgent(**COARSE).bind(env)
    law = CurrentCompensatingAgent(k=3.0).bind(env)
    obs, _ = env.reset(seed=5)
    base = env.unwrapped
    leg = agent.leg(0)
    lo_x, hi_x, lo_y, hi_y = leg.xs[0], leg.xs[-1], leg.ys[0], leg.ys[-1]
    h = leg.h
    outside = [(lo_x - 0.7, 0.0), (hi_x + 0.3, hi_y + 0.2), (0.3, lo_y - 1.0),
               (lo_x + 0.5 * h, 0.1), (0.2, hi_y - 0.5 * h)]  # fmt: skip
    inside = [(0.3, 0.1), (lo_x + 1.5 * h, 0.0)]
    for heading in (-2.0, 0.4, 2.9):
        base._state.theta = heading
        for x, y in outside:
            base._state.x, base._state.y = x, y
            a, _ = agent.predict(obs)
            want, _ = law.predict(obs)
            assert a[0] == pytest.approx(float(want[0]), abs=1e-6), (x, y, heading)
        for x, y in inside:
            base._state.x, base._state.y = x, y
            a, _ = agent.predict(obs)
            assert a[0] == pytest.approx(float(leg.control_at(x, y, heading)), abs=1e-6)
    assert agent.fallback_steps == 3 * len(outside) and agent.steps == 3 * 7
    # The fallback differs from the clamped table somewhere (else the test had no power).
    base._state.x, base._state.y, base._state.theta = lo_x - 0.7, 0.0, 0.4
    a, _ = agent.predict(obs)
    assert abs(a[0] - leg.control_at(lo_x, 0.0, 0.4)) > 0.05


def test_oracle_is_deterministic_and_vector_equals_single(tmp_path: Path) -> None:
    seeds = [1, 2, 7]
    agent = HJBOracleAgent(h=0.05, n_theta=32, cache=True, cache_dir=tmp_path)
    runs = [_episode(agent, s, TWO_LEGS, **STRONG) for s in seeds]
    assert agent.solves == 6 and len(list(tmp_path.glob("leg-*.npz"))) == 6
    fresh = HJBOracleAgent(
        h=0.05, n_theta=32, cache=True, cache_dir=tmp_path
    )  # from the disk cache
    again = _episode(fresh, seeds[0], TWO_LEGS, **STRONG)
    np.testing.assert_array_equal(runs[0][0], again[0])
    vec = _vector_costs(fresh, seeds, TWO_LEGS, **STRONG)
    np.testing.assert_allclose(vec, [c for _, c, _ in runs], rtol=1e-9)
    # (Sub-envs that finish first autoreset into new episodes, whose legs get solved too.)


def test_oracle_beats_every_other_agent_paired_in_strong_gp_currents() -> None:
    """RMS current 0.8 v, 1-unit leg, 64 episodes on common noise (the env's noise and
    placement depend only on the seed, not on the actions): the oracle's mean cost is
    below the blind HJB feedback's, the heading law's and the compensating law's, each by
    more than 3 paired standard errors. The oracle runs in single envs (a vector env's
    early finishers would autoreset into episodes it would solve for nothing); the
    vector env gives the same episodes (test above)."""
    mission = np.array([[0.0, 0.0], [1.0, 0.0]])
    seeds = list(range(100, 164))
    oracle = HJBOracleAgent(**COARSE)
    costs = {
        "oracle": np.array([_episode(oracle, s, mission, **STRONG)[1] for s in seeds]),
        "blind": _vector_costs(
            HJBAgent.from_config(AUVConfig(), cache=False), seeds, mission, **STRONG
        ),
        "heading": _vector_costs(HeadingLawAgent(), seeds, mission, **STRONG),
        "compensating": _vector_costs(CurrentCompensatingAgent(), seeds, mission, **STRONG),
    }
    assert oracle.solves == len(seeds)
    for name in ("blind", "heading", "compensating"):
        d = costs["oracle"] - costs[name]
        se = d.std(ddof=1) / np.sqrt(d.size)
        assert d.mean() < -3 * se, (name, d.mean(), se)
