"""A learned ``AUVInformative-v0`` policy with a fixed docking law near the end (issue 19).

The learned PPO agents home to water ends but never enter a coastal dock: they orbit
0.35-0.5 from it (results/informative/learned_dock/README.md). :class:`DockingPolicy` keeps
the learned action everywhere except within ``radius`` of the end, where it steers at the
end by the pursuit law ``u = clip(gain * phi, -1, 1)`` on the observation's bearing
``phi`` (entry 1; the heading law MODEL.md section 6 names). It is a plain callable on a
batch of flat observations, so ``auv_gym.benchmark.evaluate`` scores it as it is; it is
*not* an end-to-end learned agent.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class DockingPolicy:
    """``policy``'s deterministic action, or the pursuit law where ``obs[:, 0] < radius``."""

    def __init__(self, policy: Any, radius: float = 0.5, gain: float = 3.0) -> None:
        for name, val in (("radius", radius), ("gain", gain)):
            if not (isinstance(val, (int, float)) and 0.0 < val <= 1e3):
                raise ValueError(f"{name} must be a number in (0, 1e3]; got {val!r}")
        if not hasattr(policy, "predict"):
            raise TypeError(f"policy must be an SB3 model (with predict); got {policy!r}")
        self.policy, self.radius, self.gain = policy, float(radius), float(gain)

    def __call__(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        u = np.asarray(self.policy.predict(obs, deterministic=True)[0], dtype=np.float32)
        u = u.reshape(len(obs), -1)[:, :1].copy()
        near = obs[:, 0] < self.radius
        u[near, 0] = np.clip(self.gain * obs[near, 1], -1.0, 1.0)
        return u
