"""HJBAgent (baselines.hjb_agent): the predict protocol, constructors, and a Monte Carlo
check in AUVWaypoint-v0 that the agent achieves the cost V(r0, phi0) the solver predicts."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig, HJBSolution, solve_hjb
from auv_gym.hjb.relative.cache import cache_path
from baselines.hjb_agent import HJBAgent

ENV_ID = "AUVWaypoint-v0"
SMALL = HJBConfig(n_r=20, n_phi=16, n_controls=21)


@pytest.fixture(scope="module")
def small_agent() -> HJBAgent:
    return HJBAgent(solve_hjb(SMALL))


@pytest.fixture(scope="module")
def default_agent(tmp_path_factory: pytest.TempPathFactory) -> HJBAgent:
    cache = tmp_path_factory.mktemp("cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("AUV_GYM_CACHE", str(cache))
    try:
        return HJBAgent.from_config(AUVConfig(), cache=True)
    finally:
        mp.undo()


def test_predict_single_and_batched_observations(small_agent: HJBAgent) -> None:
    sol = small_agent.solution
    rng = np.random.default_rng(0)
    obs = np.stack([rng.uniform(0.0, 4.0, 64), rng.uniform(-np.pi, np.pi, 64)], axis=1)
    obs = obs.astype(np.float32)
    action, state = small_agent.predict(obs)
    assert action.shape == (64, 1) and action.dtype == np.float32 and state is None
    assert np.all(np.abs(action) <= 1.0)
    expected = sol.control_at(obs[:, 0].astype(np.float64), obs[:, 1].astype(np.float64))
    np.testing.assert_allclose(action[:, 0], expected, atol=1e-6)
    one, st = small_agent.predict(obs[5], state="s", episode_start=np.array([True]))
    assert one.shape == (1,) and one.dtype == np.float32 and st == "s"
    assert one[0] == action[5, 0]
    # The extended observation starts with (r, phi) too.
    ext = np.concatenate([obs, rng.normal(size=(64, 9)).astype(np.float32)], axis=1)
    np.testing.assert_array_equal(small_agent.predict(ext, deterministic=False)[0], action)


def test_predict_rejects_malformed_observations(small_agent: HJBAgent) -> None:
    for bad in (np.zeros(1), np.zeros((2, 3, 2)), np.zeros((4, 1))):
        with pytest.raises(ValueError, match="observation"):
            small_agent.predict(bad)
    with pytest.raises(ValueError, match="finite"):
        small_agent.predict(np.array([np.nan, 0.0]))


def test_agent_turns_toward_the_target(small_agent: HJBAgent) -> None:
    """Target to the left (phi > 0) means turn left: u > 0 reduces phi (eq. 15)."""
    action, _ = small_agent.predict(np.array([[1.5, 1.0], [1.5, -1.0], [1.5, 0.0]]))
    assert action[0, 0] > 0.5 and action[1, 0] < -0.5 and action[2, 0] == 0.0


def test_constructors_from_configs_and_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path / "cache"))
    env_cfg = AUVConfig(sigma=0.25, delta=0.15)
    agent = HJBAgent.from_config(env_cfg, cache=True, n_r=20, n_phi=16)
    assert agent.config == HJBConfig.from_env_config(env_cfg, n_r=20, n_phi=16)
    assert list((tmp_path / "cache" / "hjb").glob("*.npz"))
    agent.save(tmp_path / "agent.npz")
    loaded = HJBAgent.load(tmp_path / "agent.npz")
    np.testing.assert_array_equal(loaded.solution.control, agent.solution.control)
    with pytest.raises(ValueError, match="another config"):
        HJBAgent.load(tmp_path / "agent.npz", config=HJBConfig())
    again = HJBAgent.from_config(SMALL, cache=False)
    assert isinstance(again.solution, HJBSolution) and again.config == SMALL
    with pytest.raises(TypeError):
        HJBAgent.from_config({"sigma": 0.1})  # type: ignore[arg-type]


def test_an_agent_over_a_damaged_cache_file_re_solves_and_never_outputs_nan(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("AUV_GYM_CACHE", str(tmp_path))
    reference = solve_hjb(SMALL)
    path = cache_path(SMALL)
    reference.save(path)
    with np.load(path, allow_pickle=False) as npz:
        data = {k: npz[k] for k in npz.files}
    data["control"][5, 3] = np.nan  # a NaN table that passes the checksum
    body = {k: v for k, v in data.items() if k != "checksum"}
    data["checksum"] = np.array(HJBSolution._checksum(body))
    np.savez(path, **data)
    with pytest.raises(ValueError, match="control must lie in"):
        HJBAgent.load(path)
    agent = HJBAgent.from_config(SMALL, cache=True)
    assert "re-solving" in capsys.readouterr().err
    r, phi = np.meshgrid(np.linspace(0.0, 4.0, 41), np.linspace(-np.pi, np.pi, 33))
    action, _ = agent.predict(np.stack([r.ravel(), phi.ravel()], axis=1))
    assert np.all(np.isfinite(action))
    np.testing.assert_array_equal(agent.solution.control, reference.control)


def _vector_rollout(
    agent: HJBAgent, r0: float, phi0: float, n: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """First-episode cost (= -return) and end reason of ``n`` sub-environments."""
    env = gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        current_model="none",
        mission=np.array([[0.0, 0.0], [r0, 0.0]]),
    )
    obs, _ = env.reset(seed=seed, options={"heading": -phi0})
    assert np.allclose(obs[:, 0], r0) and np.allclose(np.abs(obs[:, 1]), abs(phi0), atol=1e-6)
    cost = np.zeros(n)
    done = np.zeros(n, dtype=bool)
    reached = np.zeros(n, dtype=bool)
    while not done.all():
        action, _ = agent.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        live = ~done
        cost[live] -= reward[live]
        ended = live & (terminated | truncated)
        reached[ended] = info["reason"][ended] == "reached"
        done |= ended
    env.close()
    return cost, reached


@pytest.mark.parametrize("phi0", [0.0, math.pi / 2, -math.pi / 2, math.pi])
def test_monte_carlo_cost_in_the_env_matches_the_value_function(
    default_agent: HJBAgent, phi0: float
) -> None:
    """Mean cost within 3 standard errors + 2 % of V(r0, phi0) at the env's default dt."""
    r0 = 1.5
    cost, reached = _vector_rollout(default_agent, r0, phi0, n=400, seed=1000)
    v = float(default_agent.solution.value_at(r0, phi0))
    se = cost.std(ddof=1) / math.sqrt(cost.size)
    assert reached.all()
    assert abs(cost.mean() - v) <= 3 * se + 0.02 * v, (cost.mean(), se, v)


