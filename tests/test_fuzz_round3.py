"""Held-out inputs of issue 16's classes found by a third fuzz round (each failed before
its fix): every registered env id pickles and deep-copies and the copy steps like the
original; render before reset is clear for every env."""

from __future__ import annotations

import copy
import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the env ids)
from auv_gym.fields import UncertaintyField

IDS = sorted(k for k in gym.registry if k.startswith("AUV"))


def _flat(obs: Any) -> list[np.ndarray]:
    if isinstance(obs, dict):
        return [np.asarray(obs[k]) for k in sorted(obs)]
    return [np.asarray(obs)]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("clone", ["pickle", "deepcopy"])
def test_every_env_id_clones_and_the_clone_steps_like_the_original(env_id: str, clone: str) -> None:
    """AUVInformative-v0 and its tiers held closures (the field lookups): pickle raised
    AttributeError "Can't pickle local object 'vector_lookup.<locals>.lookup'"."""
    env = gym.make(env_id)
    env.reset(seed=5)
    twin = pickle.loads(pickle.dumps(env)) if clone == "pickle" else copy.deepcopy(env)
    actions = np.random.default_rng(1).uniform(-1, 1, (25, *env.action_space.shape))
    for a in actions.astype(env.action_space.dtype):
        out, out2 = env.step(a), twin.step(a)
        for x, y in zip(_flat(out[0]), _flat(out2[0]), strict=True):
            np.testing.assert_array_equal(x, y)
        assert out[1:4] == out2[1:4]
        if out[2] or out[3]:
            break


def test_a_field_pickles_and_answers_like_the_original() -> None:
    field = UncertaintyField.default()
    twin = pickle.loads(pickle.dumps(field))
    pts = np.random.default_rng(2).uniform(-1, 7, (200, 2))
    np.testing.assert_array_equal(twin(pts), field(pts))
    np.testing.assert_array_equal(twin.land_at(pts), field.land_at(pts))
    assert not twin.values.flags.writeable


@pytest.mark.parametrize("env_id", IDS)
def test_render_before_reset_is_clear_for_every_env(env_id: str) -> None:
    """The unwrapped AUVInformative env raised a bare NotImplementedError (no message)."""
    env = gym.make(env_id).unwrapped
    assert env.render() is None  # render_mode None: nothing to draw, before reset too
