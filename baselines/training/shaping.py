"""Training-only reward shaping for ``AUVInformative-v0`` (never used to score).

:class:`DistanceShaping` adds the potential-based term ``F = gamma Phi(s') - Phi(s)`` with
``Phi(s) = -w r(s)`` (``r`` = observation entry 0, the distance to the end) and
``Phi = 0`` at a terminal state (Ng, Harada & Russell 1999): the shaped and the unshaped
discounted problems have the same optimal policies, and the shaping gives the sparse
"deliver or lose everything" return of the env a dense homing signal. The wrapped env's
own reward, observation and termination are unchanged; the evaluation env is never
shaped.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


class DistanceShaping(VecEnvWrapper):
    """``reward + gamma Phi(s') - Phi(s)``, ``Phi = -distance_weight * obs[:, 0]``
    (``Phi(terminal) = 0``); a flat ``Box`` observation only."""

    def __init__(self, venv: Any, distance_weight: float, gamma: float) -> None:
        super().__init__(venv)
        if len(venv.observation_space.shape or ()) != 1:
            raise ValueError("DistanceShaping needs the flat Box observation (obs_type='flat')")
        self.weight = float(distance_weight)
        self.gamma = float(gamma)
        self._phi = np.zeros(venv.num_envs)

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._phi = -self.weight * np.asarray(obs)[:, 0].astype(np.float64)
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        phi_next = -self.weight * np.asarray(obs)[:, 0].astype(np.float64)
        # A finished sub-env's obs is already the next episode's first; its target is 0.
        target = np.where(dones, 0.0, self.gamma * phi_next)
        shaped = rewards + (target - self._phi).astype(np.float32)
        self._phi = phi_next
        return obs, shaped, dones, infos
