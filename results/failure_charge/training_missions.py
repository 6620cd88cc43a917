"""How each model's episodes end on fresh random missions of its training distribution.

The evaluation env of ``patch_strong`` (3-point random missions, RMS current 0.8 v, the
default ``dt`` = 0.02, the paper's reward), 256 episodes from seeds 10_000 + i: the same
episodes (missions, placements, noise) for every model, deterministic actions.

    python results/failure_charge/training_missions.py MODEL.zip [MODEL.zip ...]
"""

from __future__ import annotations

import sys
from collections import Counter

import numpy as np
import torch
from stable_baselines3 import PPO

from auv_gym.envs.vector import AUVWaypointVectorEnv

KW = {"obs_mode": "patch", "current_model": "gradient", "current_strength": 0.8,
      "sigma": 0.05, "random_mission_waypoints": 3}  # fmt: skip
N, SEED = 256, 10_000


def endings(path: str) -> Counter[str]:
    """The reasons the N episodes ended (one episode per sub-environment)."""
    model = PPO.load(path, device="cpu")
    venv = AUVWaypointVectorEnv(num_envs=N, **KW)
    obs, _ = venv.reset(seed=SEED)
    ended = np.zeros(N, dtype=bool)
    reasons: Counter[str] = Counter()
    while not ended.all():
        action, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = venv.step(action)
        new = (term | trunc) & ~ended
        reasons.update(info["reason"][new].tolist())
        ended |= new
    return reasons


if __name__ == "__main__":
    torch.set_num_threads(1)
    for p in sys.argv[1:]:
        c = endings(p)
        print(f"{p}: reached {c['reached']}, time_limit {c['time_limit']}, lost {c['lost']} of {N}")
