"""The SB3 adapter over the native vector env behaves like SB3's DummyVecEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

import auv_gym  # noqa: F401
from baselines.sb3_vec import NativeVecEnv

KW = {"max_time": 2.0, "random_mission_waypoints": 2, "v_r": 0.5, "random_mission_min_step": 0.2,
      "dt": 0.02, "noise_chunk": 16}  # fmt: skip


def test_adapter_matches_dummy_vec_env_through_resets() -> None:
    n = 3
    native = NativeVecEnv.make(n, **KW)
    dummy = DummyVecEnv([lambda: gym.make("AUVWaypoint-v0", **KW) for _ in range(n)])
    native.seed(100)
    dummy.seed(100)
    o1, o2 = native.reset(), dummy.reset()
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


def test_ppo_learns_on_the_adapter_smoke() -> None:
    env = NativeVecEnv.make(4, **KW)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=256)
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 1) and np.all(np.abs(action) <= 1)
