"""SB3's ``predict`` without its per-call overhead, for batched evaluation.

``BaseModel.predict`` switches every submodule to eval mode, copies and checks the
observation on every call; on the suite's vector env (a few hundred observations a step)
that is about half of a small MLP policy's time. :class:`FastPredictor` does the eval
switch once and the shape check once per shape, then runs the same ``policy._predict``
under ``torch.no_grad`` and the same clipping (or unsquashing) of the actions: its actions
are SB3's, bit for bit (a test compares them). A deterministic PPO / A2C policy (a diagonal
Gaussian) skips building the distribution: its mode is the mean, ``action_net`` of the
actor's latent, which is what SB3 returns.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class FastPredictor:
    """``predict`` of a loaded SB3 model (``model.policy`` on a Box action space)."""

    def __init__(self, model: Any) -> None:
        import torch

        self._torch = torch
        self.model = model
        self.policy = model.policy
        self.policy.set_training_mode(False)
        self.observation_space = model.observation_space
        space = self.policy.action_space
        self._shape = tuple(space.shape)
        self._low, self._high = space.low, space.high
        self._squash = bool(self.policy.squash_output)
        self._checked: set[tuple[int, ...]] = set()
        self._mean = _gaussian_mean(self.policy)

    def _check(self, obs: np.ndarray) -> None:
        want = tuple(self.observation_space.shape)
        if obs.ndim != len(want) + 1 or tuple(obs.shape[1:]) != want:
            raise ValueError(
                f"observation must be a batch of shape (n, {', '.join(map(str, want))}) for "
                f"this model; got {obs.shape}"
            )
        self._checked.add(obs.shape)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        obs = np.asarray(observation)
        if obs.shape not in self._checked:
            self._check(obs)
        with self._torch.no_grad():
            tensor = self._torch.as_tensor(obs)
            if deterministic and self._mean is not None:
                actions = self._mean(tensor)
            else:
                actions = self.policy._predict(tensor, deterministic=deterministic)
        out = actions.cpu().numpy().reshape((-1, *self._shape))
        if self._squash:
            return self.policy.unscale_action(out), state
        return np.clip(out, self._low, self._high), state

    def set_random_seed(self, seed: int | None = None) -> None:
        """The model's own seeding (a stochastic policy's action noise)."""
        self.model.set_random_seed(seed)

    def __repr__(self) -> str:
        return f"FastPredictor({type(self.model).__name__})"


def _gaussian_mean(policy: Any) -> Any:
    """The mean of an ``ActorCriticPolicy``'s diagonal Gaussian as a function of the
    observation tensor (SB3's deterministic action before clipping), else ``None``."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    if not isinstance(policy, ActorCriticPolicy) or type(policy.action_dist) is not (
        DiagGaussianDistribution
    ):
        return None

    def mean(obs: Any) -> Any:
        features: Any = policy.extract_features(obs, policy.pi_features_extractor)
        return policy.action_net(policy.mlp_extractor.forward_actor(features))

    return mean
