"""Are the held-out (d) missions of ``heldout.py`` harder? The oracle flies them itself
(cost, reach), and seed 0's 8-fit learner's disagreement is given per flight.

    nice -n 19 python results/dagger/heldout_expert.py     # prints; ~7 s CPU, legs cached
"""

from pathlib import Path

import numpy as np
import torch
from baselines.imitation.pool import derived_seeds, draw_pool

from baselines.imitation.dagger import DaggerConfig, collect, make_expert
from baselines.imitation.experiment import load_policy

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    torch.set_num_threads(1)
    cfg = DaggerConfig()
    expert = make_expert(cfg)
    conf = cfg.env_config("strong")
    pool = draw_pool(conf, "heldout-strong", 5)
    seeds = derived_seeds(10, "heldout", 0, "strong")
    kw = {"episodes": 2, "max_steps": cfg.max_steps, "stride": cfg.stride}
    g = collect(expert, conf, pool, seeds, learner=None, **kw)
    print(f"oracle: cost {g.cost.mean():.2f}, reached {g.reached.mean():.2f}")
    policy, _, _ = load_policy(HERE / "rounds8" / "models" / "dagger-s0.zip")

    def act(obs: np.ndarray) -> np.ndarray:
        return np.asarray(policy.predict(obs, deterministic=True)[0]).reshape(-1)

    g = collect(expert, conf, pool, seeds, learner=act, **kw)
    d, flight = g.data, g.data.state[:, 4].astype(int)
    per = [float(np.mean(np.abs(d.action - d.label)[flight == i])) for i in range(10)]
    print(f"learner: cost {g.cost.mean():.2f}, reached {g.reached.mean():.2f}, "
          f"disagreement per flight {np.round(per, 2).tolist()}")  # fmt: skip
