"""Adapter: the native Gymnasium vector env as a stable-baselines3 ``VecEnv``.

SB3 (2.x) rejects Gymnasium ``VectorEnv`` objects: it expects SAME_STEP resets (the
observation returned with ``done=True`` is already the next episode's first one) and the
final observation in ``infos[i]["terminal_observation"]``. The native
:class:`~auv_gym.envs.vector.AUVWaypointVectorEnv` autoresets on the NEXT step, so this
adapter resets finished sub-environments at once through ``reset(options={"reset_mask":
...})``, which continues each sub-environment's own generator exactly as an autoreset
would.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers AUVWaypoint-v0 for NativeVecEnv.make)
from auv_gym.validation import missing_extra

try:
    from stable_baselines3.common.vec_env.base_vec_env import (
        VecEnv,
        VecEnvIndices,
        VecEnvObs,
        VecEnvStepReturn,
    )
except ImportError as _exc:
    raise missing_extra("stable_baselines3", "learn", "baselines.sb3_vec", _exc) from _exc

_INFO_KEYS = ("reason", "waypoints_reached", "time", "delivered", "measurements")


class NativeVecEnv(VecEnv):
    """Wrap ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` for SB3."""

    def __init__(self, venv: Any) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    @classmethod
    def make(cls, num_envs: int, env_id: str = "AUVWaypoint-v0", **kwargs: Any) -> NativeVecEnv:
        venv = gym.make_vec(
            env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
        )
        return cls(venv)

    def reset(self) -> VecEnvObs:
        seeds = self._seeds
        seed: Any = None if all(s is None for s in seeds) else seeds
        options = self._options[0] if self._options and self._options[0] else None
        obs, _ = self.venv.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        if not dones.any():
            return obs, rewards.astype(np.float32), dones, [{} for _ in range(self.num_envs)]
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        idx = np.flatnonzero(dones)
        for i in idx:
            infos[i] = {k: info[k][i] for k in _INFO_KEYS if k in info}
            infos[i]["terminal_observation"] = obs[i].copy()
            # A failure_charge settles the return at -failure_cost: nothing to bootstrap.
            settled = "reward_failure" in info and info["reward_failure"][i] != 0.0
            infos[i]["TimeLimit.truncated"] = bool(
                truncated[i] and not terminated[i] and not settled
            )
        new_obs = self._reset_done(dones)
        obs = obs.copy()
        obs[idx] = new_obs[idx]
        return obs, rewards.astype(np.float32), dones, infos

    def _reset_done(self, dones: np.ndarray) -> np.ndarray:
        """Start new episodes in the finished sub-environments (``dones``, ``(n,)`` bool);
        their first observations (rows of the others are not used). A subclass may pass
        more reset options (e.g. missions from a pool: :mod:`baselines.training.oracle_shaping`)."""
        new_obs, _ = self.venv.reset(options={"reset_mask": dones})
        return np.asarray(new_obs)

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise NotImplementedError("NativeVecEnv shares one batched env; set attributes on .venv")

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kw: Any
    ) -> list[Any]:
        raise NotImplementedError("NativeVecEnv shares one batched env; call methods on .venv")

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
