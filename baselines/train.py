"""PPO on ``AUVWaypoint-v0``: the old import path of :mod:`baselines.training`.

Every public name of the training package is re-exported here, so
``from baselines.train import train, TrainArgs, load_hyperparams`` keeps working.
"""

from __future__ import annotations

from baselines.training import *  # noqa: F403
from baselines.training import __all__ as __all__
