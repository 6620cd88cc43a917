"""Disagreement on held-out placements: a run's saved learners (e.g. ``rounds8``) fly fresh
missions with fresh current placements (5 per tier, never trained on, disjoint from the
suite's), labelled by the same oracle (h = 0.05); compared with the same learners' last,
measuring collection on the training missions (its ``history``, last round).

    nice -n 19 python results/dagger/heldout.py rounds8 0 1   # -> heldout_rounds8.json
"""

import sys
import time
from pathlib import Path

import numpy as np
import torch
from baselines.imitation.pool import derived_seeds, draw_pool

from auv_gym.io import write_json_atomic
from baselines.imitation.dagger import DaggerConfig, collect, make_expert
from baselines.imitation.experiment import load_policy

HERE = Path(__file__).resolve().parent
N = 5

if __name__ == "__main__":
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    cfg = DaggerConfig()
    expert = make_expert(cfg, log=print)
    out: dict = {"missions_per_tier": N, "episodes": cfg.episodes, "rows": []}
    run = sys.argv[1]
    for seed in [int(s) for s in sys.argv[2:]]:
        policy, _, _ = load_policy(HERE / run / "models" / f"dagger-s{seed}.zip")

        def act(obs: np.ndarray, policy=policy) -> np.ndarray:
            return np.asarray(policy.predict(obs, deterministic=True)[0]).reshape(-1)

        for tier in ("currents", "strong"):
            conf = cfg.env_config(tier)
            pool = draw_pool(conf, f"heldout-{tier}", N)
            seeds = derived_seeds(N * cfg.episodes, "heldout", seed, tier)
            got = collect(expert, conf, pool, seeds, learner=act, episodes=cfg.episodes,
                          max_steps=cfg.max_steps, stride=cfg.stride)  # fmt: skip
            d = got.data
            row = {"seed": seed, "tier": tier, "states": len(d),
                   "disagreement": float(np.mean(np.abs(d.action - d.label))),
                   "cost": float(got.cost.mean()), "reached_rate": float(got.reached.mean())}  # fmt: skip
            print(row, flush=True)
            out["rows"].append(row)
    out["wall_time_s"] = round(time.perf_counter() - t0, 1)
    write_json_atomic(HERE / f"heldout_{run}.json", out)
