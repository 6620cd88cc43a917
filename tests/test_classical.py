"""Classical guidance laws (baselines.classical): the laws themselves, determinism,
vector vs single, and paired Monte Carlo against each other."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.dynamics import wrap_angle
from auv_gym.hjb import HJBConfig
from auv_gym.hjb.world.rollout import leg_noise, paired_difference, rollout_leg
from baselines.classical import CurrentCompensatingAgent, HeadingLawAgent, compensating_heading

ENV_ID = "AUVWaypoint-v0"
MISSION = np.array([[0.0, 0.0], [0.8, 0.3], [1.4, -0.2]])
V = 0.15


def _episode(agent, seed: int, **kw):
    env: Any = gym.make(ENV_ID, mission=MISSION, **kw)
    agent.bind(env)
    obs, _ = env.reset(seed=seed)
    actions, cost = [], 0.0
    while True:
        a, _ = agent.predict(obs)
        actions.append(a)
        obs, r, term, trunc, _ = env.step(a)
        cost -= float(r)
        if term or trunc:
            return np.array(actions), cost


def _vector_first_episodes(agent, seeds: list[int], **kw):
    venv: Any = gym.make_vec(
        ENV_ID, num_envs=len(seeds), vectorization_mode="vector_entry_point", mission=MISSION, **kw
    )
    agent.bind(venv)
    obs, _ = venv.reset(seed=seeds)
    cost = np.zeros(len(seeds))
    done = np.zeros(len(seeds), dtype=bool)
    while not done.all():
        a, _ = agent.predict(obs)
        assert a.shape == (len(seeds), 1) and a.dtype == np.float32
        obs, r, term, trunc, _ = venv.step(a)
        cost[~done] -= r[~done]
        done |= term | trunc
    return cost


# -- the laws -------------------------------------------------------------------------------
@pytest.mark.parametrize("obs_mode", ["paper", "extended"])
def test_heading_law_is_clip_k_phi_on_the_observation(obs_mode: str) -> None:
    env: Any = gym.make(ENV_ID, obs_mode=obs_mode)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    batch = np.repeat(obs[None], 50, axis=0)
    batch[:, 1] = rng.uniform(-np.pi, np.pi, 50)
    agent = HeadingLawAgent(k=2.0)
    a, state = agent.predict(batch)
    assert a.shape == (50, 1) and a.dtype == np.float32 and state is None
    np.testing.assert_allclose(a[:, 0], np.clip(2.0 * batch[:, 1], -1, 1), rtol=1e-6)
    single, _ = agent.predict(obs)
    assert single.shape == (1,) and single[0] == pytest.approx(
        np.clip(2.0 * obs[1], -1, 1), rel=1e-6
    )
    with pytest.raises(ValueError, match="k must be"):
        HeadingLawAgent(k=0.0)


def test_compensating_heading_makes_the_ground_velocity_point_at_the_target() -> None:
    rng = np.random.default_rng(1)
    n = 5000
    dx, dy = rng.normal(size=(2, n))
    speed = rng.uniform(0, 0.99 * V, n)
    ang = rng.uniform(-np.pi, np.pi, n)
    cx, cy = speed * np.cos(ang), speed * np.sin(ang)
    th = compensating_heading(dx, dy, cx, cy, V)
    gx, gy = V * np.cos(th) + cx, V * np.sin(th) + cy
    along = (gx * dx + gy * dy) / np.hypot(dx, dy)
    cross = (gx * dy - gy * dx) / np.hypot(dx, dy)
    fell_back = np.abs(wrap_angle(th - np.arctan2(dy, dx))) < 1e-12
    ok = ~fell_back | (np.hypot(cx, cy) < 1e-12)
    assert np.all(np.abs(cross[ok]) < 1e-12) and np.all(along[ok] > 0)
    # Fallback exactly where no heading makes progress along the line of sight.
    e = np.stack([dx, dy]) / np.hypot(dx, dy)
    c_n = -e[1] * cx + e[0] * cy
    c_e = e[0] * cx + e[1] * cy
    feasible = (np.abs(c_n) < V) & (V * np.sqrt(np.maximum(1 - (c_n / V) ** 2, 0)) + c_e > 0)
    assert np.array_equal(feasible, ~fell_back | (np.abs(c_n) < 1e-15))
    np.testing.assert_allclose(compensating_heading(dx, dy, 0 * dx, 0 * dy, V), np.arctan2(dy, dx))


def test_a_cross_current_beyond_v_is_compensated_fully_drifting_the_least() -> None:
    """Cross-track current |c_n| >= v: the heading minimises the cross-track drift, whose
    least value is |c_n| - v in closed form; brute force over 20 000 headings agrees, and
    pointing at the target (the old fallback) drifts by |c_n| more."""
    rng = np.random.default_rng(5)
    n = 400
    psi = rng.uniform(-np.pi, np.pi, n)
    dist = rng.uniform(0.1, 2.0, n)
    dx, dy = dist * np.cos(psi), dist * np.sin(psi)
    c_n = rng.choice([-1.0, 1.0], n) * rng.uniform(1.0, 3.0, n) * V
    c_e = rng.uniform(-2.0, 2.0, n) * V
    cx, cy = c_e * np.cos(psi) - c_n * np.sin(psi), c_e * np.sin(psi) + c_n * np.cos(psi)
    th = compensating_heading(dx, dy, cx, cy, V)
    drift = c_n + V * np.sin(th - psi)  # cross-track ground speed
    np.testing.assert_allclose(np.abs(drift), np.abs(c_n) - V, atol=1e-12)
    grid = np.linspace(-np.pi, np.pi, 20_001)
    brute = np.min(np.abs(c_n[:, None] + V * np.sin(grid[None, :] - psi[:, None])), axis=1)
    assert np.all(np.abs(drift) <= brute + 1e-12)
    np.testing.assert_allclose(np.abs(wrap_angle(th - psi)), np.pi / 2, atol=1e-12)
    assert np.all(np.abs(c_n) - np.abs(drift) >= V - 1e-12)  # vs pointing at the target
    # On the boundary |c_n| = v the drift is cancelled exactly.
    edge = compensating_heading(np.array([1.0]), np.array([0.0]), np.array([0.0]),
                                np.array([V]), V)  # fmt: skip
    assert abs(V + V * np.sin(edge[0])) < 1e-15


def test_compensating_law_beats_the_heading_law_in_a_strong_cross_current() -> None:
    """Uniform cross current 0.6 v on a 1.5-unit leg, paired on common noise."""
    cfg = HJBConfig()

    def current(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros_like(x), np.full_like(y, 0.6 * V)

    target = (1.5, 0.0)

    def compensating(x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        cx, cy = current(x, y)
        des = compensating_heading(target[0] - x, target[1] - y, cx, cy, V)
        return np.clip(3.0 * wrap_angle(des - th), -1, 1)

    noise = leg_noise(np.random.default_rng(2), 400, 40.0, 0.02)
    a = rollout_leg(compensating, cfg, (0.0, 0.0), target, 0.0, noise, current=current)
    b = rollout_leg(
        lambda r, phi: 3.0 * phi,
        cfg,
        (0.0, 0.0),
        target,
        0.0,
        noise,
        current=current,
        relative=True,
    )
    gap = paired_difference(a.cost, b.cost)
    assert gap.mean < -3 * gap.standard_error and gap.relative < -0.03, gap


# -- agents on the env ------------------------------------------------------------------------
def test_compensating_agent_needs_bind_and_a_matching_batch() -> None:
    agent = CurrentCompensatingAgent()
    with pytest.raises(RuntimeError, match="bind"):
        agent.predict(np.zeros(2, dtype=np.float32))
    venv: Any = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=0)
    agent.bind(venv)
    with pytest.raises(ValueError, match="batch"):
        agent.predict(obs[:2])
    with pytest.raises(TypeError, match="world_state"):
        agent.bind(object())


def test_compensating_agent_without_current_is_the_line_of_sight_law() -> None:
    env: Any = gym.make(ENV_ID, mission=MISSION)
    agent = CurrentCompensatingAgent(k=3.0).bind(env)
    obs, _ = env.reset(seed=4)
    for _ in range(30):
        a, _ = agent.predict(obs)
        assert a[0] == pytest.approx(np.clip(3.0 * obs[1], -1, 1), abs=1e-5)
        obs, *_ = env.step(a)


@pytest.mark.parametrize("current_model", ["gradient", "stream"])
def test_agents_are_deterministic_and_vector_equals_single(current_model: str) -> None:
    kw: dict[str, Any] = {
        "current_model": current_model,
        "current_strength": 0.8,
        "current_grid_size": 128,
    }
    seeds = [3, 11, 12]
    for agent in (HeadingLawAgent(), CurrentCompensatingAgent()):
        runs = [_episode(agent, s, **kw) for s in seeds]
        again = _episode(agent, seeds[0], **kw)
        np.testing.assert_array_equal(runs[0][0], again[0])
        vec = _vector_first_episodes(agent, seeds, **kw)
        np.testing.assert_allclose(vec, [c for _, c in runs], rtol=1e-9)


def test_compensating_agent_uses_the_episode_current() -> None:
    """Its action is the law evaluated with the env's own current at the vehicle."""
    env: Any = gym.make(
        ENV_ID,
        mission=MISSION,
        current_model="gradient",
        current_strength=0.8,
        current_grid_size=128,
    )
    agent = CurrentCompensatingAgent(k=3.0).bind(env)
    obs, _ = env.reset(seed=9)
    base = env.unwrapped
    for _ in range(40):
        a, _ = agent.predict(obs)
        ws = base.world_state()
        cx, cy = base.current_function()(np.array([float(ws.x)]), np.array([float(ws.y)]))
        tx, ty = base.waypoints[ws.target]
        des = compensating_heading(
            np.array([tx - float(ws.x)]), np.array([ty - float(ws.y)]), cx, cy, V
        )
        assert a[0] == pytest.approx(
            np.clip(3.0 * wrap_angle(des[0] - float(ws.heading)), -1, 1), abs=1e-6
        )
        obs, *_ = env.step(a)


def test_the_reference_agents_are_re_exported_lazily_from_baselines() -> None:
    """``import baselines`` loads neither numpy nor the agents' modules; the names resolve
    to the defining modules' classes on first use."""
    import subprocess
    import sys

    code = (
        "import sys, baselines\n"
        "assert not {'numpy', 'baselines.oracle', 'baselines.classical'} & set(sys.modules)\n"
        "from baselines import CurrentCompensatingAgent, HJBOracleAgent, HeadingLawAgent\n"
        "import baselines.classical as c, baselines.oracle as o\n"
        "assert HJBOracleAgent is o.HJBOracleAgent and HeadingLawAgent is c.HeadingLawAgent\n"
        "assert CurrentCompensatingAgent is c.CurrentCompensatingAgent\n"
        "try:\n    baselines.NoSuchAgent\nexcept AttributeError:\n    pass\n"
        "else:\n    raise SystemExit('no AttributeError')\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
