"""The labeller's own ceiling on (d), all 32 episodes, per item: the oracle at h = 0.05
(the DAgger labels) scored against the suite's references (h = 0.025); its legs are the
disk cache's (solved for ``labeller.json``).

    nice -n 19 python results/dagger/labeller32.py       # -> results/dagger/labeller32.json
"""

import time

import torch

from auv_gym.io import write_json_atomic
from baselines.imitation.dagger import DaggerConfig
from baselines.imitation.experiment import expert_scores

if __name__ == "__main__":
    torch.set_num_threads(1)
    t = time.perf_counter()
    out = expert_scores(DaggerConfig(), tiers=("strong",), episodes=32, log=print)
    out["wall_time_s"] = round(time.perf_counter() - t, 1)
    write_json_atomic("results/dagger/labeller32.json", out)
