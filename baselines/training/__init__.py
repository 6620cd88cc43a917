"""PPO, SAC and TD3 (stable-baselines3) on ``AUVWaypoint-v0``: the pieces of a training run.

- :mod:`~baselines.training.hyperparams` -- the versioned YAML files ``<algo>.yml`` (one
  entry per observation preset), schedules, action noise, :func:`make_model`;
- :mod:`~baselines.training.envs` -- the training and evaluation environments;
- :mod:`~baselines.training.callbacks` -- atomic checkpoints, seeded evaluation;
- :mod:`~baselines.training.artifacts` -- model files, JSON sidecars, statistics, shipping;
- :mod:`~baselines.training.args` -- :class:`TrainArgs`, :class:`TrainResult`;
- :mod:`~baselines.training.run` -- :func:`train`, one run top to bottom.

``auv-gym train`` and the sweeps' training tasks call :func:`train`. The names below are
imported on first use, so that :mod:`~baselines.training.args` (which the command line
reads to build its ``train`` options) needs no stable-baselines3; a missing one is an
``ImportError`` naming the ``learn`` extra.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from auv_gym.validation import missing_extra

if TYPE_CHECKING:
    from baselines.training.args import TrainArgs, TrainResult
    from baselines.training.artifacts import (
        MODELS_DIR,
        WallClock,
        check_best_is_this_runs,
        check_ship_preset,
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
        PRESETS,
        Hyperparams,
        hyperparams_path,
        load_hyperparams,
        make_model,
        schedule,
    )
    from baselines.training.resume import rerun_args
    from baselines.training.run import (
        EVAL_SEED_OFFSET,
        check_out_folder,
        check_run_dir,
        clear_run_dir,
        command_line,
        git_commit,
        git_dirty,
        run_record,
        train,
    )

#: Every public name of the package and the module that defines it.
_LAZY = {
    "TrainArgs": "baselines.training.args",
    "TrainResult": "baselines.training.args",
    "MODELS_DIR": "baselines.training.artifacts",
    "WallClock": "baselines.training.artifacts",
    "check_best_is_this_runs": "baselines.training.artifacts",
    "check_ship_preset": "baselines.training.artifacts",
    "checkpoint_meta": "baselines.training.artifacts",
    "checkpoint_steps": "baselines.training.artifacts",
    "checkpoint_wall_time": "baselines.training.artifacts",
    "eval_record": "baselines.training.artifacts",
    "load_checkpoint": "baselines.training.artifacts",
    "load_model": "baselines.training.artifacts",
    "load_shipped_model": "baselines.training.artifacts",
    "load_vecnormalize": "baselines.training.artifacts",
    "replay_buffer_path": "baselines.training.artifacts",
    "save_checkpoint": "baselines.training.artifacts",
    "save_model_atomic": "baselines.training.artifacts",
    "save_replay_buffer_atomic": "baselines.training.artifacts",
    "save_vecnormalize_atomic": "baselines.training.artifacts",
    "ship_model": "baselines.training.artifacts",
    "ship_run": "baselines.training.artifacts",
    "shipped_model_path": "baselines.training.artifacts",
    "vecnormalize_candidates": "baselines.training.artifacts",
    "vecnormalize_path": "baselines.training.artifacts",
    "AtomicCheckpointCallback": "baselines.training.callbacks",
    "SeededEvalCallback": "baselines.training.callbacks",
    "make_callbacks": "baselines.training.callbacks",
    "eval_env_kwargs": "baselines.training.envs",
    "make_eval_env": "baselines.training.envs",
    "make_train_env": "baselines.training.envs",
    "ALGO_CLASSES": "baselines.training.hyperparams",
    "ALGOS": "baselines.training.hyperparams",
    "HYPERPARAMS_DIR": "baselines.training.hyperparams",
    "HYPERPARAMS_PATH": "baselines.training.hyperparams",
    "PRESETS": "baselines.training.hyperparams",
    "Hyperparams": "baselines.training.hyperparams",
    "hyperparams_path": "baselines.training.hyperparams",
    "load_hyperparams": "baselines.training.hyperparams",
    "make_model": "baselines.training.hyperparams",
    "schedule": "baselines.training.hyperparams",
    "EVAL_SEED_OFFSET": "baselines.training.run",
    "check_run_dir": "baselines.training.run",
    "clear_run_dir": "baselines.training.run",
    "command_line": "baselines.training.run",
    "git_commit": "baselines.training.run",
    "git_dirty": "baselines.training.run",
    "run_record": "baselines.training.run",
    "train": "baselines.training.run",
    "check_out_folder": "baselines.training.run",
    "rerun_args": "baselines.training.resume",
}

__all__ = [
    "ALGOS",
    "ALGO_CLASSES",
    "AtomicCheckpointCallback",
    "EVAL_SEED_OFFSET",
    "HYPERPARAMS_DIR",
    "HYPERPARAMS_PATH",
    "Hyperparams",
    "MODELS_DIR",
    "PRESETS",
    "SeededEvalCallback",
    "TrainArgs",
    "TrainResult",
    "WallClock",
    "check_best_is_this_runs",
    "check_out_folder",
    "check_run_dir",
    "check_ship_preset",
    "checkpoint_meta",
    "checkpoint_steps",
    "checkpoint_wall_time",
    "clear_run_dir",
    "command_line",
    "eval_env_kwargs",
    "eval_record",
    "git_commit",
    "git_dirty",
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
    "rerun_args",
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


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'baselines.training' has no attribute {name!r}")
    try:
        module = importlib.import_module(_LAZY[name])
    except ImportError as exc:  # one clear message for every training module
        top = (exc.name or "").split(".")[0]
        if top not in ("stable_baselines3", "torch", "yaml"):
            raise
        raise missing_extra(top, "learn", "training", exc) from exc
    value = getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
