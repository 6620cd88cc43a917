"""The SB3 adapter over the native vector env behaves like SB3's DummyVecEnv."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

import auv_gym  # noqa: F401
from baselines.sb3_vec import NativeVecEnv

KW: dict[str, Any] = {"max_time": 2.0, "random_mission_waypoints": 2, "v_r": 0.5, "random_mission_min_step": 0.2,
      "dt": 0.02, "noise_chunk": 16}  # fmt: skip


def test_adapter_matches_dummy_vec_env_through_resets() -> None:
    n = 3
    native = NativeVecEnv.make(n, **KW)
    dummy = DummyVecEnv([lambda: gym.make("AUVWaypoint-v0", **KW) for _ in range(n)])
    native.seed(100)
    dummy.seed(100)
    o1: Any = native.reset()
    o2: Any = dummy.reset()
    np.testing.assert_allclose(o1, o2, atol=2e-6)
    rng = np.random.default_rng(0)
    n_done = 0
    for _ in range(400):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        o1, r1, d1, i1 = native.step(a)
        o2, r2, d2, i2 = dummy.step(a)
        np.testing.assert_array_equal(d1, d2)
        np.testing.assert_allclose(o1, o2, atol=2e-6)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        for j in np.flatnonzero(d1):
            n_done += 1
            np.testing.assert_allclose(
                i1[j]["terminal_observation"], i2[j]["terminal_observation"], atol=2e-6
            )
            assert i1[j]["TimeLimit.truncated"] == i2[j]["TimeLimit.truncated"]
    assert n_done >= 5


#: A small problem PPO can learn in seconds: single short legs, coarse step, no currents.
#: Going straight (the untrained deterministic policy's u ~ 0) rarely reaches the target
#: before the time limit; turning towards it (sign(u) = sign(phi)) always does.
LEARN_KW: dict[str, Any] = {"obs_mode": "paper", "current_model": "none", "sigma": 0.05, "dt": 0.1,
            "random_mission_waypoints": 2, "v_r": 0.6, "random_mission_min_step": 0.3,
            "max_time": 6.0}  # fmt: skip


def _episode_returns(model: PPO, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Undiscounted return and success of the first episode of each of ``n`` sub-envs
    (deterministic policy; the same ``seed`` gives the same missions, headings and noise)."""
    env = NativeVecEnv.make(n, **LEARN_KW)
    env.seed(seed)
    obs: Any = env.reset()
    ret, reached, done = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    while not done.all():
        action, _ = model.predict(obs, deterministic=True)
        assert action.shape == (n, 1) and np.all(np.abs(action) <= 1)
        obs, r, d, infos = env.step(action)
        ret += np.where(done, 0.0, r)
        for i in np.flatnonzero(d & ~done):
            reached[i] = infos[i]["reason"] == "reached"
        done |= d
    env.close()
    return ret, reached


def test_ppo_learns_on_the_adapter() -> None:
    """8192 steps of PPO on the adapter raise the mean return on 64 fixed evaluation
    episodes far beyond the untrained policy's on the same episodes (paired difference,
    > 5 standard errors), and it reaches nearly every target."""
    import torch

    torch.set_num_threads(1)
    env = NativeVecEnv.make(8, **LEARN_KW)
    env.seed(0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=128, n_epochs=4, learning_rate=1e-3,
                gamma=0.99, seed=0, device="cpu", policy_kwargs={"net_arch": [32, 32]})  # fmt: skip
    before, reached_before = _episode_returns(model, 64, seed=123)
    model.learn(total_timesteps=8192)
    after, reached_after = _episode_returns(model, 64, seed=123)
    diff = after - before
    se = diff.std(ddof=1) / np.sqrt(len(diff))
    assert diff.mean() > 5 * se and diff.mean() > 1.0, (before.mean(), after.mean(), se)
    assert reached_before.mean() < 0.3 and reached_after.mean() >= 0.9