@pytest.mark.parametrize("phi0", [math.pi / 2, math.pi])
def test_chain_predicts_the_paired_cost_of_a_slower_feedback_in_the_env(
    default_agent: HJBAgent, phi0: float
) -> None:
    """A sharper check than the 2 % one: on the same noise (common seeds), a feedback that
    turns slowly (u = clip(phi / 2)) costs more than the HJB feedback, by the amount the
    chain's policy evaluation predicts (W - V at (r0, phi0))."""
    sol = default_agent.solution
    table = np.clip(0.5 * sol.phi[None, :] + 0.0 * sol.r[:, None], -1.0, 1.0)
    slow = HJBAgent(HJBSolution.from_tables(sol.config, sol.feedback_cost(table), table))
    r0 = 1.5
    base, _ = _vector_rollout(default_agent, r0, phi0, n=800, seed=2000)
    other, _ = _vector_rollout(slow, r0, phi0, n=800, seed=2000)
    diff = other - base
    se = diff.std(ddof=1) / math.sqrt(diff.size)
    predicted = float(slow.solution.value_at(r0, phi0) - sol.value_at(r0, phi0))
    assert predicted > 0.05
    assert diff.mean() > 3 * se
    assert abs(diff.mean() - predicted) <= 3 * se + 0.1 * predicted, (diff.mean(), se, predicted)
