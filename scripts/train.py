"""Train PPO on ``AUVWaypoint-v0`` (CleanRL-style entry point; the steps are in
:func:`baselines.training.train`).

    python scripts/train.py --setting paper --seed 0 --ship
    python scripts/train.py --setting paper --resume runs/ppo-paper-s0/checkpoints/ppo_400000_steps.zip

The same arguments as ``auv-gym train --help`` (it records the run's command in that
form). Hyperparameters come from ``baselines/hyperparams/ppo.yml`` (one entry per
observation setting); everything a run writes goes to ``runs/<run-name>/`` (arguments,
TensorBoard logs, checkpoints, evaluations, the final model and its JSON record).
"""

from __future__ import annotations

import sys

from baselines.cli import main

if __name__ == "__main__":
    main(["train", *sys.argv[1:]])
