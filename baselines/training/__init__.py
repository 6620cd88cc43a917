"""PPO, SAC and TD3 (stable-baselines3) on ``AUVWaypoint-v0``: the pieces of a training run.

- :mod:`~baselines.training.hyperparams` -- the versioned YAML files ``<algo>.yml`` (one
  entry per observation setting), schedules, action noise, :func:`make_model`;
- :mod:`~baselines.training.envs` -- the training and evaluation environments;
- :mod:`~baselines.training.callbacks` -- atomic checkpoints, seeded evaluation;
- :mod:`~baselines.training.artifacts` -- model files, JSON sidecars, statistics, shipping;
- :mod:`~baselines.training.args` -- :class:`TrainArgs`, :class:`TrainResult`;
- :mod:`~baselines.training.run` -- :func:`train`, one run top to bottom.

``auv-gym train`` and the sweeps' training tasks call :func:`train`.
"""

from __future__ import annotations

from auv_gym.validation import missing_extra

try:  # one clear message for every training module
    import stable_baselines3  # noqa: F401
    import torch  # noqa: F401
    import yaml  # noqa: F401
except ImportError as _exc:
    raise missing_extra(_exc.name or "stable_baselines3", "learn", "training", _exc) from _exc

from baselines.training.args import TrainArgs, TrainResult
from baselines.training.artifacts import (
    MODELS_DIR,
    WallClock,
    check_best_is_this_runs,
    check_ship_setting,
    checkpoint_meta,
    checkpoint_steps,
    checkpoint_wall_time,
    eval_record,
    load_checkpoint,
    load_model,
    load_shipped_model,
    load_vecnormalize,
    replay_buffer_path,
    save_checkpoint,
    save_model_atomic,
    save_replay_buffer_atomic,
    save_vecnormalize_atomic,
    ship_model,
    ship_run,
    shipped_model_path,
    vecnormalize_candidates,
    vecnormalize_path,
)
from baselines.training.callbacks import (
    AtomicCheckpointCallback,
    SeededEvalCallback,
    make_callbacks,
)
from baselines.training.envs import eval_env_kwargs, make_eval_env, make_train_env
from baselines.training.hyperparams import (
    ALGO_CLASSES,
    ALGOS,
    HYPERPARAMS_DIR,
    HYPERPARAMS_PATH,
    SETTINGS,
    Hyperparams,
    hyperparams_path,
    load_hyperparams,
    make_model,
    schedule,
)
from baselines.training.run import (
    EVAL_SEED_OFFSET,
    check_run_dir,
    clear_run_dir,
    command_line,
    git_commit,
    run_record,
    train,
)

__all__ = [
    "ALGOS",
    "ALGO_CLASSES",
    "EVAL_SEED_OFFSET",
    "HYPERPARAMS_DIR",
    "HYPERPARAMS_PATH",
    "MODELS_DIR",
    "SETTINGS",
    "AtomicCheckpointCallback",
    "Hyperparams",
    "SeededEvalCallback",
    "TrainArgs",
    "TrainResult",
    "WallClock",
    "check_best_is_this_runs",
    "check_run_dir",
    "check_ship_setting",
    "checkpoint_meta",
    "checkpoint_steps",
    "checkpoint_wall_time",
    "clear_run_dir",
    "command_line",
    "eval_env_kwargs",
    "eval_record",
    "git_commit",
    "hyperparams_path",
    "load_checkpoint",
    "load_hyperparams",
    "load_model",
    "load_shipped_model",
    "load_vecnormalize",
    "make_callbacks",
    "make_eval_env",
    "make_model",
    "make_train_env",
    "replay_buffer_path",
    "run_record",
    "save_checkpoint",
    "save_model_atomic",
    "save_replay_buffer_atomic",
    "save_vecnormalize_atomic",
    "schedule",
    "ship_model",
    "ship_run",
    "shipped_model_path",
    "train",
    "vecnormalize_candidates",
    "vecnormalize_path",
]
