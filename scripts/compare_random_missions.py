"""Paired PPO - HJB cost on random missions drawn like the training env's (CRN).

    python scripts/compare_random_missions.py baselines/models/ppo_paper.zip --waypoints 2 --episodes 1024
    python scripts/compare_random_missions.py baselines/models/ppo_extended.zip --obs-mode extended \
        --current gradient --waypoints 3 --episodes 256

Each episode is one random mission (the env's ``draw_random_mission``: ``waypoints`` points,
steps ``U[0.3, V_R)`` in random directions) with its own seed; both agents run it with the
same seed (same heading, current placement and noise), at the env's default ``dt`` unless
``--dt`` is given. The work is :func:`baselines.evaluation.run_batch`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from stable_baselines3 import PPO

from auv_gym.config import AUVConfig
from auv_gym.envs.common import draw_random_mission
from baselines.evaluation import mean_ci, run_batch
from baselines.hjb_agent import HJBAgent


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model", help="PPO .zip")
    p.add_argument("--obs-mode", default="paper", help="paper or extended (the model's)")
    p.add_argument("--current", default="none", help="none, gradient or stream")
    p.add_argument("--sigma", type=float, default=0.05, help="noise intensity")
    p.add_argument("--waypoints", type=int, default=2, help="points per mission, start included")
    p.add_argument("--episodes", type=int, default=512, help="missions (one episode each)")
    p.add_argument("--seed", type=int, default=123, help="seed of the missions and episodes")
    p.add_argument("--dt", type=float, default=None, help="control step (default: the env's)")
    a = p.parse_args()
    torch.set_num_threads(1)
    kw = {"dt": a.dt} if a.dt is not None else {}
    cfg = AUVConfig(random_mission_waypoints=a.waypoints, obs_mode=a.obs_mode,
                    current_model=a.current, sigma=a.sigma, **kw)  # fmt: skip
    rng = np.random.default_rng(a.seed)
    missions = [draw_random_mission(rng, cfg) for _ in range(a.episodes)]
    seeds = [int(s) for s in rng.integers(0, 2**31, a.episodes)]
    costs = {}
    for name, agent in (
        ("HJB", HJBAgent.from_config(cfg)),
        ("PPO", PPO.load(a.model, device="cpu")),
    ):
        t0 = time.perf_counter()
        out = run_batch(agent, cfg, missions, seeds).metrics
        costs[name] = out.cost
        c = mean_ci(costs[name])
        print(f"{name}: mean cost {c.mean:.4f} ± {c.half_width:.4f} (95 %), lost "
              f"{int(out.lost.sum())}, truncated {int(out.truncated.sum())}, "
              f"{time.perf_counter() - t0:.1f} s")  # fmt: skip
    d = mean_ci(costs["PPO"] - costs["HJB"])
    ref = float(np.mean(costs["HJB"]))
    print(f"dt = {cfg.dt}: PPO - HJB = {d.mean:+.4f} ± {d.half_width:.4f} "
          f"({100 * d.mean / ref:+.2f} % ± {100 * d.half_width / ref:.2f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
