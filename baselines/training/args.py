"""The arguments of one training run, and what it returns.

``auv-gym train`` (:mod:`baselines.cli`) parses its command line into a :class:`TrainArgs`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auv_gym.validation import check_choice, check_int
from baselines.training.hyperparams import ALGOS, hyperparams_path


@dataclass(frozen=True)
class TrainArgs:
    """Arguments of one training run (``auv-gym train --help`` describes each):

    - ``algo`` -- ``"ppo"``, ``"sac"`` or ``"td3"`` (stable-baselines3's classes);
    - ``setting``, ``hyperparams`` -- the YAML file (``''``: the algorithm's shipped
      ``baselines/hyperparams/<algo>.yml``) and its entry;
    - ``seed`` -- of the algorithm and of sub-environment ``i`` (``seed + i``); the evaluation env
      uses ``seed + 1_000_000``;
    - ``total_timesteps`` -- env steps to train (0: the entry's ``n_timesteps``);
    - ``run_name``, ``runs_dir`` -- the run folder ``<runs_dir>/<run_name>`` (default name
      ``<algo>-<setting>-s<seed>``);
    - ``resume`` -- a checkpoint ``.zip`` to continue from; ``force`` -- delete an existing
      run folder of the same name first (an existing run is refused otherwise);
    - ``checkpoint_freq``, ``eval_freq`` -- env steps between checkpoints / evaluations at
      the default ``dt`` (0: none); ``n_eval_episodes``, ``eval_envs`` -- per evaluation;
    - ``progress_bar``, ``tensorboard``, ``torch_threads`` -- logging and threads;
    - ``ship``, ``ship_best``, ``models_dir`` -- copy the final (or this run's best
      evaluated) model to ``<models_dir>/<algo>_<setting>.zip`` ('' = ``baselines/models``).
    """

    setting: str = "paper"
    hyperparams: str = ""
    seed: int = 0
    total_timesteps: int = 0
    run_name: str = ""
    runs_dir: str = "runs"
    resume: str = ""
    force: bool = False
    checkpoint_freq: int = 100_000
    eval_freq: int = 100_000
    n_eval_episodes: int = 64
    eval_envs: int = 64
    progress_bar: bool = True
    tensorboard: bool = True
    torch_threads: int = 1
    ship: bool = False
    ship_best: bool = False
    models_dir: str = ""
    algo: str = "ppo"

    def __post_init__(self) -> None:
        check_choice("algo", self.algo, ALGOS)
        check_int("seed", self.seed, 0)
        check_int("total_timesteps", self.total_timesteps, 0)
        check_int("checkpoint_freq", self.checkpoint_freq, 0)
        check_int("eval_freq", self.eval_freq, 0)
        check_int("n_eval_episodes", self.n_eval_episodes, 1)
        check_int("eval_envs", self.eval_envs, 1, 4096)
        check_int("torch_threads", self.torch_threads, 1, 256)
        name = self.name
        if name in (".", "..") or "/" in name or os.sep in name or not name.strip():
            raise ValueError(f"run_name must be a plain folder name (no '/'); got {name!r}")
        if self.ship_best and not self.ship:
            raise ValueError("ship_best needs ship=True (--ship --ship-best)")
        if self.ship_best and self.eval_freq == 0:
            raise ValueError(
                "ship_best needs evaluations of this run (eval_freq > 0); with eval_freq = 0 "
                "ship the final model (--ship alone)"
            )

    @property
    def name(self) -> str:
        return self.run_name or f"{self.algo}-{self.setting}-s{self.seed}"

    @property
    def hyperparams_file(self) -> str:
        """The YAML file: ``hyperparams``, or the algorithm's shipped file when empty."""
        return self.hyperparams or str(hyperparams_path(self.algo))


@dataclass(frozen=True)
class TrainResult:
    """What :func:`baselines.training.train` produced."""

    run_dir: Path
    model_path: Path
    total_timesteps: int
    wall_time: float
    record: dict[str, Any]
