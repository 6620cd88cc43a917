"""The waypoint envs keep their episode in one typed record (``auv_gym.envs.state``):
reset and step rebind no other attribute, the record pickles with the env, and a pickled
vector env steps exactly like the original."""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the env)
from auv_gym.envs.state import Episode, VectorEpisodes

GP: dict[str, Any] = {
    "current_model": "gradient",
    "current_grid_size": 64,
    "current_bank_size": 3,
    "sigma": 0.05,
}
N = 6


def _vec(**kwargs: Any) -> Any:
    return gym.make_vec(
        "AUVWaypoint-v0", num_envs=N, vectorization_mode="vector_entry_point", **kwargs
    )


def _bindings(env: Any) -> dict[str, int]:
    return {k: id(v) for k, v in vars(env).items()}


def test_reset_and_step_rebind_only_the_state_record() -> None:
    """The old envs rebound ``_x``, ``_k``, ``_reason``, ... on every step (31 and 39
    loose attributes); now only ``_state`` (and the env's seeded generator) change."""
    single = gym.make("AUVWaypoint-v0", **GP).unwrapped
    vector = _vec(**GP)
    for env, shape, record in ((single, (1,), Episode), (vector, (N, 1), VectorEpisodes)):
        env.reset(seed=1)
        assert isinstance(env._state, record)
        before = _bindings(env)
        env.reset(seed=2)
        changed = {k for k, v in _bindings(env).items() if before.get(k) != v}
        assert changed <= {"_state", "_np_random", "_np_random_seed"}
        before = _bindings(env)
        for _ in range(60):
            out = env.step(np.full(shape, 0.3, dtype=np.float32))
            if np.any(out[2]) or np.any(out[3]):
                break
        assert _bindings(env) == before


def test_a_pickled_vector_env_steps_like_the_original_and_is_a_copy() -> None:
    env = _vec(obs_mode="extended", **GP)
    env.reset(seed=3)
    actions = np.random.default_rng(0).uniform(-1, 1, (80, N, 1)).astype(np.float32)
    for a in actions[:5]:
        env.step(a)
    twin = pickle.loads(pickle.dumps(env))
    assert twin._state.x is not env._state.x
    for a in actions[5:]:  # long enough for autoresets and fresh noise chunks
        out, out2 = env.step(a), twin.step(a)
        for x, y in zip(out[:4], out2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        assert list(out[4]["reason"]) == list(out2[4]["reason"])
    assert env._state.steps.sum() > 0 and not np.shares_memory(env._state.x, twin._state.x)
